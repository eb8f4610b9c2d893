"""Runs of scenarios: the controller of a scenario (the paper's, or the user's class of
``Scenario.controller_class``), and one run (:func:`run_scenario`) or many runs at once
(:func:`run_batch`) on the plant of any registered engine (:mod:`ttwr_mj.sim.engines`), each
with its metadata and the status of its physical regime (:func:`ttwr_mj.core.regime.judge`).
A batch runs on the engine's batched plant, or case by case where the engine has none. The
batched runs may drive every case with the controller of one nominal robot
(``controller_robot``): plants whose parameters differ from the model the controller knows
(a user's controller is reset with scenarios of that robot). A batch calls the paper's
controller (or a user's class that declares ``vectorised = True``) once per control period
on arrays, and any other user's controller case by case, one instance per case.

The scenario's ``actuator`` decides the drives of the plants and what the controller knows
of them (:attr:`Scenario.drive`); its ground reaches the plants with contacts only.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ttwr_mj.core.chain import ChainModel
from ttwr_mj.core.contract import TorqueController
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.paper_controller import PaperController
from ttwr_mj.core.params import Ground, RobotParams
from ttwr_mj.core.regime import judge
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.plants.base import Plant
from ttwr_mj.sim import engines
from ttwr_mj.sim.engines import make_plant
from ttwr_mj.sim.loop import run_batch_closed_loop, run_closed_loop
from ttwr_mj.sim.provenance import versions
from ttwr_mj.sim.scenario import Scenario

__all__ = [
    "batch_controller",
    "make_controller",
    "run_batch",
    "run_scenario",
]


def make_controller(scenario: Scenario, model: SlipFreeModel | None = None
                    ) -> TorqueController:
    """The controller of the scenario: a new instance of its ``controller_class``, or the
    paper's controller computed from the slip-free model of its robot, or of its train
    (:class:`~ttwr_mj.core.chain.ChainModel`), or from ``model`` (e.g. a
    :meth:`SlipFreeModel.batch` model for many robots at once)."""
    if scenario.controller_class is not None:
        return scenario.controller_class.build()
    if model is None:
        model = ChainModel(scenario.topology) if scenario.trailers else \
            SlipFreeModel(scenario.robot)
    return PaperController(
        model, scenario.path, scenario.speed_target,
        scenario.gains, target=scenario.target, disturbance=scenario.disturbance,
        horizon=scenario.duration, motor=scenario.drive,
    )


def run_scenario(
    scenario: Scenario, engine: str = "analytic", *, plant: Plant | None = None,
    t_end: float | None = None, progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """Run the scenario on one plant and return its trajectory (with full metadata).

    ``plant`` replaces the plant of ``engine`` (e.g. a wrapper that records frames), and
    ``t_end`` [s] the scenario's time limit (the controller's preview still spans the
    scenario's duration); ``progress(t)`` is called at each recorded sample (simulated time
    t [s]).
    """
    plant = plant or make_plant(scenario, engine)
    controller = make_controller(scenario)
    x, y, heading = scenario.path.start_pose()
    plant.reset(x, y, heading, scenario.phi0)
    meta = {
        "engine": engine,
        "scenario": scenario.describe(),
        "plant": plant.meta(),
        "versions": versions(),
    }
    return judge(scenario.path, run_closed_loop(plant, controller, scenario, t_end=t_end,
                                                meta=meta, progress=progress))


def batch_controller(scenario: Scenario, robots: Sequence[RobotParams],
                     controller_robot: RobotParams | None = None, slots: int | None = None
                     ) -> TorqueController | list[TorqueController]:
    """The controller of a batch of ``scenario`` with one case per robot: the paper's on
    arrays (the torque map of each case's robot, :meth:`SlipFreeModel.batch`, or of
    ``controller_robot`` for every case; the scenario's path, speed target and gains),
    one instance of a user's vectorised class, or one instance per case of any other.
    ``slots``: the slots of a batch that refills them (default one per robot): the
    paper's torque map then holds the first ``slots`` robots' and takes each case's robot
    as it starts in a slot (:meth:`PaperController.restart`)."""
    user = scenario.controller_class
    if user is not None:
        return user.build() if user.vectorised else [user.build() for _ in robots]
    if controller_robot is not None:
        return make_controller(scenario, SlipFreeModel(controller_robot))
    return make_controller(scenario, SlipFreeModel.batch(list(robots[:slots])))


def _seen(scenarios: Sequence[Scenario], controller_robot: RobotParams | None
          ) -> list[Scenario]:
    """The scenarios the controllers are reset with: the cases', with ``controller_robot``
    as their robot when one is given (a user's controller then knows only that one)."""
    if controller_robot is None:
        return list(scenarios)
    return [replace(sc, robot=controller_robot) for sc in scenarios]


def _controller_meta(controller_robot: RobotParams | None) -> dict[str, Any]:
    return {} if controller_robot is None else {"controller_robot": controller_robot.to_dict()}


def _shared(scenario: Scenario, engine: engines.Engine) -> dict[str, Any]:
    """What the cases of one batch must share: the record of the scenario with the robot,
    the initial hitch angle, the ground's frictions and the engine's ``per_case`` settings
    set to their defaults."""
    ground = Ground(patches=[replace(p, friction=1.0) for p in scenario.ground.patches])
    changes: dict[str, Any] = {"robot": RobotParams(), "phi0": 0.0, "ground": ground}
    if engine.settings_type is not None:
        default = engine.settings_type()
        changes["settings"] = {**scenario.settings, engine.name: replace(
            scenario.settings_for(engine.name),
            **{k: getattr(default, k) for k in engine.per_case})}
    return replace(scenario, **changes).describe()


def run_batch(
    scenarios: Sequence[Scenario], engine: str = "analytic", *, nthread: int = 1,
    deadline: float | None = None, meta: Callable[[int], dict[str, Any]] | None = None,
    controller_robot: RobotParams | None = None, offsets: Any = None,
    twin: Trajectory | None = None, slots: int | None = None,
) -> list[Trajectory]:
    """Run the scenarios on the plant of ``engine`` as one batch; one trajectory per scenario.

    Parameters
    ----------
    scenarios:
        N >= 1 scenarios that differ only in their robot, their initial hitch angle, their
        ground's frictions and the engine's ``per_case`` settings (MuJoCo: the tractor's
        centre of mass): the same path, speed target, gains, target, disturbance,
        durations, periods, drives, patch geometry and other settings.
    engine:
        A registered engine (:func:`ttwr_mj.sim.engines.names`); one that is not batched
        runs the cases one after the other.
    nthread:
        Native threads of the batch (MuJoCo).
    deadline:
        ``time.monotonic()`` value after which the run raises :class:`TimeoutError`
        (MuJoCo's batch).
    meta:
        Extra metadata of case i, merged into its trajectory's ``meta``.
    controller_robot:
        The robot whose slip-free model the controller uses in every case (a model that is
        wrong for the plants); default: each case's own robot.
    offsets:
        Start offsets (N, 4): (dx, dy) [m] of P, the heading and the hitch angle [rad] added
        to the path's start pose and each scenario's phi0, case by case (an ensemble's
        perturbed starts, :func:`ttwr_mj.studies.ensemble.perturbation`); default none.
    twin:
        The slip-free twin of the runs, which their trailers are judged against
        (:func:`ttwr_mj.core.regime.judge`); default: the trailers are not judged.
    slots:
        Most cases stepped at once: with fewer slots than scenarios the batch has ``slots``
        slots and refills each with the next case as its case ends (slot refill,
        :func:`ttwr_mj.sim.loop.run_batch_closed_loop`); default (None) one slot per case.
        The runs do not depend on it. A user's vectorised controller without
        ``restart(slot, scenario)`` gets one slot per case.

    Returns
    -------
    list of Trajectory
        Case i's trajectory: :func:`run_scenario` of ``scenarios[i]`` on ``engine``, to
        rounding (the vectorised controller interpolates the curvature table with
        ``np.interp``), with the metadata of ``run_scenario`` but the versions; with
        ``controller_robot``, its parameters under ``"controller_robot"``.
    """
    kind = engines.get(engine)
    if not scenarios:
        raise ParameterError("run_batch needs at least one scenario")
    first = scenarios[0]
    shared = _shared(first, kind)
    for sc in scenarios[1:]:
        if _shared(sc, kind) != shared:
            raise ParameterError(
                f"run_batch: scenario {sc.name!r} differs from {first.name!r} in more than "
                "its robot, phi0, ground frictions and the settings a batch may vary "
                f"({', '.join(kind.per_case) or 'none'} on {engine})")
    shift = (np.zeros((len(scenarios), 4)) if offsets is None
             else np.asarray(offsets, dtype=float).reshape(len(scenarios), 4))
    start = np.array([[*first.path.start_pose(), sc.phi0] for sc in scenarios]) + shift
    extra = [{**({} if offsets is None else {"start_offset": shift[i].tolist()}),
              **_controller_meta(controller_robot), **(meta(i) if meta else {})}
             for i in range(len(scenarios))]
    seen = _seen(scenarios, controller_robot)
    if kind.make_batch is None or first.trailers:  # the batched plants carry one trailer
        trajs = [_run_alone(sc, engine, pose, seen_sc, more)
                 for sc, pose, seen_sc, more in zip(scenarios, start, seen, extra, strict=True)]
    else:
        refill = slots is not None and slots < len(scenarios)
        robots = [sc.robot for sc in scenarios]
        controller = batch_controller(first, robots, controller_robot,
                                      slots=slots if refill else None)
        if refill and not isinstance(controller, list) \
                and not callable(getattr(controller, "restart", None)):
            refill = False  # a vectorised controller that cannot restart one slot
        plant = engines.make_batch(scenarios, engine, nthread=nthread, deadline=deadline,
                                   slots=slots if refill else None)
        if not refill:
            plant.reset(*start.T)
        trajs = run_batch_closed_loop(plant, controller, seen, starts=start if refill else None)
        for i, (sc, tr) in enumerate(zip(scenarios, trajs, strict=True)):
            tr.meta.update({"engine": engine, "scenario": sc.describe(), "plant": plant.meta(i),
                            **extra[i]})
    return [judge(first.path, tr, twin=twin) for tr in trajs]


def _run_alone(scenario: Scenario, engine: str, start: np.ndarray, seen: Scenario,
               extra: dict[str, Any]) -> Trajectory:
    """One case of a batch on an engine without a batched plant: its own plant from
    ``start`` (x, y, heading, phi), driven by the controller of the scenario it is ``seen``
    as (its robot is the controller's)."""
    plant = make_plant(scenario, engine)
    controller = make_controller(seen)
    plant.reset(*(float(v) for v in start))
    meta = {"engine": engine, "scenario": scenario.describe(), "plant": plant.meta(), **extra}
    return run_closed_loop(plant, controller, seen, meta=meta)
