"""Stories of the batched MuJoCo plant: each case is the plant run alone, a wheel with more
contacts than its sensors hold is an error, and a reset forgets the last run's warnings (the
batch benchmark's ceiling: tests/bench/test_bench_runs.py); a state that breaks a limit
fails its case and only it."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.errors import ModelError
from ttwr_mj.plants.mujoco import contacts
from ttwr_mj.plants.mujoco.batch import BatchMujocoPlant
from ttwr_mj.plants.mujoco.plant import LIMITS
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_batch, run_scenario


@pytest.mark.parametrize("actuator", ["ideal", "motor"])
def test_a_batched_case_gives_the_trajectory_of_the_same_case_run_alone(actuator) -> None:
    # One batch of three frictions: with ideal torques the lowest rears up early (tipped)
    # and is frozen while the others go on (with motors it skids on). Each case must be the
    # MujocoPlant run of the same scenario. (At friction 0.05 the ideal torques, unlimited,
    # rear the tractor up at t = 0.99 s; before model 0.4.0 its hopping wheels threw it off
    # the ground within 0.8 s.)
    base = replace(preset("cycloid"), t_end=1.2, actuator=actuator)
    scenarios = [replace(base, ground=replace(base.ground, friction=f)) for f in (1.0, 0.6, 0.05)]
    batched = run_batch(scenarios, "mujoco")
    alone = [run_scenario(sc, "mujoco") for sc in scenarios]
    if actuator == "ideal":  # the story needs a run that goes on (1.2 s of the path: an
        assert {str(tr.status) for tr in alone} >= {"incomplete", "tipped"}  # incomplete)
    for b, a in zip(batched, alone, strict=True):
        assert (b.status, b.message) == (a.status, a.message)
        assert b.columns == a.columns
        assert len(b) == len(a)
        # every column, to rounding (the batch's controller interpolates with np.interp)
        for col in a.columns:
            np.testing.assert_allclose(b[col], a[col], rtol=1e-9, atol=1e-9, err_msg=col)
    assert batched[0].meta["plant"]["batch"]["size"] == 3


def test_a_wheel_touching_at_more_points_than_its_sensor_holds_is_an_error(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # A cylinder wheel stands on two rim points. With sensors of one slot the second contact
    # would be dropped from the loads and slips without a word: decoding must refuse.
    sc = preset("cycloid")
    settings = replace(sc.mujoco, wheel_shape="cylinder")
    plant = BatchMujocoPlant([sc.robot], [settings])
    assert plant.decode(plant.sample()).shape == (1, len(plant.columns))
    monkeypatch.setitem(contacts.CONTACT_SLOTS, "cylinder", 1)
    narrow = BatchMujocoPlant([sc.robot], [settings])
    with pytest.raises(ModelError, match="more than the 1 contact point"):
        narrow.decode(narrow.sample())


def test_a_reset_batch_forgets_the_warnings_of_its_last_run() -> None:
    sc = preset("cycloid")
    plant = BatchMujocoPlant([sc.robot] * 2, [sc.mujoco] * 2)
    plant.batch.warning[0, 0, 1] = 3  # as if case 0 had warned in an earlier run
    plant.reset(*sc.path.start_pose(), 0.0)
    torque = np.full(2, 0.1)
    plant.advance(torque, torque, np.ones(2, dtype=bool))
    assert not plant.failed().any()
    plant.batch.warning[1, 0, 1] = 1  # a warning in this run fails its case, and only it
    plant.advance(torque, torque, np.ones(2, dtype=bool))
    assert plant.failed().tolist() == [False, True]
    assert plant.failure(1)[1].startswith("MuJoCo warning at t = ")


@pytest.mark.parametrize("what", ["tractor tilt", "trailer tilt", "P high", "Q low",
                                  "P sunk", "NaN"])
def test_the_batch_fails_the_one_case_whose_state_breaks_a_limit(what: str) -> None:
    # The batch checks its states in a few reductions over every case and only then looks
    # for the cases (LIMITS.unphysical_array, LIMITS.verdict). Whichever limit one case's
    # sensors break, that case, and only it, must fail with the verdict of its reading.
    sc = preset("cycloid")
    plant = BatchMujocoPlant([sc.robot] * 3, [sc.mujoco] * 3)
    plant.reset(*sc.path.start_pose(), 0.0)
    sen, r = plant.sensors, sc.robot.wheel_radius
    sd = plant._sd = plant._sd.copy()  # the reading the check reads, made writable
    tilt = 0.5 * (LIMITS.max_tilt + math.pi / 2)  # past the limit, not upside down
    change = {
        "tractor tilt": {sen.tractor_quat: math.cos(tilt / 2), sen.tractor_quat + 1:
                         math.sin(tilt / 2), sen.tractor_quat + 2: 0.0,
                         sen.tractor_quat + 3: 0.0},
        "trailer tilt": {sen.trailer_quat: math.cos(tilt / 2), sen.trailer_quat + 1: 0.0,
                         sen.trailer_quat + 2: math.sin(tilt / 2), sen.trailer_quat + 3: 0.0},
        "P high": {sen.tractor_pos + 2: r * (1.0 + 1.01 * LIMITS.max_height_error)},
        "Q low": {sen.trailer_pos + 2: r * (1.0 - 1.01 * LIMITS.max_height_error)},
        "P sunk": {sen.tractor_pos + 2: -r},
        "NaN": {sen.tractor_linvel: math.nan},
    }[what]
    for column, value in change.items():
        sd[1, column] = value
    expected = LIMITS.verdict(sd[1].tolist(), float(plant.batch.bind("time")[1]), sen, r)
    plant._update(np.ones(3, dtype=bool))  # the check after a step, on the edited reading
    assert plant.failed().tolist() == [False, True, False]
    assert plant.failure(1) == expected
    assert plant.failure(0) is None and plant.failure(2) is None
