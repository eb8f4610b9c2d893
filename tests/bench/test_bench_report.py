"""The benchmark record keeps its history: a figure no benchmark measures any more moves from
the top level into ``history`` with the provenance of the record it was measured in, and a new
run never drops it. The bench times public names only: no module of it reads a private
attribute of another object or imports a private name."""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest

import ttwr_mj.bench
from ttwr_mj.bench import report
from ttwr_mj.cli import main
from ttwr_mj.core.errors import OutputError

ROOT = Path(__file__).resolve().parents[2]
PROVENANCE = {"date": "2026-12-23 15:59:40 UTC", "source": {"commit": "6c313a0"},
              "versions": {"mujoco": "4.2.0"}}


def test_a_retired_figure_moves_into_the_history_with_where_it_was_measured() -> None:
    old = {"closed_loop_fused_ratio": 0.71, "closed_loop_ratio": 0.52,
           "provenance": PROVENANCE, "history": [{"name": "x", "value": 1.0}]}
    new = report.retire(old)
    assert "closed_loop_fused_ratio" not in new and new["closed_loop_ratio"] == 0.52
    assert new["history"] == [{"name": "x", "value": 1.0}, {
        "name": "closed_loop_fused_ratio", "value": 0.71, "date": PROVENANCE["date"],
        "commit": "6c313a0", "mujoco": "4.2.0", "why": report.RETIRED["closed_loop_fused_ratio"]}]
    assert report.retire(new) == new  # once moved, it stays where it is
    assert "closed_loop_fused_ratio" in old  # the record read is left as it was


def test_the_committed_record_keeps_the_fused_loops_figures_in_its_history() -> None:
    record = json.loads((ROOT / "results" / "bench.json").read_text())
    assert report.retire(record) == record  # nothing retired is left at the top level
    fused = [h["value"] for h in record["history"] if h["name"] == "closed_loop_fused_ratio"]
    assert [round(v, 2) for v in fused] == [0.76, 0.76, 0.71]  # issue 25: its last values


