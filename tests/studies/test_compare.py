"""Comparing two results folders finds the number that moved, by how much and where, the
texts that changed, and leaves out what names the run rather than its outcome."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from ttwr_mj.cli import main
from ttwr_mj.studies.compare import compare_trees, within


def _tree(root: Path, radius: float, status: str, slip: float) -> Path:
    (root / "validate").mkdir(parents=True)
    (root / "validate" / "summary.json").write_text(json.dumps({
        "circle": {"radius_m": radius, "tiny": 1e-20, "status": status},
        "versions": {"mujoco": str(radius)}, "date": str(slip)}))
    (root / "sweep").mkdir()
    (root / "sweep" / "cases.csv").write_text(
        "friction,slip_free,slip,key\n1.0,True,1e-4,abc\n0.01,False," f"{slip},{radius}\n")
    return root


def test_identical_folders_agree_whatever_their_versions_and_dates(tmp_path: Path) -> None:
    old = _tree(tmp_path / "a", 1.0, "ok", 0.3)
    new = _tree(tmp_path / "b", 1.0, "ok", 0.3)
    (new / "validate" / "summary.json").write_text(
        (new / "validate" / "summary.json").read_text().replace('"date": "0.3"', '"date": "x"'))
    report = compare_trees(old, new)
    assert within(report, 0.0)
    assert report["files"]["validate/summary.json"]["numbers"] == 2  # radius and tiny


def test_a_moved_number_is_found_with_its_size_and_place(tmp_path: Path) -> None:
    old = _tree(tmp_path / "a", 1.0, "ok", 0.3)
    new = _tree(tmp_path / "b", 1.0 + 1e-6, "ok", 0.6)
    report = compare_trees(old, new, group_by="slip_free")
    summary = report["files"]["validate/summary.json"]
    assert summary["max_rel"] == pytest.approx(1e-6 / (1.0 + 1e-6), rel=1e-6)  # of max(a, b)
    assert summary["where"]["place"] == "/circle/radius_m"
    sweep = report["files"]["sweep/cases.csv"]
    assert sweep["max_rel"] == pytest.approx(0.5)  # 0.3 against 0.6
    assert sweep["groups"]["max_rel"]["False"]["slip"] == pytest.approx(0.5)
    assert sweep["groups"]["max_rel"]["True"]["slip"] == 0.0  # the rolling case did not move
    assert not within(report, 1e-3) and within(
        compare_trees(old, _tree(tmp_path / "c", 1.0 + 1e-6, "ok", 0.3)), 1e-5)


def test_a_changed_text_fails_and_a_number_at_rounding_zero_does_not(tmp_path: Path,
                                                                       capsys) -> None:
    old = _tree(tmp_path / "a", 1.0, "ok", 0.3)
    new = _tree(tmp_path / "b", 1.0, "diverged", 0.3)
    text = (new / "validate" / "summary.json").read_text().replace("1e-20", "-3e-21")
    (new / "validate" / "summary.json").write_text(text)
    report = compare_trees(old, new)
    summary = report["files"]["validate/summary.json"]
    assert summary["texts"] == [{"place": "/circle/status", "old": "ok", "new": "diverged"}]
    assert summary["max_rel"] < 1e-7  # 1e-20 against -3e-21, under the floor of 1e-12
    assert main(["compare", str(old), str(new), "--rtol", "1e-6"]) == 1
    assert "validate/summary.json" in capsys.readouterr().out
