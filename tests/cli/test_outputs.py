"""Where a command writes: under runs/ by default, every output path checked before the run
starts (one line naming it, no traceback, nothing made), a folder holding one run's files,
a full disk reported in one line, and what a person reads: metrics with units, --help with
the choices and defaults."""

from __future__ import annotations

import errno
import json
import os
import re
from dataclasses import replace
from pathlib import Path

import pytest

import ttwr_mj.cli.render
import ttwr_mj.cli.reproduce
import ttwr_mj.cli.simulate
import ttwr_mj.cli.sweep
import ttwr_mj.cli.validate
from ttwr_mj.cli import main
from ttwr_mj.cli.args import preset_values
from ttwr_mj.jobs.files import OutputFolder
from ttwr_mj.sim.config import PRESETS, preset
from ttwr_mj.studies import friction, paper


@pytest.fixture
def no_work(monkeypatch: pytest.MonkeyPatch) -> None:
    """Every command's work fails the test if it starts."""
    def started(*args: object, **kwargs: object) -> None:
        raise AssertionError("the work started before the output path was checked")

    for module, name in ((ttwr_mj.cli.simulate, "run_scenario"),
                         (ttwr_mj.cli.validate, "validate"), (friction, "run_study"),
                         (paper, "reproduce"), (ttwr_mj.cli.render, "render_runs")):
        monkeypatch.setattr(module, name, started)


def one_line_error(capsys: pytest.CaptureFixture, command: list[str]) -> str:
    """The error line, after checking that only the pointer to --help follows it."""
    assert main(command) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    line, pointer = err.strip().splitlines()
    assert pointer == f"see `ttwr-mj {command[0]} --help`", err
    return line


