"""A researcher's own robot and manoeuvre, written as a scenario file and run on both plants:
the slip-free predictions for *that* robot hold (steady state on a circle, Theorem 1 along an
obstacle-avoidance cycloid built from D and H)."""

from __future__ import annotations

import math
from dataclasses import replace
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
    # What is left of the transient after two laps, plus (MuJoCo) the slip floor. Measured
    # trailer radius errors 1.6e-6 m (analytic) and 7.5e-5 m (MuJoCo), hitch angle errors
    # 2.2e-6 and 1.6e-6 rad; bounds 6e-6 m (3.6x), 3e-4 m (4.0x), 1e-5 rad (4.5x) and 6e-6 rad
    # (3.8x). The steady hitch angle of this robot moves by 0.01 rad from mu = 0 to -0.5
    # (0.4298 to 0.4197 rad), 1000 times the bound, so the check sees mu.
    radius_tol, phi_tol = (6e-6, 1e-5) if engine == "analytic" else (3e-4, 6e-6)
    assert steady["trailer_radius_m"] == pytest.approx(r0, abs=radius_tol)
    assert steady["hitch_angle_rad"] == pytest.approx(phi, abs=phi_tol)
    phi_mu0, _ = SlipFreeModel(replace(sc.robot, mu=0.0)).circle_steady_state(1.2)
    assert abs(phi_mu0 - phi) > 1000 * phi_tol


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
    # Trailer velocity from its recorded positions (central differences, 10 ms samples),
    # against Theorem 1 evaluated at the recorded (phi, v, omega).
    vel = (q[2:] - q[:-2]) / (t[2:] - t[:-2])[:, None]
    mid = slice(1, -1)
    heading = np.column_stack([np.cos(th0[mid]), np.sin(th0[mid])])
    normal = np.column_stack([-np.sin(th0[mid]), np.cos(th0[mid])])
    v0_measured = np.sum(vel * heading, axis=1)
    v0_pred, _, phid_pred = model.trailer_velocity(phi[mid], v[mid], om[mid], lib=np)
    if engine == "analytic":
        # The plant integrates phi_dot of Theorem 1, so phi's own rate would be the formula
        # against itself; the positions of Q come from the geometry (Eq. 7) instead, and
        # they show the trailer moving at v0 along its heading and not across it. The
        # central differences err by h^2/6 |d3Q/dt3| = 2.1e-5 m/s here: measured 3.6e-5 m/s
        # (along) and 1.1e-5 m/s (across); bounds 1e-4 (2.8x) and 5e-5 (4.4x).
        assert np.abs(v0_measured - v0_pred).max() < 1e-4
        assert np.abs(np.sum(vel * normal, axis=1)).max() < 5e-5
    else:
        # MuJoCo's phi is measured from the bodies' world poses: its rate is a real check.
        # The slip floor of this faster robot (up to 1.46 m/s) adds to the differences:
        # measured 1.07e-3 m/s (v0) and 2.9e-4 rad/s (phi_dot); bounds 4e-3 (3.7x) and
        # 1e-3 (3.4x).
        phid_measured = (phi[2:] - phi[:-2]) / (t[2:] - t[:-2])
        assert np.abs(v0_measured - v0_pred).max() < 4e-3
        assert np.abs(phid_measured - phid_pred).max() < 1e-3
    # the manoeuvre reaches the end of the path (measured 1.28 cm short; bound 5 cm)
    assert math.isclose(sc.path.length, traj["s"][-1], abs_tol=0.05)
