"""Versioned formats: a loader reads its format's current version and the one before (a file
without a version is version 1), and refuses any other naming the change."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from ttwr_mj.core.errors import ConfigError
from ttwr_mj.core.formats import CHANGES, FORMATS, check_format
from ttwr_mj.core.trajectory import BASE_COLUMNS, Status, Trajectory
from ttwr_mj.sim.provenance import provenance, results_format


@pytest.mark.parametrize("kind", sorted(FORMATS))
def test_the_current_version_and_the_one_before_are_read(kind: str) -> None:
    current = FORMATS[kind]
    assert check_format(kind, current, "f") == current
    assert check_format(kind, current - 1, "f") == current - 1
    if current <= 2:  # a file without a version is version 1
        assert check_format(kind, None, "f") == 1
    assert (kind, current) in CHANGES


@pytest.mark.parametrize("found", [0, 3, 99, "2", True, 2.0])
def test_any_other_version_is_refused_naming_the_change(found: object) -> None:
    with pytest.raises(ConfigError, match=r"trajectory\.json: trajectory format .* "
                                          r"\(1 or 2; docs/migrations\.md\)") as info:
        check_format("trajectory", found, "trajectory.json")
    if found in (3, 99) and not isinstance(found, bool):
        assert "newer ttwr-mj" in str(info.value)
    else:
        assert CHANGES[("trajectory", 2)] in str(info.value)


def _trajectory() -> Trajectory:
    t = np.array([0.0, 0.01])
    return Trajectory(data={"t": t, **{c: t * 2.0 for c in BASE_COLUMNS if c != "t"}},
                      meta={"engine": "analytic"},
                      status=Status.TIPPED, message="it tipped")


def _write(path: Path, text: str) -> None:
    path.write_text(text)


def test_a_trajectory_says_its_formats_and_reads_back(tmp_path: Path) -> None:
    _trajectory().save(tmp_path, _write)
    meta = json.loads((tmp_path / "trajectory.json").read_text())
    assert meta["formats"] == {"trajectory": FORMATS["trajectory"],
                               "statuses": FORMATS["statuses"]}
    back = Trajectory.load(tmp_path)
    assert back.status is Status.TIPPED and back.meta == {"engine": "analytic"}
    meta.pop("formats")  # a file written before formats: statuses version 1, two back
    (tmp_path / "trajectory.json").write_text(json.dumps(meta))
    with pytest.raises(ConfigError, match=r"statuses format 1 .* 'jackknifed'"):
        Trajectory.load(tmp_path)
    # the version before reads: its 'singular' (the slip-free plants at |beta| = pi/2) is
    # the hitch limit, 'jackknifed'
    meta.update(formats={"trajectory": 2, "statuses": 2}, status="singular")
    (tmp_path / "trajectory.json").write_text(json.dumps(meta))
    assert Trajectory.load(tmp_path).status is Status.JACKKNIFED
    assert Status("singular") is Status.JACKKNIFED
    meta["formats"] = {"trajectory": 7}
    (tmp_path / "trajectory.json").write_text(json.dumps(meta))
    with pytest.raises(ConfigError, match=r"trajectory format 7 .* newer ttwr-mj"):
        Trajectory.load(tmp_path)


def test_a_results_record_names_its_formats() -> None:
    record = {"x": 1.0, "provenance": provenance("test")}
    assert record["provenance"]["formats"] == FORMATS
    assert results_format(record, "r.json") == FORMATS["results"]
    assert results_format({"x": 1.0, "provenance": {"date": "then"}}, "old.json") == 1
    with pytest.raises(ConfigError, match=r"old\.json: results format 9"):
        results_format({"provenance": {"formats": {"results": 9}}}, "old.json")