@pytest.mark.parametrize(("command", "out", "match"), [
    (["simulate"], "file", r"--out .*file is a file, not a folder"),
    (["simulate"], "file/run", r"--out .*file/run lies under the file"),
    (["simulate"], "others", r"--out .*others holds files this command does not write "
                             r"\(notes\.txt\)"),
    (["validate", "--engine", "analytic"], "file", r"--out .*file is a file"),
    (["sweep", "--scenario", "circle", "--friction", "1", "--speed-scale", "1"], "others",
     r"--out .*others holds files this command does not write"),
    (["reproduce"], "file", r"--out .*file is a file"),
    (["render"], "clip", r"--out .*clip must end in \.mp4 \(it has no extension\)"),
    (["render"], "clip.avi", r"--out .*clip\.avi must end in \.mp4"),
    (["render"], "others", r"--out .*others is a folder: give a file name ending in \.mp4"),
    (["render", "--poster", "poster.jpg"], "clip.mp4", r"--poster .*poster\.jpg must end in "
                                                       r"\.png"),
    (["bench"], "bench.txt", r"--out .*bench\.txt must end in \.json"),
    (["bench"], "others/notes.txt", r"must end in \.json"),
])
def test_a_bad_output_path_is_one_line_before_the_run_starts(
        command: list[str], out: str, match: str, tmp_path: Path, no_work: None,
        capsys: pytest.CaptureFixture, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("a user's")
    (tmp_path / "others").mkdir()
    (tmp_path / "others" / "notes.txt").write_text("a user's")
    before = sorted(tmp_path.rglob("*"))
    err = one_line_error(capsys, [*command, "--out", str(tmp_path / out)])
    assert re.search(match, err), err
    assert sorted(tmp_path.rglob("*")) == before


@pytest.mark.skipif(not Path("/proc/self").exists(), reason="needs Linux's /proc")
def test_an_unwritable_output_folder_is_refused_before_the_run(
        no_work: None, capsys: pytest.CaptureFixture) -> None:
    err = one_line_error(capsys, ["simulate", "--out", "/proc/x"])
    assert "--out /proc/x is not a writable folder: No such file or directory" in err


def test_a_full_disk_is_one_line_naming_the_file_and_leaves_no_partial_file(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    writes = []

    def fsync_until_full(fd: int) -> None:
        writes.append(fd)
        if len(writes) == 2:  # the first file fits, the second does not
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", fsync_until_full)
    out = tmp_path / "run"
    assert main(["simulate", "--scenario", "circle", "--t-end", "0.2", "--out", str(out)]) == 1
    err = capsys.readouterr().err
    assert err == f"ttwr-mj simulate: error: {out / 'trajectory.json'}: No space left on " \
                  "device\n"
    assert sorted(p.name for p in out.iterdir()) == ["trajectory.csv"]  # whole, no .tmp


def test_a_run_writes_under_runs_by_default_and_a_second_run_replaces_the_first(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(ttwr_mj.cli.simulate, "RUNS", Path("runs"))  # whatever TTWR_RUNS says
    for mu in ("0.5", "0"):
        assert main(["simulate", "--scenario", "circle", "--t-end", "0.3", "--mu", mu]) == 0
    out = tmp_path / "runs" / "simulate" / "circle-analytic"
    assert sorted(p.name for p in tmp_path.rglob("*") if p.is_file()) == sorted(
        ttwr_mj.cli.simulate.FILES)
    assert json.loads((out / "summary.json").read_text())["scenario"]["robot"]["mu"] == 0.0
    assert "wrote runs/simulate/circle-analytic/" in capsys.readouterr().out


def test_simulate_prints_its_metrics_with_units(capsys: pytest.CaptureFixture,
                                                tmp_path: Path) -> None:
    assert main(["simulate", "--scenario", "circle", "--t-end", "0.3", "--out",
                 str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert re.search(r"\n  tractor cross track max +\d\.\d+e-\d\d m\n", out), out
    assert re.search(r"\n  speed error RMS +[\d.e-]+ m/s\n", out)
    assert re.search(r"\n  trailer J_r +n/a\n", out)  # a circle is not a graph y(x)
    assert not re.search(r"\d\.\d{8,}", out), "a raw float"


def test_a_run_that_ends_with_its_path_is_expected_to_end_there() -> None:
    sc = replace(preset("circle"), t_end=1e5, speed_scale=1e-3)  # the README's "tiny scale"
    assert ttwr_mj.cli.simulate.expected_time(sc) == pytest.approx(55316, rel=1e-3)  # x 55.3 s
    assert ttwr_mj.cli.simulate.expected_time(replace(sc, speed_scale=1.0)) == pytest.approx(
        55.316, abs=0.01)  # the run of --t-end 1e5: not long, not announced


def test_a_long_run_says_so_before_it_starts_and_shows_its_progress(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    monkeypatch.setattr(ttwr_mj.cli.simulate, "LONG_RUN_PERIODS", 100)  # 1 s is 500 periods
    assert main(["simulate", "--scenario", "circle", "--t-end", "1", "--out",
                 str(tmp_path)]) == 0
    err = capsys.readouterr().err
    first = err.splitlines()[0]
    assert first.startswith("ttwr-mj simulate: a long run: about 1 s of simulated time, "
                            "until the speed target reaches the end of the path (500 control "
                            "periods of 2 ms; at most t_end / speed_scale = 1 s)"), first
    assert "simulated: 100%" in err  # the progress bar, to its end


def test_help_lists_the_scenarios_and_the_defaults_of_the_parameters(
        capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as done:
        main(["simulate", "--help"])
    assert done.value.code == 0
    text = " ".join(capsys.readouterr().out.split())
    assert "--scenario {cycloid,polynomial,circle}" in text
    assert "(default: the scenario's: cycloid 0, polynomial 0.6, circle 0.5)" in text  # --mu
    assert "(default: the scenario's: cycloid 0.2, polynomial 1, circle 1)" in text  # --link
    assert "(default: the scenario's: cycloid 20, polynomial 40, circle 60)" in text  # --t-end
    assert "(default runs/simulate/SCENARIO-ENGINE)" in text


def test_the_defaults_help_reads_from_the_files_are_those_of_the_presets() -> None:
    for name, read in (("mu", lambda sc: sc.robot.mu),
                       ("link_length", lambda sc: sc.robot.link_length),
                       ("t_end", lambda sc: sc.t_end)):
        assert preset_values(name) == ", ".join(f"{p} {read(preset(p)):g}" for p in PRESETS)


def test_reproduce_only_prints_the_figures_asked_for(tmp_path: Path,
                                                     capsys: pytest.CaptureFixture) -> None:
    assert main(["reproduce", "--only", "fig9", "--no-mujoco", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    claims = [line for line in out.splitlines() if line.startswith("  [")]
    assert len(claims) == 3, out  # the three claims of Section 6.3
    assert all("] 6.3" in line for line in claims)
    assert "n/a (not run)" not in out and "no data" not in out
    OutputFolder(tmp_path, "--out", paper.FILES)  # FILES names all it wrote: a rerun may


def test_a_one_case_sweep_over_a_bigger_one_leaves_only_its_own_files(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    earlier = ["cases.csv", "onset.json", "summary.md", "heatmap.png", "slip_cycloid.png",
               "slip_polynomial.png", "slip_circle.png", "cases/0123456789abcdef0123.json"]
    for name in earlier:
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text("the earlier sweep's")
    assert main(["sweep", "--scenario", "circle", "--friction", "1", "--speed-scale", "1",
                 "--t-end", "0.3", "--workers", "1", "--out", str(tmp_path)]) == 0
    files = sorted(str(p.relative_to(tmp_path)) for p in tmp_path.glob("*") if p.is_file())
    assert files == ["cases.csv", "cases.meta.json", "ensembles.json", "heatmap.png",
                     "onset.json", "regime_circle.png", "slip_circle.png", "summary.md"]
    cases = list((tmp_path / "cases").iterdir())
    assert len(cases) == 1 and cases[0].name != Path(earlier[-1]).name
    assert len((tmp_path / "cases.csv").read_text().splitlines()) == 2  # header, one case
    OutputFolder(tmp_path, "--out", friction.FILES)  # FILES names all it wrote: a rerun may
