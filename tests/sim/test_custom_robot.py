"""A researcher's own robot and manoeuvre, written as a scenario file and run on both plants:
the slip-free predictions for *that* robot hold (steady state on a circle, Theorem 1 along an
obstacle-avoidance cycloid built from D and H)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ttwr_mj.core.metrics import path_metrics
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.sim.config import load_scenario
from ttwr_mj.sim.run import run_scenario

ROBOT = """
[robot]
wheel_mass = 1.5
tractor_mass = 8.0
trailer_mass = 10.0
wheel_radius = 0.12
track = 0.3
wheel_spin_inertia = 0.0108
wheel_yaw_inertia = 0.0054
tractor_yaw_inertia = 0.05
trailer_yaw_inertia = 0.06
link_length = 0.5
gear_ratio = 1.5
"""

CIRCLE = ROBOT + """
[path]
kind = "circle"
radius = 1.2
laps = 2.0
[speed]
kind = "ramp_cruise"
speed = 0.4
[run]
t_end = 60.0
"""

AVOIDANCE = ROBOT + """
[path]
kind = "cycloid"
D = 3.0
H = 1.2
[speed]
kind = "rest_to_rest"
alpha = 0.6
[run]
t_end = 15.0
actuator = "ideal"  # the kinematics under the paper's torques: the default drive (2.55 N m)
                    # is sized for the paper's robot, and this heavier one leaves the path
"""


def scenario(tmp_path: Path, text: str):
    file = tmp_path / "mine.toml"
    file.write_text(text)
    return load_scenario(file)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_steady_state_on_a_circle_matches_the_closed_form_for_this_robot(
        tmp_path: Path, engine: str) -> None:
    sc = scenario(tmp_path, CIRCLE)
    assert sc.robot.mu == pytest.approx(-0.5)
    phi, r0 = SlipFreeModel(sc.robot).circle_steady_state(1.2)
    traj = run_scenario(sc, engine)
    assert traj.status == "ok", traj.message
    steady = path_metrics(sc.path, traj)["circle"]
    # Analytic: exact up to the integration; MuJoCo: the 5 mm at friction 1.
    tol = 1e-4 if engine == "analytic" else 5e-3
    assert steady["trailer_radius_m"] == pytest.approx(r0, abs=tol)
    assert steady["hitch_angle_rad"] == pytest.approx(phi, abs=10 * tol)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_theorem_1_holds_along_an_avoidance_manoeuvre_from_d_and_h(
        tmp_path: Path, engine: str) -> None:
    sc = scenario(tmp_path, AVOIDANCE)
    traj = run_scenario(sc, engine)
    assert traj.status == "ok", traj.message
    model = SlipFreeModel(sc.robot)
    t, q = traj["t"], traj.trailer_xy()
    th0, phi, v, om = traj["theta0"], traj["phi"], traj["v"], traj["omega"]
    # Trailer velocity from its recorded positions (central differences, 10 ms samples).
    vel = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    mid = slice(1, -1)
    heading = np.column_stack([np.cos(th0[mid]), np.sin(th0[mid])])
    v0_measured = np.sum(vel * heading, axis=1)
    v0_pred, _, phid_pred = model.trailer_velocity(phi[mid], v[mid], om[mid], lib=np)
    phid_measured = (phi[2:] - phi[:-2]) / (t[2:] - t[:-2])
    # Central differences of 10 ms samples err by ~h^2/6 |x'''| < 1e-4 here; the MuJoCo plant
    # adds its slip (floor ~1e-3 m/s at this speed, models/README.md), so 5e-3 is the bound.
    tol = 1e-3 if engine == "analytic" else 5e-3
    assert np.abs(v0_measured - v0_pred).max() < tol
    assert np.abs(phid_measured - phid_pred).max() < 10 * tol
    assert math.isclose(sc.path.length, traj["s"][-1], abs_tol=0.05)
