"""A case's run does not depend on the batch it runs in: the same case alone, in a batch of 3
and in a batch of 8, at different slots and on 1 or 2 native threads, and loaded into a slot
that held other cases before it (slot refill), gives the same trajectory bit for bit (every
column, status and message), on every engine with a batched plant; so do cases that start
in refilled slots while the other slots' cases run on, each on its own clock. Its start
offset comes from its identity (:func:`ttwr_mj.studies.ensemble.perturbation` of its
friction), not from its slot. This is what lets a sweep split its cases into batches of any
size (``jobs/sweep.py``) and a resumed sweep rerun a case in another batch."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.sim.config import preset
from ttwr_mj.sim.engines import get, make_batch, names
from ttwr_mj.sim.loop import run_batch_closed_loop
from ttwr_mj.sim.run import make_controller, run_batch
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.ensemble import perturbation

#: Frictions of the cases: slip-free (1.0, 0.7, ...) and past the cycloid's onset (0.05, 0.1),
#: so that the batches mix cases that slip with cases that roll.
FRICTIONS = (0.05, 0.3, 1.0, 0.7, 0.1, 0.5, 0.9, 0.2)
#: The case compared (friction 1.0) and where it sits: alone, slot 1 of 3, slot 7 of 8.
CASE = 2
LAYOUTS = ((CASE,), (0, CASE, 1), (0, 1, 3, 4, 5, 6, 7, CASE))
T_END = 0.4  # [s]: 200 control periods, enough for the slipping cases to differ
BATCHED = [n for n in names() if get(n).make_batch is not None]


def _runs(engine: str, layout: tuple[int, ...], nthread: int, slots: int | None = None):
    base = replace(preset("cycloid"), t_end=T_END)
    scenarios = [replace(base, ground=replace(base.ground, friction=FRICTIONS[i]))
                 for i in layout]
    offsets = [perturbation({"friction": FRICTIONS[i]}, 1) for i in layout]
    return run_batch(scenarios, engine, nthread=nthread, offsets=offsets, slots=slots)


def _same(got, alone, where) -> None:
    assert (got.status, got.message) == (alone.status, alone.message), where
    assert got.columns == alone.columns
    for column in alone.columns:
        assert np.array_equal(got[column], alone[column], equal_nan=True), (where, column)


@pytest.mark.parametrize("engine", BATCHED)
def test_a_case_gives_the_same_run_whatever_its_batch_slot_and_threads(engine: str) -> None:
    alone = _runs(engine, LAYOUTS[0], 1)[0]
    for layout, nthread in ((LAYOUTS[1], 1), (LAYOUTS[2], 2)):
        _same(_runs(engine, layout, nthread)[layout.index(CASE)], alone, (engine, layout))
    # the 8 cases on 3 slots: the case, last, starts in a slot that held two cases before
    _same(_runs(engine, LAYOUTS[2], 2, slots=3)[-1], alone, (engine, "refilled"))


class _Stops:
    """The paper's controller of ``scenario`` (scalar), raising at ``t >= stop`` [s]: its case
    ends there (``error``) and frees its slot while the others run."""

    def __init__(self, scenario: Scenario, stop: float) -> None:
        self.inner, self.stop = make_controller(scenario), stop

    def reset(self, scenario: Scenario) -> None:
        self.inner.reset(scenario)

    def __call__(self, obs):
        if obs.t >= self.stop:
            raise RuntimeError("stopped")
        return self.inner(obs)


@pytest.mark.parametrize("engine", BATCHED)
def test_cases_started_while_other_slots_run_give_their_runs_alone(engine: str) -> None:
    # 5 cases on 2 slots with controllers of their own; cases 0 and 2 end early (their
    # controllers raise at 0.05 and 0.13 s), so cases 2, 3 and 4 start in refilled slots at
    # other times than the case beside them: the slots' clocks differ
    base = replace(preset("cycloid"), t_end=0.2)
    scenarios = [replace(base, ground=replace(base.ground, friction=f))
                 for f in (1.0, 0.3, 0.7, 0.1, 0.5)]
    stops = (0.05, 1.0, 0.13, 1.0, 1.0)
    starts = np.array([[*base.path.start_pose(), 0.0]] * 5) \
        + [perturbation({"friction": sc.ground.friction}, 1) for sc in scenarios]

    controllers = [_Stops(sc, t) for sc, t in zip(scenarios, stops, strict=True)]
    refilled = run_batch_closed_loop(make_batch(scenarios, engine, slots=2), controllers,
                                     scenarios, starts=starts)
    assert [tr.message.endswith("RuntimeError: stopped") for tr in refilled] == \
        [True, False, True, False, False]
    for i, sc in enumerate(scenarios):  # alone: reset, not loaded, on the shared clock
        plant = make_batch([sc], engine)
        plant.reset(*starts[i])
        _same(refilled[i], run_batch_closed_loop(plant, [_Stops(sc, stops[i])], [sc])[0],
              (engine, i))


@pytest.mark.parametrize("changes", [{}, {"disturbance": "d1"}, {"disturbance": "d2"},
                                     {"gains": {"anti_windup": True, "allocation": "steering"}}])
def test_the_vectorised_controller_restarts_a_slot_on_its_own_clock(changes: dict) -> None:
    # slip-free cases of other robots; the first fails at once (|mu phi0| at the singularity)
    # and the second at 0.35 s (but with the anti-windup), so the cases after them start in
    # their slots while the others run: the paper's controller (one instance, on arrays)
    # sees one time per slot
    base = replace(preset("cycloid"), t_end=T_END)
    if "gains" in changes:
        changes = {"gains": replace(base.gains, **changes["gains"])}
    base = replace(base, **changes)
    cases = ((0.5, 3.14), (0.9, 1.74), (0.2, 0.3), (0.0, 0.0), (0.4, -0.2))  # (mu, phi0)
    scenarios = [replace(base, robot=replace(base.robot, mu=mu), phi0=phi)
                 for mu, phi in cases]
    refilled = run_batch(scenarios, "analytic", slots=2)
    assert refilled[0].status == "jackknifed" and len(refilled[0]["t"]) == 2
    for sc, got in zip(scenarios, refilled, strict=True):
        _same(got, run_batch([sc], "analytic")[0], sc.phi0)
