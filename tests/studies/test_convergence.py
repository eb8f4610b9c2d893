"""The convergence study (studies/convergence.py, ``ttwr-mj convergence``): the ladder's
reference cases run as ensembles on every rung asked, the onset is bracketed per rung, the
verdicts are computed from the runs, and an interrupted study resumes to the same files."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ttwr_mj.cli import main
from ttwr_mj.studies.convergence import DEFAULT_RUNG, ONSET_LADDER, RUNGS, SCALES

ARGS = ["convergence", "--scenario", "circle", "--rungs", DEFAULT_RUNG, "dt 0.5 ms",
        "--members", "2", "--t-end", "1", "--workers", "1"]


@pytest.fixture(scope="module")
def study(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("convergence")
    assert main([*ARGS, "--out", str(out)]) == 0
    return out


def test_the_study_brackets_the_onset_and_runs_the_references_on_every_rung(study: Path
                                                                              ) -> None:
    result = json.loads((study / "convergence.json").read_text())
    assert set(result["rungs"]) == set(RUNGS) and result["default_rung"] == DEFAULT_RUNG
    brackets = result["onsets"]["circle"]
    assert set(brackets) == {DEFAULT_RUNG, "dt 0.5 ms", "numerical_overlap"}
    for rung in (DEFAULT_RUNG, "dt 0.5 ms"):
        pred = brackets[rung]["predicted"]
        lo, hi = brackets[rung]["bracket"]
        # the ladder spans 0.7 to 1.4 times the prediction: a bracket, if closed, lies in it
        assert lo is None or ONSET_LADDER[0] * pred * 0.999 <= lo
        assert hi is None or hi <= ONSET_LADDER[-1] * pred * 1.001
    refs = result["references"]
    assert len(refs) == 3  # circle at 0.5 and 0.1 x its onset, the ice patch
    for ref in refs.values():
        assert set(ref["rungs"]) == {DEFAULT_RUNG, "dt 0.5 ms"}
        for rung, entry in ref["rungs"].items():
            assert entry["runs"] == 2
            assert abs(sum(entry["statuses"].values()) - 1.0) < 1e-12
            assert ("differs_from_default" in entry) == (rung != DEFAULT_RUNG)
    below = result["below_onset"]["circle"]
    assert {f"x{s:g}" for s in SCALES} <= set(below)
    # the straight skid on both rungs at both frictions: loaded, and at Coulomb's traction
    assert set(result["skid"]) == {DEFAULT_RUNG, "dt 0.5 ms"}
    for per in result["skid"].values():
        assert set(per) == {"0.1", "0.5"}
        for skid in per.values():
            assert skid["status"] == "ok" and skid["hop"] <= 0.05
            assert abs(skid["a/coulomb"] - 1.0) <= 0.05
    assert result["converged"] == {
        "onsets": brackets["numerical_overlap"],
        "statuses": all(r["numerical_status_agrees"] for r in refs.values()),
        "skid": True}
    assert result["provenance"]["command"].startswith("ttwr-mj convergence")
    assert "| circle |" in (study / "summary.md").read_text()


def test_an_interrupted_study_resumes_to_the_same_files(study: Path, tmp_path: Path) -> None:
    # a study that lost some of its case files (killed mid-way) resumes: the runs still on
    # disk are kept, the lost ones run again, and the verdicts are those of the whole study
    out = tmp_path / "again"
    cases = sorted((study / "cases").glob("*.json"))
    (out / "cases").mkdir(parents=True)
    for f in cases[::2]:
        (out / "cases" / f.name).write_bytes(f.read_bytes())
    assert main([*ARGS, "--out", str(out), "--resume"]) == 0
    assert sorted(p.name for p in (out / "cases").glob("*.json")) == [f.name for f in cases]
    for k, f in enumerate(cases):
        again = (out / "cases" / f.name).read_bytes()
        if k % 2 == 0:  # kept as it was
            assert again == f.read_bytes()
        else:  # run again: the same record but for its wall time and checksum
            old, new = (json.loads(b) for b in (f.read_bytes(), again))
            for rec in (old, new):
                rec.pop("wall_s"), rec.pop("checksum")
            assert new == old
    whole, resumed = (json.loads((d / "convergence.json").read_text()) for d in (study, out))
    whole.pop("provenance")
    resumed.pop("provenance")
    assert resumed == whole


@pytest.mark.parametrize(("args", "match"), [
    (["--members", "1"], "--members = 1 is out of range: must be an integer in [2, 4096]"),
    (["--t-end", "-1"], "--t-end = -1.0 is out of range: must be a finite number > 0"),
    (["--rungs", "dt 2 ms"], "invalid choice: 'dt 2 ms'"),
])
def test_bad_input_to_the_study_is_refused_before_any_run(
        args: list, match: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["convergence", "--scenario", "circle", *args, "--out", str(tmp_path / "c")])
    assert stop.value.code == 2
    assert match in capsys.readouterr().err
    assert not (tmp_path / "c").exists()
