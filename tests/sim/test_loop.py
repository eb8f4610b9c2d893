"""Stories of the closed-loop runners (sim/loop.py) at a failure: after a MuJoCo warning the
engine resets the state to the model's reference pose, and neither runner records that pose
as the run's last sample (the robot does not jump to the origin in the trajectory); every row
holds the commanded and the applied torques."""

from __future__ import annotations

import math
import re
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.trajectory import APPLIED_COLUMNS, Status
from ttwr_mj.plants.mujoco.batch import BatchMujocoPlant
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.loop import run_batch_closed_loop, run_closed_loop
from ttwr_mj.sim.run import batch_controller, make_controller, make_plant

BREAK_AT = 0.3  # [s] when the test corrupts the state


class Corrupting:
    """The scenario's controller, which sets an infinite velocity into the MuJoCo data once
    past ``BREAK_AT``: at the next step MuJoCo warns (mjWARN_BADQVEL) and resets the state."""

    vectorised = True  # in a batch: the wrapped paper controller on arrays

    def __init__(self, controller, qvel) -> None:
        self.controller, self.qvel, self.done = controller, qvel, False

    def reset(self, scenario) -> None:
        self.controller.reset(scenario)
        self.done = False

    def __call__(self, obs):
        if obs.t > BREAK_AT and not self.done:
            self.qvel[..., 0] = math.inf
            self.done = True
        return self.controller(obs)


@pytest.fixture
def in_tmp_dir(tmp_path, monkeypatch):
    """MuJoCo appends its warnings to MUJOCO_LOG.TXT in the working directory: keep it out."""
    monkeypatch.chdir(tmp_path)


@pytest.mark.usefixtures("in_tmp_dir")
def test_after_a_mujoco_warning_the_last_sample_is_not_the_reset_state():
    sc = replace(preset("cycloid"), t_end=1.0)
    plant = make_plant(sc, "mujoco")
    plant.reset(*sc.path.start_pose(), 0.0)
    controller = Corrupting(make_controller(sc), plant.data.qvel)
    traj = run_closed_loop(plant, controller, sc)
    assert traj.status is Status.DIVERGED and "mjWARN_BADQ" in traj.message
    # the message gives the time of the run, not the clock MuJoCo reset with the state
    when = float(re.match(r"MuJoCo warning at t = ([0-9.]+) s", traj.message).group(1))
    assert BREAK_AT <= when < BREAK_AT + 0.01
    # the reset state is P at the origin at time ~0; the last sample is the robot's
    assert traj["t"][-1] > BREAK_AT - sc.record_period
    assert np.all(np.diff(traj["t"]) > 0)
    start = sc.path.start_pose()
    assert math.hypot(traj["x"][-1] - start[0], traj["y"][-1] - start[1]) < 0.2
    assert math.hypot(traj["x"][-1], traj["y"][-1]) > 0.25  # not at the origin


@pytest.mark.usefixtures("in_tmp_dir")
def test_after_a_mujoco_warning_the_batch_keeps_the_last_sample_of_the_run():
    sc = replace(preset("cycloid"), t_end=1.0)
    plant = BatchMujocoPlant([sc.robot] * 2, [sc.mujoco] * 2, motor=sc.drive)
    plant.reset(*sc.path.start_pose(), 0.0)
    qvel = plant.batch.bind("qvel")
    controller = Corrupting(batch_controller(sc, [sc.robot] * 2), qvel[:1])
    trajs = run_batch_closed_loop(plant, controller, [sc] * 2)
    bad, good = trajs
    assert bad.status is Status.DIVERGED and "mjWARN_BADQ" in bad.message
    assert good.status is Status.OK and good["t"][-1] == pytest.approx(1.0)
    assert np.all(np.diff(bad["t"]) > 0) and bad["t"][-1] > BREAK_AT - sc.record_period
    assert math.hypot(bad["x"][-1], bad["y"][-1]) > 0.25  # not the reset pose at the origin
    assert bad["x"][-1] == pytest.approx(np.interp(bad["t"][-1], good["t"], good["x"]),
                                         abs=1e-9)


@pytest.mark.usefixtures("in_tmp_dir")
def test_a_case_runs_the_same_whether_its_neighbour_fails_or_not():
    """Once a case of the batch has failed, the others step by ids (``Batch.step(ids)``) and
    their samples take their own ``mj_forward``: case 1's run is bit for bit the one it has
    beside a neighbour that does not fail (tests/sim/test_batch_invariance.py: alone)."""
    sc = replace(preset("cycloid"), t_end=0.5)
    runs = []
    for corrupt in (False, True):
        plant = BatchMujocoPlant([sc.robot] * 2, [sc.mujoco] * 2, motor=sc.drive)
        plant.reset(*sc.path.start_pose(), 0.0)
        qvel = plant.batch.bind("qvel")
        controller = batch_controller(sc, [sc.robot] * 2)
        if corrupt:
            controller = Corrupting(controller, qvel[:1])
        runs.append(run_batch_closed_loop(plant, controller, [sc] * 2))
    assert runs[1][0].status is Status.DIVERGED
    calm, beside = runs[0][1], runs[1][1]
    assert beside.status is calm.status
    for column in calm.columns:
        assert np.array_equal(beside[column], calm[column], equal_nan=True), column


def test_every_row_holds_the_commanded_and_the_applied_torques():
    sc = replace(preset("cycloid"), t_end=0.5)
    plant = make_plant(sc, "analytic")
    plant.reset(*sc.path.start_pose(), 0.0)
    traj = run_closed_loop(plant, make_controller(sc), sc)
    for column in APPLIED_COLUMNS:
        assert column in traj.columns
    # the default drive does not bind on the cycloid: applied = commanded
    assert np.array_equal(traj["T_r_applied"], traj["T_r"])


@pytest.mark.usefixtures("in_tmp_dir")
def test_a_case_refilled_into_the_slot_of_a_mujoco_warning_runs_as_alone():
    """One slot, two cases: the first is corrupted at ``BREAK_AT`` (MuJoCo warns and resets
    the slot's data, clock included); the second, loaded into that slot as the first ends,
    runs bit for bit as it does alone, and the first's message gives the time of its own
    run."""
    sc = replace(preset("cycloid"), t_end=0.5)
    start = np.array([[*sc.path.start_pose(), 0.0]] * 2)
    plant = BatchMujocoPlant([sc.robot] * 2, [sc.mujoco] * 2, motor=sc.drive, slots=1)
    controllers = [Corrupting(make_controller(sc), plant.batch.bind("qvel")[:1]),
                   make_controller(sc)]
    bad, refilled = run_batch_closed_loop(plant, controllers, [sc] * 2, starts=start)
    assert bad.status is Status.DIVERGED and "mjWARN_BADQ" in bad.message
    when = float(re.match(r"MuJoCo warning at t = ([0-9.]+) s", bad.message).group(1))
    assert BREAK_AT <= when < BREAK_AT + 0.01
    alone = BatchMujocoPlant([sc.robot], [sc.mujoco], motor=sc.drive)
    alone.reset(*start[1])
    calm = run_batch_closed_loop(alone, [make_controller(sc)], [sc])[0]
    assert refilled.status is calm.status and refilled["t"][0] == 0.0
    for column in calm.columns:
        assert np.array_equal(refilled[column], calm[column], equal_nan=True), column
