"""The Coulomb estimate of the onset: the Newton-Euler axle forces close on the slip-free
dynamics, and on a steady circle they are each body's centripetal force; a train's, carried
down the chain, is the one-trailer estimate at N = 1 and closes on the chain's dynamics."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.coulomb import axle_forces, chain_estimate, chain_forces, coulomb_estimate
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.params import MotorParams
from ttwr_mj.core.trajectory import BASE_COLUMNS, Trajectory
from ttwr_mj.plants.mujoco.mjcf import static_loads
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_scenario


@pytest.mark.parametrize("name", ["cycloid", "polynomial", "circle"])
def test_the_newton_euler_forces_close_the_slip_free_dynamics(name: str) -> None:
    # The tractor's equations along its heading and about P are not used to find the axle
    # forces: on a slip-free run they must hold by themselves (mu = 0 pin, mu = 0.6 and 0.5
    # gears with a link force off the link axis).
    sc = replace(preset(name), t_end=4.0)
    twin = run_scenario(replace(sc, record_period=sc.control_period), "analytic")
    forces = axle_forces(sc.robot, twin)
    scale = np.abs(forces["long_tractor_right"]).max()
    assert scale > 1.0  # the run drives: the check is not of zeros
    assert np.abs(forces["residual_long_n"]).max() < 1e-6 * scale
    assert np.abs(forces["residual_yaw_nm"]).max() < 1e-6 * scale
    if sc.robot.mu != 0.0:  # a gear: the link force has a component off the link axis
        beta = sc.robot.mu * twin["phi"]
        across = forces["hitch_n"] * np.cos(beta) - forces["hitch_t"] * np.sin(beta)
        assert np.abs(across).max() > 1e-3


def test_the_coulomb_estimate_of_a_steady_circle_is_v_squared_over_r_per_body() -> None:
    # P on a circle of radius R at speed V, the trailer settled: no hitch force, each axle
    # carries its body's centripetal force m' v^2 / R, the driven wheels no traction.
    robot = preset("circle").robot
    model = SlipFreeModel(robot)
    radius, speed = math.sqrt(2.0), 0.8
    phi, r0 = model.circle_steady_state(radius)
    omega = speed / radius
    t_r, t_l = model.torques(phi, speed, omega, 0.0, 0.0)
    n = 5
    data = {c: np.zeros(n) for c in BASE_COLUMNS}
    data.update(t=np.linspace(0.0, 1.0, n), phi=np.full(n, phi), v=np.full(n, speed),
                omega=np.full(n, omega), T_r=np.full(n, t_r), T_l=np.full(n, t_l))
    steady = Trajectory(data)
    forces = axle_forces(robot, steady)
    m_tractor = robot.tractor_mass + 2.0 * robot.wheel_mass
    m_trailer = robot.trailer_mass + 2.0 * robot.wheel_mass
    np.testing.assert_allclose(forces["tractor_lateral"], m_tractor * speed**2 / radius,
                               rtol=1e-9)
    # the trailer turns at omega too, on its own circle R0: v0 = omega R0
    np.testing.assert_allclose(forces["trailer_lateral"], m_trailer * omega**2 * r0, rtol=1e-7)
    np.testing.assert_allclose(forces["hitch_t"], 0.0, atol=1e-9)
    np.testing.assert_allclose(forces["long_tractor_right"], 0.0, atol=1e-9)
    loads = static_loads(robot)
    expected = max(m_tractor * speed**2 / radius / 2.0 / loads["tractor_right"],
                   m_trailer * omega**2 * r0 / 2.0 / loads["trailer_right"])
    estimate = coulomb_estimate(robot, steady, loads)
    assert estimate.mu_required == pytest.approx(expected, rel=1e-7)
    assert estimate.mu_lateral == pytest.approx(expected, rel=1e-7)
    assert estimate.peak_speed_mps == speed


def test_with_saturating_motors_the_forces_come_from_the_applied_torques() -> None:
    # a 1.2 N m drive clips the cycloid's start: the wheels get the drive's torque, not the
    # controller's command, and only the applied torques give the twin's acceleration
    sc = replace(preset("cycloid"), motor=MotorParams(current_limit=1.6), t_end=4.0,
                 record_period=2e-3)
    traj = run_scenario(sc, "analytic")
    assert np.abs(traj["T_r"] - traj["T_r_applied"]).max() > 0.3
    model = SlipFreeModel(sc.robot)
    measured = np.gradient(traj["v"], traj["t"])[5:-5]  # central differences, 2 ms samples
    for torques, error in ((("T_r_applied", "T_l_applied"), 0.02), (("T_r", "T_l"), None)):
        v_dot = model.accelerations(traj["phi"], traj["v"], traj["omega"],
                                    traj[torques[0]], traj[torques[1]], np)[0][5:-5]
        if error is None:  # the commanded torques: 2.3 m/s^2 off (measured)
            assert np.abs(v_dot - measured).max() > 1.0
        else:  # the applied ones: 5.4e-3 m/s^2 (the differences' error at torque steps)
            assert np.abs(v_dot - measured).max() < error
    commanded = Trajectory({k: v for k, v in traj.data.items()
                            if k not in ("T_r_applied", "T_l_applied")})
    wrong = axle_forces(sc.robot, commanded)["long_tractor_right"]
    right = axle_forces(sc.robot, traj)["long_tractor_right"]
    assert np.abs(wrong - right).max() > 3.0  # [N]: axle_forces reads the applied torques


def test_the_chain_estimate_of_one_trailer_is_the_one_trailer_estimate() -> None:
    # The same Newton-Euler balance; the one-trailer form differentiates c(phi), g(phi) by
    # central differences of step 1e-6 (truncation ~1e-12 relative, rounding of the quotient
    # ~1e-16 / 1e-6 = 1e-10), the chain's in closed form: 5e-11 measured on the polynomial.
    sc = replace(preset("polynomial"), t_end=3.0)
    twin = run_scenario(replace(sc, record_period=sc.control_period), "analytic")
    loads = static_loads(sc.topology)
    one, chain = coulomb_estimate(sc.robot, twin, loads), chain_estimate(sc.topology, twin, loads)
    assert chain.mu_required == pytest.approx(one.mu_required, rel=1e-9)
    assert (chain.wheel, chain.time_s) == (one.wheel, one.time_s)
    assert chain.axles["tractor"] == pytest.approx(one.mu_required, rel=1e-9)
    old, new = axle_forces(sc.robot, twin), chain_forces(sc.topology, twin)
    for name in ("tractor_lateral", "trailer_lateral", "long_trailer_right"):
        np.testing.assert_allclose(new[name], old[name], rtol=0,
                                   atol=1e-9 * np.abs(old[name]).max())
    assert set(one.summary()) < set(chain.summary())  # plus mu_required_<body>


def test_the_chain_forces_close_the_dynamics_of_a_train_of_three() -> None:
    # The tractor's two unused equations carry the whole chain's forces and gear torques
    # (F_0, tau_0 sum every trailer behind): they vanish to rounding only if every step of
    # the recursion is right (1e-6 of the drive forces, as for one trailer).
    sc = replace(preset("circle"), t_end=3.0)
    sc = replace(sc, trailers=(replace(sc.robot.topology.trailers[0], link_length=0.7, mu=0.3),
                               replace(sc.robot.topology.trailers[0], mass=9.0)))
    twin = run_scenario(replace(sc, record_period=sc.control_period), "analytic")
    forces = chain_forces(sc.topology, twin)
    scale = np.abs(forces["long_tractor_right"]).max()
    assert scale > 1.0
    assert np.abs(forces["residual_long_n"]).max() < 1e-6 * scale
    assert np.abs(forces["residual_yaw_nm"]).max() < 1e-6 * scale
    assert np.abs(forces["trailer_2_lateral"]).max() > 1e-3  # the last trailer is pulled
    estimate = chain_estimate(sc.topology, twin, static_loads(sc.topology))
    assert set(estimate.axles) == {"tractor", "trailer", "trailer_1", "trailer_2"}
