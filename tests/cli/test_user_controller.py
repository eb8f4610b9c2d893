"""Stories of a user's controller on the command line: the example of docs/examples runs on
both plants, every command that runs the robot takes --controller, a controller that does not
load is refused by name before anything runs (exit 2), and one that raises flags its run
(exit 1, status error, its message in summary.json), never a traceback."""

from __future__ import annotations

import errno
import json
import os
from pathlib import Path

import pytest

from ttwr_mj.cli import main

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "docs" / "examples" / "my_controller.py"


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_the_example_controller_runs_on_both_plants(engine, tmp_path, capsys):
    out = tmp_path / engine
    code = main(["simulate", "--engine", engine, "--controller", f"{EXAMPLE}:PurePursuit",
                 "--t-end", "2", "--out", str(out)])
    text = capsys.readouterr().out
    assert code == 0 and f"controller {EXAMPLE}:PurePursuit" in text
    summary = json.loads((out / "summary.json").read_text())
    record = json.loads((out / "trajectory.json").read_text())
    assert record["status"] == "incomplete"  # cut short by --t-end, still moving
    assert summary["scenario"]["controller_class"]["class"] == f"{EXAMPLE}:PurePursuit"
    # pure pursuit keeps P on the cycloid's start (measured 0.61 mm analytic, 0.65 mm MuJoCo)
    assert summary["metrics"]["tractor"]["cross_track_max_m"] < 2e-3


@pytest.mark.parametrize("command", [["simulate"], ["render"], ["sweep"], ["validate"],
                                     ["optimal-mu"]])
def test_every_command_that_runs_the_robot_takes_controller(command, capsys):
    with pytest.raises(SystemExit) as done:
        main([*command, "--help"])
    assert done.value.code == 0 and "--controller SPEC" in capsys.readouterr().out


@pytest.mark.parametrize(("spec", "message"), [
    ("nowhere.py:Foo", "controller file '{cwd}/nowhere.py': no such file"),
    (f"{EXAMPLE}:Missing", f"'{EXAMPLE}' has no 'Missing' (its classes: PurePursuit)"),
])
def test_a_controller_that_does_not_load_is_refused_before_anything_runs(
        spec, message, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as done:
        main(["simulate", "--controller", spec, "--out", str(tmp_path / "run")])
    assert done.value.code == 2
    assert message.format(cwd=tmp_path) in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_a_controller_that_raises_flags_its_run(tmp_path, capsys):
    (tmp_path / "bad.py").write_text(
        "class Bad:\n"
        "    def reset(self, scenario):\n"
        "        pass\n"
        "    def __call__(self, obs):\n"
        "        return 1.0 / (obs.t > 0.05) - 1.0, 0.0  # ZeroDivisionError at t = 0\n")
    out = tmp_path / "run"
    code = main(["simulate", "--controller", f"{tmp_path / 'bad.py'}:Bad", "--t-end", "0.2",
                 "--out", str(out)])
    assert code == 1
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads((out / "trajectory.json").read_text())["status"] == "error"
    assert summary["message"].startswith(f"t = 0.0000 s: controller {tmp_path / 'bad.py'}:Bad "
                                         "raised ZeroDivisionError")
    assert "Traceback" not in capsys.readouterr().err


def write_controller(folder: Path, body: str) -> str:
    """A controller file in ``folder`` whose __call__ does ``body`` after 0.05 s (and gives
    small torques before); its spec."""
    (folder / "mine.py").write_text(
        "import sys, time\n\n\n"
        "class Mine:\n"
        "    def reset(self, scenario):\n"
        "        pass\n\n"
        "    def __call__(self, obs):\n"
        "        if obs.t > 0.05:\n"
        f"            {body}\n"
        "        return 0.1, 0.1\n")
    return f"{folder / 'mine.py'}:Mine"


def test_a_controller_that_calls_sys_exit_cannot_end_the_run(tmp_path, capsys):
    out = tmp_path / "run"
    spec = write_controller(tmp_path, "sys.exit(3)")
    assert main(["simulate", "--controller", spec, "--t-end", "0.2", "--out", str(out)]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert json.loads((out / "trajectory.json").read_text())["status"] == "error"
    assert f"controller {spec} raised ControllerExit: it called sys.exit(3): a controller " \
           "cannot end the run" in summary["message"]
    assert "status error" in capsys.readouterr().out


def test_a_stuck_controller_fails_its_run_within_the_call_limit(tmp_path, capsys):
    """--controller-limit: the controller runs in a child process watched from outside."""
    out = tmp_path / "run"
    spec = write_controller(tmp_path, "time.sleep(1000)")
    assert main(["simulate", "--controller", spec, "--controller-limit", "0.5", "--t-end",
                 "0.2", "--out", str(out)]) == 1
    summary = json.loads((out / "summary.json").read_text())
    assert summary["message"].startswith(f"t = 0.0500 s: controller {spec} raised "
                                         "ControllerTimeout: a call took longer than its "
                                         "limit of 0.5 s (--controller-limit)")
    assert summary["scenario"]["controller_class"]["call_limit_s"] == 0.5


def test_a_controller_under_a_limit_drives_as_it_does_in_this_process(tmp_path):
    """The same trajectory, bit for bit, through the child process; its errors and its
    prints come back as they would."""
    runs = {}
    for limit in ([], ["--controller-limit", "5"]):
        out = tmp_path / f"run{len(limit)}"
        assert main(["simulate", "--controller", f"{EXAMPLE}:PurePursuit", *limit,
                     "--t-end", "0.3", "--out", str(out)]) == 0
        runs[len(limit)] = (out / "trajectory.csv").read_text()
    assert runs[0] == runs[2]


@pytest.mark.render
def test_render_exits_1_when_its_controller_fails(tmp_path, capsys):
    spec = write_controller(tmp_path, "raise ValueError('boom')")
    out = tmp_path / "v.mp4"
    code = main(["render", "--scenario", "circle", "--controller", spec, "--duration", "0.3",
                 "--width", "64", "--height", "48", "--fps", "10", "--out", str(out)])
    assert "status error" in capsys.readouterr().out
    assert code == 1 and out.exists()


@pytest.mark.render
def test_render_on_a_full_disk_leaves_none_of_its_three_files(tmp_path, monkeypatch, capsys):
    def full(fd):  # the video is written (by ffmpeg), then the disk is full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "fsync", full)  # the poster's and the record's atomic writes
    out = tmp_path / "v.mp4"
    assert main(["render", "--scenario", "circle", "--duration", "0.2", "--width", "64",
                 "--height", "48", "--fps", "10", "--out", str(out)]) == 1
    assert "No space left on device" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_a_sweep_whose_controller_raises_records_the_case_as_failed_and_goes_on(
        tmp_path, capsys):
    spec = write_controller(tmp_path, "raise ValueError('boom')")
    out = tmp_path / "sweep"
    code = main(["sweep", "--scenario", "circle", "--friction", "1", "--speed-scale", "1",
                 "--t-end", "1", "--workers", "1", "--controller", spec, "--out", str(out)])
    assert code == 1
    assert "error: " in capsys.readouterr().out
    assert (out / "heatmap.png").exists() and (out / "summary.md").exists()
