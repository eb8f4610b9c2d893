"""Stories of a user's controller on the command line: the example of docs/examples runs on
both plants, every command that runs the robot takes --controller, a controller that does not
load is refused by name before anything runs (exit 2), and one that raises flags its run
(exit 1, status error, its message in summary.json), never a traceback."""

from __future__ import annotations

import json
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
