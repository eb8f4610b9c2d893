"""The vectorised closed loop: many cases in one integration, each one the same run as alone.

A batch case does the arithmetic of the scalar run (same model formulas on arrays, the same
RK4 step, the controller's array path), so its trajectory must equal the scalar
AnalyticPlant's to rounding, including a case that stops early while the others go on.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.curves import Circle
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.model import BETA_LIMIT, SingularityError
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.trajectory import Status
from ttwr_mj.plants.analytic import AnalyticPlant, BatchAnalyticPlant
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.loop import run_batch_closed_loop
from ttwr_mj.sim.run import make_controller, run_batch, run_scenario


def assert_same_run(batch, alone) -> None:
    assert batch.status == alone.status
    assert batch.message == alone.message
    assert batch.columns == alone.columns
    assert len(batch) == len(alone)
    for column in alone.columns:
        np.testing.assert_allclose(batch[column], alone[column], rtol=0, atol=1e-9,
                                   err_msg=column)


def test_a_batch_case_equals_the_same_case_run_alone_when_one_stops_early() -> None:
    # On a circle too tight for a 1 m link (R = 0.4 m) beta = phi / 2 reaches pi/2 after
    # about 5 s and that case stops; the two short-link cases go on to the end of the path.
    sc = replace(preset("circle"), path=Circle(radius=0.4, laps=2.0))
    robots = [RobotParams(link_length=1.0, mu=0.5), RobotParams(link_length=0.3, mu=0.5),
              RobotParams(link_length=0.3, mu=-2.0)]
    batch = run_batch([replace(sc, robot=r) for r in robots])
    alone = [run_scenario(replace(sc, robot=r)) for r in robots]
    for b, a in zip(batch, alone, strict=True):
        assert_same_run(b, a)
    singular, *finished = batch
    assert singular.status == Status.JACKKNIFED
    for run in finished:
        assert run.status == Status.OK
        assert run["s"][-1] >= sc.path.length  # stopped at the end of the path ...
        assert run["t"][-1] > singular["t"][-1] + 1.0  # ... long after the singular case


def test_batch_cases_with_different_links_and_mu_stop_together_at_t_end() -> None:
    sc = replace(preset("cycloid"), t_end=3.0)
    robots = [RobotParams(link_length=0.2, mu=0.0), RobotParams(link_length=0.8, mu=-8.0),
              RobotParams(link_length=0.5, mu=0.8)]
    batch = run_batch([replace(sc, robot=r) for r in robots])
    for robot, b in zip(robots, batch, strict=True):
        assert_same_run(b, run_scenario(replace(sc, robot=robot)))
        assert b["t"][-1] == pytest.approx(3.0, abs=1e-9)
        assert b.meta["scenario"]["robot"] == robot.to_dict()
    # Different robots, different trailers: the batch did not mix the cases up.
    assert np.abs(batch[0]["x0"] - batch[1]["x0"]).max() > 0.01


def test_a_per_case_initial_hitch_angle_is_the_scalar_run_from_that_angle() -> None:
    sc = replace(preset("cycloid"), t_end=2.0)
    robot = RobotParams(link_length=0.4, mu=-4.0)
    batch = run_batch([replace(sc, robot=robot, phi0=p) for p in (0.0, 0.2)])
    assert_same_run(batch[1], run_scenario(replace(sc, robot=robot, phi0=0.2)))
    assert batch[0]["phi"][0] == 0.0
    assert batch[1]["phi"][0] == 0.2


def test_the_batch_plant_flags_each_case_and_freezes_only_that_one() -> None:
    robots = [RobotParams(link_length=0.4, mu=0.5)] * 3
    plant = BatchAnalyticPlant(robots)
    plant.reset(0.0, 0.0, 0.0, np.array([0.0, 0.0, 1.5]))  # case 2: |beta| = 0.75 rad
    all_on = np.ones(3, dtype=bool)
    plant.advance(np.array([np.nan, 0.1, 0.1]), np.array([0.0, 0.1, 0.1]), all_on)
    np.testing.assert_array_equal(plant.failed(), [True, False, False])
    status, message = plant.failure(0)
    assert status == Status.DIVERGED
    assert "non-finite state" in message
    assert plant.failure(1) is None
    # An inactive case keeps its state while the active one moves.
    _, s_before, v_before, *_ = plant.measure()
    s_before, v_before = s_before.copy(), v_before.copy()
    plant.advance(np.full(3, 0.5), np.full(3, 0.5), np.array([True, False, True]))
    _, s_after, v_after, *_ = plant.measure()
    assert v_after[1] == v_before[1]
    assert s_after[1] == s_before[1]
    assert v_after[2] > v_before[2]


def test_the_batch_plant_reports_the_singularity_per_case() -> None:
    robots = [RobotParams(link_length=0.4, mu=-8.0), RobotParams(link_length=0.4, mu=0.0)]
    plant = BatchAnalyticPlant(robots)
    plant.reset(0.0, 0.0, 0.0, 0.2)  # beta = -1.6 rad for mu = -8: past the limit
    np.testing.assert_array_equal(plant.failed(), [True, False])
    status, message = plant.failure(0)
    assert status == Status.JACKKNIFED
    assert "pi/2" in message


def test_a_runge_kutta_stage_past_the_singularity_raises_singularity_error() -> None:
    # An ArithmeticError, so that the scalar plant's ``except ArithmeticError`` (which turns
    # any arithmetic failure of a step into Status.JACKKNIFED, the hitch limit) still catches it.
    assert issubclass(SingularityError, ArithmeticError)
    plant = AnalyticPlant(RobotParams(link_length=0.4, mu=0.5))
    phi = 1.01 * BETA_LIMIT / 0.5
    with pytest.raises(SingularityError, match=r"^beta reached the singularity pi/2$"):
        plant._rhs([0.0, 0.0, 0.0, phi, 0.5, 0.0, 0.0], 0.0, 0.0)


def test_the_runner_wants_one_meta_dict_per_case() -> None:
    sc = preset("cycloid")
    plant = BatchAnalyticPlant([sc.robot, sc.robot])
    with pytest.raises(ParameterError, match=r"run_batch_closed_loop: 1 meta dicts for 2 cases"):
        run_batch_closed_loop(plant, make_controller(sc), [sc, sc], t_end=1.0, meta=[{}])


def test_a_batch_that_refills_its_slots_refuses_what_it_cannot_run() -> None:
    sc = preset("cycloid")
    refused = r"BatchAnalyticPlant\.slots = .* must be an integer in \[1, 2\]"
    for slots in (0, 3, 1.5, True):
        with pytest.raises(ParameterError, match=refused):
            BatchAnalyticPlant([sc.robot, sc.robot], slots=slots)
    plant = BatchAnalyticPlant([sc.robot, sc.robot], slots=1)
    with pytest.raises(ParameterError, match=r"starts of shape \(2, 3\) for 2 cases"):
        run_batch_closed_loop(plant, make_controller(sc), [sc, sc], starts=np.zeros((2, 3)))

    class Plain:  # vectorised, but it cannot restart one slot
        vectorised = True

        def reset(self, scenario) -> None: ...

        def __call__(self, obs):
            return np.zeros(1), np.zeros(1)

    with pytest.raises(ParameterError, match=r"has no restart\(slot, scenario\)"):
        run_batch_closed_loop(plant, Plain(), [sc, sc], starts=np.zeros((2, 4)))


@pytest.mark.slow
def test_a_hitch_mode_too_stiff_for_the_step_is_a_numerical_failure_not_a_regime() -> None:
    # The hitch relaxes at v g'(phi) ~ v / (a (1 - mu)); RK4 at h = 2 ms diverges once that
    # times h passes 2.785. On the cycloid (v up to 1.36 m/s) a 0.8 mm link crosses it at
    # t = 1.0 s: the run must stop as diverged, naming the stiffness, on both plants, and a
    # 2 mm link (v h / a = 1.4) must still run to the end of the path.
    sc = preset("cycloid")
    short = replace(sc, robot=replace(sc.robot, link_length=0.0008))
    alone = run_scenario(short, "analytic")
    assert alone.status == Status.DIVERGED
    assert "too stiff for the integration step" in alone.message
    assert float(np.abs(alone["v"]).max()) < 2.0  # stopped before the state blew up
    batch = run_batch([replace(sc, robot=r)
                       for r in (short.robot, replace(sc.robot, link_length=0.002))])
    assert batch[0].status == Status.DIVERGED and batch[0].message == alone.message
    assert batch[1].status == Status.OK
