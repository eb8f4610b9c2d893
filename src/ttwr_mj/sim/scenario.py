"""Scenarios: everything one closed-loop run needs, and the paper's three cases as presets.

A :class:`Scenario` holds the robot, the controller gains, the path, the speed target, the
target kind, the disturbance, the initial hitch angle, the run length, the ground and the
settings of the plants (keyed by engine, :mod:`ttwr_mj.sim.engines`).
Where the paper gives no value the presets use the choices of ``docs/choices.md``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError, require_finite, require_positive
from ttwr_mj.core.paper_controller import check_disturbance
from ttwr_mj.core.params import (
    ACTUATORS,
    Ground,
    MotorParams,
    MujocoSettings,
    PaperGains,
    RobotParams,
)
from ttwr_mj.core.profiles import SpeedProfile, check_target
from ttwr_mj.core.topology import Topology, Trailer, require_trailer_count
from ttwr_mj.sim import engines
from ttwr_mj.sim.loader import ControllerClass

__all__ = [
    "Scenario",
]


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run, plant-independent; change fields with :func:`dataclasses.replace`.

    ``speed`` is the tangential speed target of the dynamic target; ``static_speed`` the one
    of the static target (Eq. 35), defaulting to ``speed``. ``speed_scale`` (kappa) makes the
    run kappa times faster over the same path (see :class:`~ttwr_mj.core.profiles.SpeedProfile`),
    and divides ``t_end``. A run ends at its goal (the end of the path reached) or at t_end,
    whichever is first. ``actuator`` is ``"motor"`` (the drives of ``motor`` on both plants,
    the default) or ``"ideal"`` (the paper's unlimited torque sources). ``ground`` is the
    floor's friction and its patches, the same for every plant (a plant without contacts
    ignores it); ``settings`` holds the settings of the plants that have any, keyed by engine
    name (:meth:`settings_for`: an engine's own, or the defaults of its settings type, which
    ``settings`` leaves out).
    ``trailers`` are the trailers hitched behind the robot's own (a train, ``docs/model.md``
    section 9): trailer k + 1 at the axle midpoint of trailer k, each straight at the start
    (phi0 is the first hitch's angle); :attr:`topology` is the whole robot.
    ``controller_class`` is a user's controller
    (:class:`~ttwr_mj.sim.loader.ControllerClass`) that drives the run instead of the
    paper's, whose ``gains`` it then holds unused; None: the paper's.
    """

    name: str
    path: Curve
    speed: SpeedProfile
    robot: RobotParams = field(default_factory=RobotParams)
    gains: PaperGains = field(default_factory=PaperGains)
    static_speed: SpeedProfile | None = None
    target: str = "dynamic"
    disturbance: str = "none"
    phi0: float = 0.0  # initial hitch angle [rad]
    t_end: float = 20.0  # [s] at speed scale 1
    speed_scale: float = 1.0
    control_period: float = 2e-3  # [s], controller and both plants (docs/choices.md)
    record_period: float = 0.01  # [s], trajectory sample spacing
    settings: Mapping[str, Any] = field(default_factory=dict, hash=False)
    actuator: str = "motor"
    motor: MotorParams = field(default_factory=MotorParams)
    ground: Ground = field(default_factory=Ground)
    controller_class: ControllerClass | None = None
    trailers: tuple[Trailer, ...] = ()

    def __post_init__(self) -> None:
        owner, label = "Scenario", self.name
        object.__setattr__(self, "trailers", tuple(self.trailers))
        for k, trailer in enumerate(self.trailers):
            if not isinstance(trailer, Trailer):
                raise ParameterError("is not a Trailer", owner=owner, field=f"trailers[{k}]",
                                     value=trailer, valid="a Trailer", label=label)
        if self.actuator not in ACTUATORS:
            raise ParameterError(f"is not one of {', '.join(ACTUATORS)}", owner=owner,
                                 field="actuator", value=self.actuator,
                                 valid=f"one of {', '.join(ACTUATORS)}", label=label)
        if not isinstance(self.ground, Ground):
            raise ParameterError("is not a Ground", owner=owner, field="ground",
                                 value=self.ground, valid="a Ground", label=label)
        own = {}  # its own copy (picklable), without the defaults: one form per scenario
        for name, value in self.settings.items():
            kind = engines.get(name).settings_type
            if kind is None or not isinstance(value, kind):
                raise ParameterError(
                    f"is not the {name} engine's settings "
                    f"({'it has none' if kind is None else kind.__name__})", owner=owner,
                    field=f"settings[{name!r}]", value=value, label=label)
            if value != kind():
                own[name] = value
        object.__setattr__(self, "settings", own)
        if not isinstance(self.controller_class, ControllerClass | None):
            raise ParameterError("is not a ControllerClass (or None: the paper's controller)",
                                 owner=owner, field="controller_class",
                                 value=self.controller_class, label=label)
        if self.trailers:
            self.topology  # noqa: B018 (validates every trailer of the chain)
        check_target(self.target)
        check_disturbance(self.disturbance)
        require_finite(owner, "phi0", self.phi0, label=label)
        if abs(self.robot.mu * self.phi0) >= 0.5 * math.pi:
            raise ParameterError(
                "gives |beta| = |mu phi0| >= pi/2: out of range", owner=owner, field="phi0",
                value=self.phi0, valid="|mu phi0| < pi/2", label=label)
        require_positive(owner, "t_end", self.t_end, label=label)
        require_positive(owner, "speed_scale", self.speed_scale, label=label)
        require_positive(owner, "control_period", self.control_period, label=label)
        require_positive(owner, "record_period", self.record_period, label=label)
        if self.record_period < self.control_period:
            raise ParameterError(
                f"must be >= control_period = {self.control_period!r}", owner=owner,
                field="record_period", value=self.record_period,
                valid=f">= control_period = {self.control_period!r}", label=label)
        if not self.duration >= self.control_period:
            raise ParameterError(
                f"is out of range at speed_scale = {self.speed_scale!r}: the run would last "
                f"t_end / speed_scale = {self.duration:.3g} s, less than one control period "
                f"({self.control_period!r} s)", owner=owner, field="t_end", value=self.t_end,
                valid=f">= control_period x speed_scale = "
                      f"{self.control_period * self.speed_scale!r}", label=label)
        for t in (0.0, self.control_period, self.duration):
            if not all(math.isfinite(x) for x in self.speed_target(t)):
                raise ParameterError(
                    f"is out of range: the speed target (v~, dv~/dt, s~) = "
                    f"{self.speed_target(t)} is not finite at t = {t:g} s (dv~/dt grows as "
                    "speed_scale^2)", owner=owner, field="speed_scale",
                    value=self.speed_scale, label=label)

    @property
    def topology(self) -> Topology:
        """The robot as a tractor and its trailers: the robot's own, then :attr:`trailers`
        (validated on construction, errors naming the trailer's index in the chain)."""
        own = self.robot.topology
        return Topology(own.tractor, (*own.trailers, *self.trailers)) if self.trailers \
            else own

    @property
    def speed_target(self) -> SpeedProfile:
        """The speed profile the controller tracks, with the speed scale applied."""
        base = self.speed if self.target == "dynamic" else (self.static_speed or self.speed)
        return replace(base, scale=base.scale * self.speed_scale)

    def settings_for(self, engine: str) -> Any:
        """The settings of the plant of ``engine``: the scenario's, or the defaults of the
        engine's settings type; ParameterError for an engine without settings."""
        kind = engines.get(engine).settings_type
        if kind is None:
            raise ParameterError(f"the {engine} engine has no settings")
        own = self.settings.get(engine)
        return kind() if own is None else own

    def with_settings(self, engine: str, **changes: Any) -> Scenario:
        """The scenario with the settings of ``engine`` changed (:func:`dataclasses.replace`:
        validated again)."""
        return replace(self, settings={
            **self.settings, engine: replace(self.settings_for(engine), **changes)})

    def with_trailer_count(self, count: int) -> Scenario:
        """The scenario with ``count`` trailers in all (``count`` >= 1; 1 is the robot and its
        own trailer): its :attr:`trailers` cut to the first ``count - 1``, or extended by
        copies of the robot's own trailer (``ttwr-mj render --trailers``, the Gymnasium
        environment's ``trailers``).

        Raises
        ------
        ParameterError
            ``count`` is not an integer >= 1 (naming it).
        """
        require_trailer_count("Scenario", count, label=self.name)
        own = self.robot.topology.trailers[0]
        extra = max(0, count - 1 - len(self.trailers))
        return replace(self, trailers=(*self.trailers[:count - 1], *(replace(own),) * extra))

    @property
    def mujoco(self) -> MujocoSettings:
        """The settings of the MuJoCo plant (:meth:`settings_for`)."""
        return self.settings_for(engines.MUJOCO.name)

    @property
    def drive(self) -> MotorParams | None:
        """The drives of the driven wheels: ``motor``, or None for ideal actuators."""
        return self.motor if self.actuator == "motor" else None

    @property
    def duration(self) -> float:
        """The run's time limit [s]: t_end / speed_scale."""
        return self.t_end / self.speed_scale

    def describe(self) -> dict[str, Any]:
        """JSON-serialisable record of the scenario (with ``controller_class`` only when a
        user's controller drives it, ``trailers`` only for a train).

        The record keeps the layout of the results written before the ground moved out of the
        MuJoCo settings (``docs/migrations.md``): each engine's settings under its name (an
        engine registered later, with ``record_defaults`` False, only where the scenario
        gives its own), the floor's friction first among those of every engine with
        contacts, and the patches on their own."""
        user = {} if self.controller_class is None else {
            "controller_class": self.controller_class.describe()}
        return {
            "name": self.name,
            "path": self.path.describe(),
            "speed": self.speed_target.describe(),
            "robot": self.robot.to_dict(),
            **({"trailers": [asdict(t) for t in self.trailers]} if self.trailers else {}),
            "controller": self.gains.to_dict(),  # the record's key (results files) is unchanged
            "target": self.target,
            "disturbance": self.disturbance,
            "phi0": self.phi0,
            "t_end": self.t_end,
            "speed_scale": self.speed_scale,
            "duration": self.duration,
            "control_period": self.control_period,
            "record_period": self.record_period,
            **self._settings_records(),
            "actuator": self.actuator,
            "motor": self.motor.to_dict(),
            "patches": [p.to_dict() for p in self.ground.patches],
            **user,
        }

    def _settings_records(self) -> dict[str, dict[str, Any]]:
        out = {}
        for name in engines.names():
            engine = engines.get(name)
            if engine.settings_type is not None and (engine.record_defaults
                                                     or name in self.settings):
                floor = {"friction": self.ground.friction} if engine.capabilities.contacts \
                    else {}
                out[name] = {**floor, **asdict(self.settings_for(name))}
        return out
