"""Bad input gets a clear error at the boundary, naming the parameter, the value and the range,
before any work starts."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest

from ttwr_mj.core.curves import WaypointSpline
from ttwr_mj.core.errors import ParameterError, PathError
from ttwr_mj.core.params import ControllerParams, MujocoSettings, RobotParams
from ttwr_mj.core.target import RestToRest
from ttwr_mj.sim.config import preset

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"mu": 1.0}, r"RobotParams\.mu = 1\.0 is out of range: must be < 1"),
    ({"mu": 3.5}, r"mu = 3\.5 .*gear ratio m > 0"),
    ({"link_length": 0.0}, r"RobotParams\.link_length = 0\.0 is out of range: must be > 0"),
    ({"link_length": -1.0}, r"link_length = -1\.0"),
    ({"mu": math.nan}, r"RobotParams\.mu = nan must be a finite number"),
    ({"link_length": math.inf}, r"link_length = inf must be a finite number"),
    ({"wheel_mass": -2.0}, r"RobotParams\.wheel_mass = -2\.0 is out of range: must be > 0"),
    ({"trailer_yaw_inertia": -0.1}, r"trailer_yaw_inertia = -0\.1 is out of range"),
    ({"tractor_mass": "6"}, r"tractor_mass = '6' must be a finite number"),
])
def test_robot_parameters_are_validated_on_construction(kwargs: dict, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        RobotParams(**kwargs)


def test_replace_validates_again_and_gear_ratio_gives_mu() -> None:
    with pytest.raises(ParameterError, match=r"mu = 1\.2"):
        replace(RobotParams(), mu=1.2)
    assert RobotParams.from_gear_ratio(0.5).mu == 0.5
    with pytest.raises(ParameterError, match=r"gear_ratio = -1\.0 is out of range: must be > 0"):
        RobotParams.from_gear_ratio(-1.0)


def test_controller_and_plant_settings_are_validated() -> None:
    with pytest.raises(ParameterError, match=r"ControllerParams\.lam = 0\.0 is out of range"):
        ControllerParams(lam=0.0)
    with pytest.raises(ParameterError, match=r"MujocoSettings\.friction = 0\.0 is out of range"):
        MujocoSettings(friction=0.0)
    with pytest.raises(ParameterError, match=r"MujocoSettings\.timestep = -0\.001"):
        MujocoSettings(timestep=-0.001)
    with pytest.raises(ParameterError, match="integrator = 'rk45' is not one of"):
        MujocoSettings(integrator="rk45")
    with pytest.raises(ParameterError, match=r"RestToRest\.alpha = -1\.0 is out of range"):
        RestToRest(length=1.0, alpha=-1.0)


def test_scenario_checks_run_length_target_and_names() -> None:
    with pytest.raises(ParameterError,
                       match=r"Scenario\('cycloid'\)\.t_end = 0\.0 is out of range"):
        replace(preset("cycloid"), t_end=0.0)
    with pytest.raises(ParameterError, match=r"t_end = -5\.0"):
        replace(preset("cycloid"), t_end=-5.0)
    with pytest.raises(ParameterError, match="target = 'sideways' is not one of dynamic, static"):
        replace(preset("cycloid"), target="sideways")
    with pytest.raises(ParameterError, match="disturbance = 'd3' is not one of none, d1, d2"):
        replace(preset("cycloid"), disturbance="d3")
    with pytest.raises(ParameterError, match="scenario = 'spiral' is not one of cycloid"):
        preset("spiral")


def test_a_curve_with_a_cusp_is_rejected() -> None:
    with pytest.raises(PathError, match=r"cusp|zero speed"):
        WaypointSpline([[0, 0], [1, 0], [2, 0], [1, 0], [0, 0]])


def run_script(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(ROOT / "scripts" / args[0]), *args[1:]],
                          capture_output=True, text=True, cwd=cwd, timeout=120)


@pytest.mark.parametrize(("args", "match"), [
    (["--mu", "1.0"], "RobotParams.mu = 1.0 is out of range"),
    (["--link", "0"], "RobotParams.link_length = 0.0 is out of range"),
    (["--scenario", "spiral"], "--scenario 'spiral' is not one of cycloid"),
    (["--t-end", "-1"], "t_end = -1.0 is out of range"),
    (["--friction", "nan"], "MujocoSettings.friction = nan must be a finite number"),
    (["--speed-scale", "0"], "speed_scale = 0.0 is out of range"),
])
def test_simulate_script_rejects_bad_options_before_any_work(args: list, match: str,
                                                            tmp_path: Path) -> None:
    out = tmp_path / "run"
    proc = run_script("simulate.py", *args, "--out", str(out), cwd=tmp_path)
    assert proc.returncode == 2
    assert match in proc.stderr
    assert "Traceback" not in proc.stderr
    assert not out.exists()
