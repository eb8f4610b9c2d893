"""The paper's closed-loop claims on the slip-free analytic plant, reproduced as numbers
(with the paper's ideal torque sources where a claim rests on unbounded torque)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.controller import Controller, lqr_gain
from ttwr_mj.core.curves import Circle
from ttwr_mj.core.metrics import cross_track, deviation, path_metrics
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.params import ControllerParams, RobotParams
from ttwr_mj.core.trajectory import FAILURES, Status
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_scenario


def ideal(name: str):
    """The paper's scenario with its unlimited torque sources."""
    return replace(preset(name), actuator="ideal")


def tractor_max(scenario) -> float:
    traj = run_scenario(scenario)
    assert traj.status not in FAILURES, traj.message  # lost (static, d1) is a result
    return float(cross_track(scenario.path, traj.tractor_xy()).max())


def test_lqr_gain_solves_the_riccati_equation_of_the_double_integrator() -> None:
    # Closed form for A = [[0,1],[0,0]], B = [0,1]^T:
    # K = [sqrt(q_s/w), sqrt(q_v/w + 2 sqrt(q_s/w))].
    p = ControllerParams(q_s=4.0, q_v=9.0, w_c=0.5)
    k, ric = lqr_gain(p)
    ks = math.sqrt(p.q_s / p.w_c)
    assert k.ravel() == pytest.approx([ks, math.sqrt(p.q_v / p.w_c + 2 * ks)], rel=1e-9)
    a, b = np.array([[0, 1], [0, 0.0]]), np.array([[0], [1.0]])
    residual = -ric @ a - a.T @ ric + ric @ b @ b.T @ ric / p.w_c - np.diag([p.q_s, p.q_v])
    assert np.abs(residual).max() < 1e-9


def test_cycloid_dynamic_target_keeps_the_tractor_on_the_path() -> None:
    # Fig. 3-4: within 1 cm undisturbed, within 5 cm under d1 and under d2 ...
    cycloid = ideal("cycloid")
    assert tractor_max(cycloid) < 0.01
    dynamic_d1 = tractor_max(replace(cycloid, disturbance="d1"))
    assert dynamic_d1 < 0.05
    assert tractor_max(replace(cycloid, disturbance="d2")) < 0.05
    # ... while the static target under d1 leaves the path at least ten times further.
    static_d1 = tractor_max(replace(cycloid, target="static", disturbance="d1"))
    assert static_d1 > 10 * max(dynamic_d1, 0.01)


def test_d1_makes_the_speed_error_grow_but_not_the_curvature_error() -> None:
    # Section 6.1: with d1 "both the yaw rate error and the tangential speed error become
    # arbitrarily large", while the ratio omega / v still follows k(s) (Eq. 31).
    sc = replace(ideal("cycloid"), disturbance="d1")
    traj = run_scenario(sc)
    m = path_metrics(sc.path, traj, sc.speed_target)
    assert m["speed_error_max_mps"] > 5.0
    assert m["curvature_error_max_per_m"] < 0.05


@pytest.mark.parametrize(("mu", "radius"), [(0.0, 1.0), (0.5, math.sqrt(2.0))])
def test_circle_steady_trailer_radius_matches_fig_9(mu: float, radius: float) -> None:
    sc = replace(preset("circle"), robot=RobotParams(link_length=1.0, mu=mu))
    traj = run_scenario(sc)
    steady = path_metrics(sc.path, traj)["circle"]
    assert steady["trailer_radius_m"] == pytest.approx(radius, abs=1e-3)
    phi_ss, r0 = SlipFreeModel(sc.robot).circle_steady_state(math.sqrt(2.0))
    assert steady["trailer_radius_m"] == pytest.approx(r0, abs=1e-4)
    assert steady["hitch_angle_rad"] == pytest.approx(phi_ss, abs=1e-4)


def test_run_ends_at_the_end_of_the_path_or_at_t_end() -> None:
    sc = preset("circle")
    traj = run_scenario(sc)
    assert traj["s"][-1] >= sc.path.length - 1e-9
    assert traj["t"][-1] < sc.duration
    short = run_scenario(replace(sc, t_end=3.0))
    assert short["t"][-1] == pytest.approx(3.0, abs=1e-9)
    assert short["s"][-1] < sc.path.length


def test_speed_scale_covers_the_same_path_faster() -> None:
    # (ideal torques: at twice the speed the cycloid's start asks 7.2 N m of a 2.55 N m drive)
    base, fast = ideal("cycloid"), replace(ideal("cycloid"), speed_scale=2.0)
    slow_traj, fast_traj = run_scenario(base), run_scenario(fast)
    assert fast_traj["v"].max() == pytest.approx(2 * slow_traj["v"].max(), rel=0.02)
    assert fast_traj["t"][-1] == pytest.approx(slow_traj["t"][-1] / 2, rel=1e-6)
    # The targets cover the same arc length; the LQR (gains fixed in time) lags a little more
    # at double speed, so the fast run ends a few centimetres shorter.
    assert fast.speed_target(fast.duration)[2] == pytest.approx(
        base.speed_target(base.duration)[2], rel=1e-12)
    assert base.path.length - fast_traj["s"][-1] < 0.05


def test_beta_reaching_pi_over_2_stops_the_run_with_a_flag_and_no_nans() -> None:
    # A circle too tight for the link (R = 0.4 m < a = 1 m): no steady hitch angle exists,
    # phi grows until beta = phi / 2 reaches pi/2.
    sc = replace(preset("circle"), path=Circle(radius=0.4, laps=2.0))
    traj = run_scenario(sc)
    assert traj.status == Status.SINGULAR
    assert "pi/2" in traj.message
    assert len(traj) > 10
    assert all(np.isfinite(traj[c]).all() for c in traj.columns)
    assert np.abs(traj["beta"]).max() > 1.4


def test_controller_on_arrays_equals_the_controller_on_floats() -> None:
    # The vectorised path (many cases at once) computes the same torques as the scalar one.
    sc = preset("polynomial")
    ctrl = Controller(SlipFreeModel(sc.robot), sc.path, sc.speed_target, sc.controller)
    rng = np.random.default_rng(0)
    states = [(rng.uniform(0, 5), rng.uniform(0, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5))
              for _ in range(4)]
    scalar = []
    for s, v, om, phi in states:
        ctrl.reset()
        scalar.append([ctrl.torques(t, s + 0.1 * t, v, om, phi) for t in (0.0, 0.5, 1.0)])
    ctrl.reset()
    arr = np.array(states).T
    vector = [ctrl.torques(t, arr[0] + 0.1 * t, arr[1], arr[2], arr[3])
              for t in (0.0, 0.5, 1.0)]
    for i in range(4):
        for j in range(3):
            assert scalar[i][j][0] == pytest.approx(vector[j][0][i], rel=1e-6, abs=1e-9)
            assert scalar[i][j][1] == pytest.approx(vector[j][1][i], rel=1e-6, abs=1e-9)


@pytest.mark.parametrize("name", ["cycloid", "polynomial", "circle"])
def test_a_2_ms_control_period_changes_no_result(name: str) -> None:
    # The default control period is two physics steps (docs/choices.md); against 1 ms the
    # tractor and trailer paths move by well under a millimetre.
    sc = preset(name)
    assert sc.control_period == 2e-3
    fine = replace(sc, control_period=1e-3, mujoco=replace(sc.mujoco, control_substeps=1))
    dev = deviation(run_scenario(sc), run_scenario(fine))
    assert dev["tractor_max_m"] < 1e-3
    assert dev["trailer_max_m"] < 1e-3
