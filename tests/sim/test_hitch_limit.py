"""The hitch limit (core/regime.HITCH_LIMIT): a hitch whose steering angle reaches the end of
its range |beta_k| = pi/2 makes the run ``jackknifed`` on every engine, naming the hitch: the
slip-free plants stop there, the contact plants drive on and are judged so, unless a body
left the path first."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.curves import Circle
from ttwr_mj.core.regime import HITCH_LIMIT, contact_wheels, jackknifed, jackknifed_hitch
from ttwr_mj.core.trajectory import Status
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_batch, run_scenario


def test_the_limit_names_the_first_hitch_that_reaches_it() -> None:
    assert HITCH_LIMIT == pytest.approx(math.pi / 2 - 1e-3, abs=1e-15)
    assert jackknifed(1.0, [0.1, -0.2]) is None
    status, message = jackknifed(1.25, [0.1, -HITCH_LIMIT, 2.0])
    assert status is Status.JACKKNIFED
    assert message.startswith("t = 1.2500 s: hitch 1 (beta_1) reached the hitch limit")


@pytest.mark.parametrize("engine", ["analytic", "mujoco"])
def test_a_second_trailer_too_long_for_its_circle_jackknifes_at_its_own_hitch(
        engine: str) -> None:
    # On the circle R = 0.6 m at mu = 1/2 a trailer settles only if a < 2R (docs/model.md,
    # section 10): the first (a = 0.5 m) does, the second (a = 3 m) folds until |beta_1| =
    # pi/2, in 5.63 s on the slip-free plant.
    sc = preset("circle")
    sc = replace(sc, path=Circle(radius=0.6, laps=3.0), t_end=6.5,
                 robot=replace(sc.robot, link_length=0.5),
                 trailers=(replace(sc.robot.topology.trailers[0], link_length=3.0),))
    traj = run_scenario(sc, engine)
    assert traj.status is Status.JACKKNIFED and jackknifed_hitch(traj) == 1
    assert "beta_1" in traj.message
    assert np.abs(traj["beta"]).max() < 0.5  # the first hitch is far from it
    if engine == "analytic":  # stopped in the period that would cross the limit
        reached = traj["t"][-1]
        assert abs(traj["beta_1"][-1]) == pytest.approx(HITCH_LIMIT, abs=0.01)
    else:  # drove on; judged at the first sample past the limit, still on its path
        limit = traj.meta["regime"]["hitch_limit"]
        reached = limit["t_s"]
        assert limit["hitch"] == 1 and traj["t"][-1] > reached
        assert limit["left_path_t_s"] is None or limit["left_path_t_s"] >= reached
        assert traj.message.startswith(f"t = {reached:.4f} s: hitch 1 (beta_1) reached")
        assert len(contact_wheels(traj)) == 6  # the regime counts every wheel of the train
    # the two plants agree to the contact creep: both reach it within 0.1 s of 5.63 s
    assert reached == pytest.approx(5.63, abs=0.1)


def test_a_mujoco_batch_judges_the_case_that_jackknifes_apart_from_the_others() -> None:
    # R = 0.4 m < a / 2 = 0.5 m: the one trailer folds (5.29 s slip-free); a = 0.3 m settles.
    sc = replace(preset("circle"), t_end=5.5, path=Circle(radius=0.4, laps=1.0))
    folded, rolled = run_batch([sc, replace(sc, robot=replace(sc.robot, link_length=0.3))],
                               "mujoco")
    assert folded.status is Status.JACKKNIFED and jackknifed_hitch(folded) == 0
    assert folded.message.startswith("t = 5.2") and "hitch 0 (beta)" in folded.message
    assert rolled.status is not Status.JACKKNIFED and jackknifed_hitch(rolled) is None
    assert "hitch_limit" not in rolled.meta["regime"]
