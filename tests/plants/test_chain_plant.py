"""The slip-free plant of a chain: for one trailer it runs as the one-trailer plant does, and
a chain of three settles on the circles of ``docs/model.md`` section 10."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.chain import circle_radii
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import MotorParams, RobotParams
from ttwr_mj.core.topology import Topology, Trailer
from ttwr_mj.core.trajectory import Status
from ttwr_mj.plants.analytic import AnalyticPlant, ChainPlant


@pytest.mark.parametrize("motor", [None, MotorParams(current_limit=0.6)], ids=["ideal", "motor"])
def test_a_chain_of_one_runs_as_the_one_trailer_plant(motor) -> None:
    # The same RK4 on the same state; the dynamics may differ by rounding (16 ulp per
    # evaluation, tests/core/test_chain.py), which 4000 RK4 steps could sum to ~1e-12 relative
    # to max(|value|, 1): measured bit for bit here, with and without the drives (whose
    # 0.6 A limit, 0.45 N m, binds); bound 1e-12.
    robot = RobotParams(link_length=0.5, mu=0.3)
    one = AnalyticPlant(robot, control_period=2e-3, substeps=2, motor=motor)
    chain = ChainPlant(robot.topology, control_period=2e-3, substeps=2, motor=motor)
    one.reset(0.1, -0.2, 0.3, 0.05)
    chain.reset(0.1, -0.2, 0.3, [0.05])
    assert chain.columns == one.columns
    assert chain.observation_type._fields == type(one.measure())._fields
    samples = ([], [])
    for i in range(1000):
        t = i * 2e-3
        torques = (0.5 + 0.1 * math.sin(3 * t), 0.5 + 0.1 * math.cos(2 * t))
        one.advance(*torques)
        chain.advance(*torques)
        if i % 100 == 0:
            samples[0].append(one.sample())
            samples[1].append(chain.sample())
    assert one.failure() is None and chain.failure() is None
    got, want = chain.measure(), one.measure()
    assert got.path is want.path
    assert np.abs(np.subtract(got[:-1], want[:-1])).max() < 1e-12 * max(1.0, *map(abs, want[:-1]))
    rows, ref = chain.decode(samples[1]), one.decode(samples[0])
    scale = np.maximum(np.abs(ref), 1.0)
    assert np.abs(rows - ref).max() / scale.max() < 1e-12
    assert abs(want.v) > 0.3 and abs(want.phi) > 0.01  # it moved and the hitch turned


def test_a_chain_of_three_settles_on_the_recursions_circles() -> None:
    # The torque map holds the tractor at v = 2 m/s, omega = v / R (its command computed once
    # per 5 ms period and held, plus a proportional pull back to V at 20 /s). The held
    # torques let the circle's centre drift (by 1.2e-6 m in 15 s, half that at 2.5 ms), so
    # the radii are measured about the tractor's instantaneous centre P + (v / omega) n(theta):
    # after 15 s each trailer's is R_k of the recursion from v / omega, measured 5.6e-13 m at
    # worst (the last trailer's transient: 6.7e-15 m at 25 s); bound 5e-12 m (9x).
    base = RobotParams().topology
    trailers = (
        Trailer(link_length=0.5, mu=0.0, mass=6.0, yaw_inertia=0.02, wheel=base.tractor.wheel,
                track=0.2),
        replace(base.trailers[0], link_length=0.8, mu=0.5, track=0.3),
        replace(base.trailers[0], link_length=0.4, mu=-2.0, mass=9.0),
    )
    top = Topology(tractor=base.tractor, trailers=trailers)
    plant = ChainPlant(top, control_period=5e-3, substeps=1)
    radius, speed = 2.5, 2.0
    plant.reset(radius, 0.0, 0.5 * math.pi, [0.0, 0.0, 0.0])
    n = 3
    plant.state[3 + n], plant.state[4 + n] = speed, speed / radius
    model = plant.model
    for _ in range(3000):
        st = plant.state
        phis, v, om = st[3:3 + n], st[3 + n], st[4 + n]
        plant.advance(*model.torques(phis, v, om, 20.0 * (speed - v),
                                     20.0 * (speed / radius - om)))
    assert plant.failure() is None
    obs = plant.measure()
    turn = obs.v / obs.omega
    assert turn == pytest.approx(radius, abs=1e-12)
    _, radii = circle_radii(top, turn)
    cx, cy = obs.x - turn * math.sin(obs.theta), obs.y + turn * math.cos(obs.theta)
    got = [math.hypot(getattr(obs, f"x{k}") - cx, getattr(obs, f"y{k}") - cy) for k in range(n)]
    np.testing.assert_allclose(got, radii, rtol=0, atol=5e-12)
    assert obs.beta_2 == pytest.approx(-2.0 * obs.phi_2, rel=1e-15)
    assert plant.decode([plant.sample()]).shape == (1, len(plant.columns))


def test_a_chain_reports_the_hitch_that_reached_the_hitch_limit() -> None:
    top = RobotParams(mu=0.5).topology
    top = replace(top, trailers=(*top.trailers, replace(top.trailers[0], mu=0.9)))
    plant = ChainPlant(top)
    plant.reset(0.0, 0.0, 0.0, [0.0, 1.8])
    status, message = plant.failure()
    assert status is Status.JACKKNIFED
    assert "hitch 1 (beta_1) reached the hitch limit: |beta| = 1.6200" in message
    assert plant.advance(0.1, 0.1) is None
    with pytest.raises(ParameterError, match=r"ChainPlant\.phis = \(0\.0,\) must hold one hitch"):
        plant.reset(0.0, 0.0, 0.0, [0.0])