def test_a_run_writes_its_figures_over_an_earlier_record_and_keeps_its_history(
        tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    grid = {"date": PROVENANCE["date"], "commit": "6c313a0", "command": "ttwr-mj bench"}
    out.write_text(json.dumps({"closed_loop_fused_ratio": 0.71, "grid_speedup": 19.0,
                               "provenance": PROVENANCE, "measured": {"grid": grid}}))
    assert main(["bench", "--quick", "--only", "analytic", "--out", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["grid_speedup"] == 19.0  # another benchmark's figure stays
    source = record["provenance"]
    assert record["measured"] == {"grid": grid, "analytic": {  # each names its own run
        "date": source["date"], "commit": source["source"]["commit"],
        "command": source["command"], "mujoco": source["versions"]["mujoco"],
        "figures": ["analytic_batch_cases", "analytic_batch_steps_per_s",
                    "analytic_cycloid_run_s", "analytic_steps_per_s"]}}
    assert record["analytic_steps_per_s"] > 0.0 and record["quick"] is True
    assert [h["name"] for h in record["history"]] == ["closed_loop_fused_ratio"]
    assert record["history"][0]["commit"] == "6c313a0"  # the earlier record's, not this run's
    assert record["provenance"]["command"].startswith("ttwr-mj bench")


def test_a_figure_a_rerun_no_longer_measures_leaves_the_top_level_for_the_history(
        tmp_path: Path) -> None:
    # validate measured a and b at c1; rerun at c2 it measures a only: b moves into the
    # history with c1's provenance, unless another benchmark of the run measures it (c)
    out = tmp_path / "bench.json"
    head = {"provenance": {"date": "d1", "source": {"commit": "c1"}, "command": "x",
                           "versions": {"mujoco": "4.1.0"}}}
    report.write(out, "x", head, iter([("validate", {"a": 1.0, "b": 2.0, "c": 3.0}),
                                       ("grid", {"g": 4.0})]))
    head = {"provenance": {"date": "d2", "source": {"commit": "c2"}, "command": "x",
                           "versions": {"mujoco": "4.2.0"}}}
    report.write(out, "x", head, iter([("validate", {"a": 5.0}), ("mujoco", {"c": 6.0})]))
    record = json.loads(out.read_text())
    assert {k: record[k] for k in "acg"} == {"a": 5.0, "c": 6.0, "g": 4.0} and "b" not in record
    assert record["history"] == [{"name": "b", "value": 2.0, "date": "d1", "commit": "c1",
                                  "mujoco": "4.1.0",
                                  "why": report.UNMEASURED.format(bench="validate")}]
    assert record["measured"]["validate"]["figures"] == ["a"]
    assert record["measured"]["grid"]["figures"] == ["g"]  # not run again: kept as it was


def test_the_committed_record_holds_only_figures_its_benchmarks_measured() -> None:
    record = json.loads((ROOT / "results" / "bench.json").read_text())
    listed = [f for run in record["measured"].values() for f in run["figures"]]
    keys = set(record) - {"quick", "machine", "settings", "provenance", "measured", "history",
                          "trend"}
    assert sorted(listed) == sorted(keys)  # each figure once, by the benchmark that made it
    assert set(record["measured"]) == set(ttwr_mj.bench.registry())


def test_every_measurement_of_a_trend_figure_is_kept(tmp_path: Path) -> None:
    out = tmp_path / "bench.json"
    earlier = {"value": 21.9, "date": "2026-12-22", "commit": "ae54f51",
               "mj_step_raw_steps_per_s": 9.0e4}
    out.write_text(json.dumps({"grid_vectorised_s": 21.9, "provenance": PROVENANCE,
                               "trend": {"grid_vectorised_s": [earlier]}}))
    head = {"provenance": {"date": "d1", "source": {"commit": "c1"}, "command": "x"}}
    report.write(out, "x", head, iter([("mujoco", {"mj_step_raw_steps_per_s": 5.0e4}),
                                       ("grid", {"grid_vectorised_s": 30.0})]))
    report.write(out, "x", head, iter([("analytic", {"analytic_steps_per_s": 1.0})]))
    head["provenance"] = {"date": "d2", "source": {"commit": "c2"}, "command": "x"}
    report.write(out, "x", head, iter([("grid", {"grid_vectorised_s": 28.0})]))
    assert json.loads(out.read_text())["trend"] == {"grid_vectorised_s": [
        earlier, {"value": 30.0, "date": "d1", "commit": "c1", "mj_step_raw_steps_per_s": 5.0e4},
        {"value": 28.0, "date": "d2", "commit": "c2", "mj_step_raw_steps_per_s": None}]}


@pytest.mark.parametrize(("text", "match"), [
    ("not json", "holds something other than a benchmark record"),
    ("[1, 2]", "holds JSON that is not a benchmark record"),
    ('{"history": 3}', "holds JSON that is not a benchmark record"),
])
def test_a_file_that_is_not_a_benchmark_record_is_refused_before_any_run(
        tmp_path: Path, text: str, match: str) -> None:
    out = tmp_path / "bench.json"
    out.write_text(text)
    with pytest.raises(OutputError, match=f"--out {out} {match}"):
        report.write(out, f"--out {out}", {}, iter(pytest.fail, None))  # no measurement taken
    assert out.read_text() == text


def test_every_benchmark_has_a_name() -> None:
    assert list(ttwr_mj.bench.registry()) == ["analytic", "mujoco", "grid", "batch",
                                              "batch-size", "monte-carlo", "ensemble",
                                              "validate", "tyre", "render", "chain",
                                              "coordinator"]


def private_uses(source: str) -> list[str]:
    """Private names a module reaches into: ``obj._name`` on anything but ``self`` and
    ``from m import _name``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if (isinstance(node, ast.Attribute) and node.attr.startswith("_")
                and not node.attr.startswith("__")
                and not (isinstance(node.value, ast.Name) and node.value.id == "self")):
            found.append(f"line {node.lineno}: .{node.attr}")
        elif isinstance(node, ast.ImportFrom):
            found += [f"line {node.lineno}: import {a.name}" for a in node.names
                      if a.name.startswith("_")]
    return sorted(found)


@pytest.mark.parametrize("module", sorted(Path(ttwr_mj.bench.__file__).parent.glob("*.py")),
                         ids=lambda p: p.name)
def test_the_bench_reads_no_private_attribute(module: Path) -> None:
    assert private_uses(module.read_text()) == []


def test_the_private_check_finds_what_the_fused_loop_read() -> None:
    assert private_uses("k = c._k10\nself._x = 1\nfrom m import _y\n") == [
        "line 1: ._k10", "line 3: import _y"]
