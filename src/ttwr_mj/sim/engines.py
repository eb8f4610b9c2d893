"""The engines: the plants a scenario can run on, registered by name with what they can do.

An :class:`Engine` carries its name, the type of its settings (a frozen dataclass, the
scenario's ``settings[name]`` and the scenario file's ``[name]`` section; None: it has none),
how it builds its plant for a scenario (``make``) and, where it steps many cases at once, its
batched plant (``make_batch``), what it checks of a scenario before it runs (``check``) and its
:class:`Capabilities`. Studies, the command line and the Gymnasium environment ask an engine
for its capabilities, never for its name. Three ship: ``analytic`` (the slip-free plants of
:mod:`ttwr_mj.plants.analytic`), ``mujoco`` (:mod:`ttwr_mj.plants.mujoco`, imported only
when a MuJoCo plant is built or checked) and ``tyre`` (the tyre-force plants of
:mod:`ttwr_mj.plants.tyre`, ``docs/tyre.md``). A new plant registers one more
(:func:`register`; ``docs/house.md``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, fields
from typing import TYPE_CHECKING

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import WHEELS, MujocoSettings
from ttwr_mj.plants.analytic import AnalyticPlant, BatchAnalyticPlant, ChainPlant
from ttwr_mj.plants.base import BatchPlant, Plant
from ttwr_mj.plants.tyre.batch import make_batch_tyre_plant
from ttwr_mj.plants.tyre.model import TyreModel
from ttwr_mj.plants.tyre.params import TyreParams
from ttwr_mj.plants.tyre.plant import make_tyre_plant

if TYPE_CHECKING:
    from ttwr_mj.sim.scenario import Scenario

__all__ = ["Capabilities", "Engine", "check_scenario", "get", "make_batch", "make_plant",
           "names", "register", "unregister"]


@dataclass(frozen=True)
class Capabilities:
    """What an engine's plant can do.

    ``contacts``: it models the wheels' contact with the ground (its trajectories carry the
    contact columns, its runs the contact metrics, and the ground's friction acts on it; a
    plant without contacts ignores the ground). ``patches``: it builds the ground's patches
    (one with contacts but no patches refuses a ground with patches). ``batched``: it has a
    batched plant (``make_batch``; a batch of any other engine runs case by case).
    ``slip_free``: its plant is the slip-free model (the analytic twin of any other run).
    ``trains``: it runs a tractor with further trailers (:attr:`Scenario.trailers
    <ttwr_mj.sim.scenario.Scenario.trailers>`; an engine without refuses them); a train runs
    case by case (the batched plants carry one trailer).
    """

    contacts: bool
    patches: bool
    batched: bool
    slip_free: bool
    trains: bool = False


@dataclass(frozen=True)
class Engine:
    """A registered plant (see the module docstring).

    ``make(scenario)`` returns a :class:`~ttwr_mj.plants.base.Plant` for a checked scenario,
    ``make_batch(scenarios, nthread=, deadline=, slots=)`` a
    :class:`~ttwr_mj.plants.base.BatchPlant` of the scenarios' cases on ``slots`` slots
    (None: one per case; None for ``make_batch``: not batched); ``check(scenario)`` raises
    ParameterError for a scenario the engine cannot run (None: it can run any);
    ``per_case`` names the fields of its settings that may differ between the cases of one
    batch (besides the robot, the initial hitch angle and the ground's frictions); ``title``
    is its name in figures and tables (default: ``name``). ``record_defaults``: whether a
    scenario's record (:meth:`~ttwr_mj.sim.scenario.Scenario.describe`) holds the engine's
    settings when the scenario gives none of its own (their defaults); False records them
    only where the scenario gives them, so that registering the engine leaves the records of
    every other scenario, and the results that hold them, as they were (the tyre's).
    ``static_loads(scenario)``: each wheel's static normal load [N] on this plant, which the
    Coulomb estimate of a run on it uses (None: it has no contacts); ``slip_floor(scenario)``:
    its documented steady lateral slip [m/s] per unit speed x yaw rate of a rolling axle
    (MuJoCo's soft contacts; None: none documented, and a friction sweep takes its high-friction
    plateau as measured). ``batch_size``: the slots a batch of its cases takes unless a study
    is told otherwise (``--batch``); MuJoCo's is measured (``docs/choices.md``, "Why 64 cases
    a batch").
    """

    name: str
    capabilities: Capabilities
    make: Callable[[Scenario], Plant]
    make_batch: Callable[..., BatchPlant] | None = None
    settings_type: type | None = None
    check: Callable[[Scenario], None] | None = None
    per_case: tuple[str, ...] = ()
    title: str = ""
    record_defaults: bool = True
    static_loads: Callable[[Scenario], dict[str, float]] | None = None
    slip_floor: Callable[[Scenario], float] | None = None
    batch_size: int = 32

    def __post_init__(self) -> None:
        object.__setattr__(self, "title", self.title or self.name)
        if not isinstance(self.name, str) or not self.name.isidentifier():
            raise ParameterError(f"Engine.name = {self.name!r} must be a Python identifier "
                                 "(it names a section of scenario files)")
        if self.capabilities.batched != (self.make_batch is not None):
            raise ParameterError(f"Engine({self.name!r}): capabilities.batched = "
                                 f"{self.capabilities.batched} but make_batch is "
                                 f"{'None' if self.make_batch is None else 'given'}")
        known = () if self.settings_type is None else [f.name for f in fields(self.settings_type)]
        for name in self.per_case:
            if name not in known:
                raise ParameterError(f"Engine({self.name!r}).per_case: {name!r} is not a field "
                                     f"of its settings (fields: {', '.join(known) or 'none'})")


_REGISTRY: dict[str, Engine] = {}


def register(engine: Engine) -> Engine:
    """Register ``engine`` under its name and return it; a name taken raises ParameterError."""
    if not isinstance(engine, Engine):
        raise ParameterError(f"engine = {engine!r} is not an Engine")
    if engine.name in _REGISTRY:
        raise ParameterError(f"engine = {engine.name!r} is registered already")
    _REGISTRY[engine.name] = engine
    return engine


def unregister(name: str) -> None:
    """Remove the engine ``name`` (a test's own plant, in its teardown)."""
    get(name)
    del _REGISTRY[name]


def get(name: str) -> Engine:
    """The engine registered as ``name``; else ParameterError naming the registered ones."""
    try:
        return _REGISTRY[name]
    except (KeyError, TypeError):
        raise ParameterError(f"engine = {name!r} is not one of {', '.join(names())}") from None


def names() -> tuple[str, ...]:
    """The registered engines' names, in the order they were registered."""
    return tuple(_REGISTRY)


def check_scenario(scenario: Scenario, name: str) -> Scenario:
    """Return ``scenario`` if the engine ``name`` can run it, else raise ParameterError: an
    engine with contacts but no patches refuses a ground with patches, and the engine's own
    ``check`` runs (on MuJoCo: the control period is whole physics steps, the robot
    compiles and its tractor's yaw inertia about its centre of mass is positive)."""
    engine = get(name)
    caps = engine.capabilities
    if scenario.ground.patches and caps.contacts and not caps.patches:
        raise ParameterError(
            f"Scenario({scenario.name!r}).ground.patches: the {name} engine has no ground "
            f"patches ({len(scenario.ground.patches)} given; engines with patches: "
            f"{', '.join(n for n in names() if get(n).capabilities.patches) or 'none'})")
    if scenario.trailers and not caps.trains:
        raise ParameterError(
            f"Scenario({scenario.name!r}).trailers: the {name} engine runs one trailer "
            f"({len(scenario.trailers)} more given; engines with trains: "
            f"{', '.join(n for n in names() if get(n).capabilities.trains) or 'none'})")
    if engine.check is not None:
        engine.check(scenario)
    return scenario


def make_plant(scenario: Scenario, name: str) -> Plant:
    """The plant of the engine ``name`` for the scenario, checked first."""
    return get(name).make(check_scenario(scenario, name))


def make_batch(scenarios: Sequence[Scenario], name: str, *, nthread: int = 1,
               deadline: float | None = None, slots: int | None = None) -> BatchPlant:
    """The batched plant of the engine ``name``, one case per (checked) scenario, on
    ``slots`` slots (None: one per case); an engine that is not batched raises
    ParameterError."""
    engine = get(name)
    if engine.make_batch is None:
        raise ParameterError(f"engine = {name!r} has no batched plant")
    for sc in scenarios:
        check_scenario(sc, name)
    return engine.make_batch(scenarios, nthread=nthread, deadline=deadline, slots=slots)


# ------------------------------------------------------------------------------ analytic
def _analytic(scenario: Scenario) -> Plant:
    """The slip-free plant of the scenario's robot, or of its train (:class:`ChainPlant`)."""
    if scenario.trailers:
        return ChainPlant(scenario.topology, control_period=scenario.control_period,
                          motor=scenario.drive)
    return AnalyticPlant(scenario.robot, control_period=scenario.control_period,
                         motor=scenario.drive)


def _analytic_batch(scenarios: Sequence[Scenario], *, nthread: int,
                    deadline: float | None, slots: int | None) -> BatchPlant:
    """The vectorised slip-free plant (numpy on one thread: ``nthread`` and ``deadline``
    do not apply)."""
    first = scenarios[0]
    return BatchAnalyticPlant([sc.robot for sc in scenarios],
                              control_period=first.control_period, motor=first.drive,
                              slots=slots)


# -------------------------------------------------------------------------------- mujoco
def _check_mujoco(scenario: Scenario) -> None:
    from ttwr_mj.plants.mujoco.mjcf import check_robot, tractor_com_yaw_inertia

    settings = scenario.settings_for(MUJOCO.name)
    if not math.isclose(settings.control_period, scenario.control_period, rel_tol=1e-9):
        raise ParameterError(
            "s differs from the MuJoCo control period timestep * control_substeps = "
            f"{settings.control_period!r} s", owner="Scenario", field="control_period",
            value=scenario.control_period, valid=f"{settings.control_period!r}")
    check_robot(scenario.topology if scenario.trailers else scenario.robot)
    tractor_com_yaw_inertia(scenario.robot, settings)


def _mujoco_loads(scenario: Scenario) -> dict[str, float]:
    from ttwr_mj.plants.mujoco.mjcf import static_loads

    return static_loads(scenario.topology)


def _mujoco_floor(scenario: Scenario) -> float:
    from ttwr_mj.plants.mujoco.mjcf import build_model, slip_floor

    return slip_floor(build_model(scenario.robot, scenario.settings_for(MUJOCO.name)), 1.0, 1.0)


def _mujoco(scenario: Scenario) -> Plant:
    """The MuJoCo plant of the scenario's robot, or of its train (``MujocoChainPlant``)."""
    from ttwr_mj.plants.mujoco.chain import MujocoChainPlant
    from ttwr_mj.plants.mujoco.plant import MujocoPlant

    settings = scenario.settings_for(MUJOCO.name)
    if scenario.trailers:
        return MujocoChainPlant(scenario.robot, scenario.trailers, settings,
                                motor=scenario.drive, ground=scenario.ground)
    return MujocoPlant(scenario.robot, settings, motor=scenario.drive, ground=scenario.ground)


def _mujoco_batch(scenarios: Sequence[Scenario], *, nthread: int,
                  deadline: float | None, slots: int | None) -> BatchPlant:
    from ttwr_mj.plants.mujoco.batch import BatchMujocoPlant

    return BatchMujocoPlant([sc.robot for sc in scenarios],
                            [sc.settings_for(MUJOCO.name) for sc in scenarios],
                            nthread=nthread, deadline=deadline, motor=scenarios[0].drive,
                            grounds=[sc.ground for sc in scenarios], slots=slots)


ANALYTIC = register(Engine(
    "analytic", Capabilities(contacts=False, patches=False, batched=True, slip_free=True,
                             trains=True),
    make=_analytic, make_batch=_analytic_batch, batch_size=1024))
MUJOCO = register(Engine(
    "mujoco", Capabilities(contacts=True, patches=True, batched=True, slip_free=False,
                           trains=True),
    make=_mujoco, make_batch=_mujoco_batch, settings_type=MujocoSettings,
    check=_check_mujoco, per_case=("tractor_com_x", "tractor_com_y"), title="MuJoCo",
    static_loads=_mujoco_loads, slip_floor=_mujoco_floor, batch_size=64))



# ---------------------------------------------------------------------------------- tyre
def _check_tyre(scenario: Scenario) -> None:
    """The tyres' static loads for this robot (the casters' load below the tractor's weight,
    :class:`~ttwr_mj.plants.tyre.model.TyreModel`)."""
    TyreModel(scenario.robot, scenario.settings_for(TYRE.name))


def _tyre_loads(scenario: Scenario) -> dict[str, float]:
    """The static normal load [N] of each wheel (``docs/tyre.md``, "Normal loads")."""
    model = TyreModel(scenario.robot, scenario.settings_for(TYRE.name))
    return dict(zip(WHEELS, (float(n) for n in model.loads), strict=True))


def _tyre(scenario: Scenario) -> Plant:
    return make_tyre_plant(scenario.robot, scenario.settings_for(TYRE.name),
                           control_period=scenario.control_period, motor=scenario.drive,
                           patches=scenario.ground.patches, friction=scenario.ground.friction)


def _tyre_batch(scenarios: Sequence[Scenario], *, nthread: int,
                deadline: float | None, slots: int | None) -> BatchPlant:
    """The vectorised tyre plant (numpy on one thread: ``nthread`` and ``deadline`` do not
    apply); its Runge-Kutta substeps are the most any case needs (``docs/tyre.md``,
    "Integration")."""
    first = scenarios[0]
    return make_batch_tyre_plant([sc.robot for sc in scenarios],
                                 [sc.settings_for(TYRE.name) for sc in scenarios],
                                 control_period=first.control_period, motor=first.drive,
                                 patches=[sc.ground.patches for sc in scenarios],
                                 friction=[sc.ground.friction for sc in scenarios],
                                 slots=slots)


TYRE = register(Engine(
    "tyre", Capabilities(contacts=True, patches=True, batched=True, slip_free=False),
    make=_tyre, make_batch=_tyre_batch, settings_type=TyreParams, check=_check_tyre,
    per_case=tuple(f.name for f in fields(TyreParams) if f.name != "law"),
    record_defaults=False, static_loads=_tyre_loads))
