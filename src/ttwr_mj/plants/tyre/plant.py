"""The tyre-force plant of one robot (implements :class:`ttwr_mj.plants.base.Plant`).

It integrates :meth:`~ttwr_mj.plants.tyre.model.TyreModel.rhs` (planar rigid bodies, wheel
spins, tyre deflections) with the torques held over each control period, by classical
Runge-Kutta with ``substeps`` steps per period (the slip-free plant's
:func:`~ttwr_mj.plants.analytic.rk4_step`). With a ``motor`` the held command goes through
the drive's envelope at the driven wheels' own spins at every stage, as MuJoCo's ``dcmotor``
does at every physics step. The ground's friction is read under each wheel's centre at every
stage (the floor's, or a patch's: :mod:`ttwr_mj.core.ground`).

Stability (``docs/tyre.md``, "Integration"): the tyre's stiffest mode at standstill has the
rate :meth:`~ttwr_mj.plants.tyre.model.TyreModel.tyre_rate` (the brush law's spring
sqrt(C / (sigma m_eff)), or the Coulomb law's slope); a step h with rate x h above RK4's
limit 2.785 is refused on construction. The relaxation's rate |V_x| / sigma grows with
speed; the plant stops with ``diverged`` when it passes the limit.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ttwr_mj import __version__
from ttwr_mj.core.contract import Observation
from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError, require_finite, require_positive
from ttwr_mj.core.motor import Envelope
from ttwr_mj.core.params import GroundPatch, MotorParams, RobotParams, require_friction
from ttwr_mj.core.trajectory import Status
from ttwr_mj.plants.analytic import RK4_STABILITY, rk4_step
from ttwr_mj.plants.base import FlatState
from ttwr_mj.plants.tyre.model import COLUMNS, FLOATS, STATE, Ground, TyreModel, rows
from ttwr_mj.plants.tyre.params import TyreParams

_new = tuple.__new__


def require_substeps(owner: str, substeps: int) -> int:
    """Return ``substeps`` if it is an integer >= 1, else raise ParameterError."""
    if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
        raise ParameterError("must be an integer >= 1", owner=owner, field="substeps",
                             value=substeps, valid="an integer >= 1")
    return substeps


def require_stable(owner: str, rate: float, h: float, control_period: float,
                   substeps: int) -> None:
    """Refuse a Runge-Kutta step h [s] too long for the tyre's stiffest mode (rate [1/s])."""
    if rate * h > RK4_STABILITY:
        need = math.ceil(rate * control_period / RK4_STABILITY)
        raise ParameterError(
            f"is out of range for these tyres: the stiffest "
            f"tyre mode ({rate:.4g} 1/s) needs a Runge-Kutta step <= {RK4_STABILITY} / rate = "
            f"{RK4_STABILITY / rate:.3g} s (RK4's stability limit), the step is {h:.3g} s: "
            f"use substeps >= {need} at control_period = {control_period!r} s",
            owner=owner, field="substeps", value=substeps, valid=f">= {need}")


def relaxation_message(t: float, stiffness: float) -> str:
    """The failure message of a relaxation too fast for the Runge-Kutta step."""
    return (f"t = {t:.4f} s: the tyres' relaxation is too fast for the integration step: "
            f"|V_x| h / sigma = {stiffness:.3g} > {RK4_STABILITY} (RK4's stability limit; "
            "use more substeps or a longer relaxation length)")


class TyrePlant(FlatState):
    """The TTWR on tyres (implements :class:`ttwr_mj.plants.base.Plant`); its state is
    ``ttwr_mj.plants.tyre.model.STATE``.

    Parameters
    ----------
    robot:
        Robot parameters (the bodies' masses, inertias and geometry).
    tyre:
        The tyres (:class:`~ttwr_mj.plants.tyre.params.TyreParams`).
    control_period:
        Time [s] advanced per :meth:`advance` (torques held), default 1 ms.
    substeps:
        Runge-Kutta steps per control period.
    motor:
        The drives of the driven wheels, or None for ideal torque sources.
    patches:
        Ground patches with their own friction on the floor.
    friction:
        The floor's friction coefficient.
    """

    columns = COLUMNS

    def __init__(self, robot: RobotParams, tyre: TyreParams = TyreParams(),  # noqa: B008
                 control_period: float = 1e-3, substeps: int = 1,
                 motor: MotorParams | None = None, patches: Sequence[GroundPatch] = (),
                 friction: float = 1.0) -> None:
        self.robot, self.tyre, self.motor = robot, tyre, motor
        self._envelope = None if motor is None else Envelope(motor)
        self.patches = tuple(patches)
        self.friction = require_friction("TyrePlant", "friction", friction)
        self.ground = Ground(self.patches, [*(p.friction for p in self.patches),
                                            self.friction])
        self.model = TyreModel(robot, tyre)
        self.control_period = require_positive("TyrePlant", "control_period", control_period)
        self.substeps = require_substeps("TyrePlant", substeps)
        self._h = self.control_period / substeps  # the Runge-Kutta step [s]
        require_stable("TyrePlant", float(self.model.tyre_rate(self.ground.largest)), self._h,
                       self.control_period, substeps)
        self.path: Curve | None = None
        self._failure: tuple[Status, str] | None = None
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, x: float, y: float, theta: float, phi: float) -> None:
        """Place the robot at rest with undeflected tyres: P at (x, y), yaw theta, hitch
        angle phi."""
        pose = [require_finite("TyrePlant.reset", n, v)
                for n, v in (("x", x), ("y", y), ("theta", theta), ("phi", phi))]
        self.t = 0.0
        self.state = [*pose, *[0.0] * (len(STATE) - 4)]
        self._failure = None
        self._check()

    def measure(self) -> Observation:
        """The observation: P, theta, phi from the state, Q and theta0 from the link's
        geometry, beta = mu phi, v the speed of P along the heading, omega = theta'."""
        st = self.state
        x, y, th, phi = st[:4]
        x0, y0, th0 = self.model.trailer_pose(x, y, th, phi)
        v = st[4] * math.cos(th) + st[5] * math.sin(th)
        return _new(Observation, (self.t, st[20], v, st[6], phi, self.model.mu * phi, x, y, th,
                                  x0, y0, th0, self.path))

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> Observation | None:
        if self._failure is not None:
            return None
        model, ground, env, h = self.model, self.ground, self._envelope, self._h
        return self._integrate(
            lambda st: rk4_step(lambda z: model.rhs(z, torque_right, torque_left, ground, env,
                                                    FLOATS), st, h),
            Status.DIVERGED)

    def _check(self) -> None:
        if not all(math.isfinite(v) for v in self.state):
            self._failure = (Status.DIVERGED, f"t = {self.t:.4f} s: non-finite state "
                                              f"{self.state}")
            return
        _, _, vx, _, _ = self.model.wheels(self.state)
        stiffness = max(abs(v) for v in vx) * self.model.inv_sigma * self._h
        if not self.model.coulomb and stiffness > RK4_STABILITY:
            self._failure = (Status.DIVERGED, relaxation_message(self.t, stiffness))

    def decode(self, samples: Sequence[list[float]]) -> np.ndarray:
        return rows(self.model, self.ground,
                    np.asarray(samples, dtype=float).reshape(len(samples), 1 + len(STATE)))

    def meta(self) -> dict[str, Any]:
        return {
            "engine": "tyre",
            "robot": self.robot.to_dict(),
            "tyre": self.tyre.to_dict(),
            "friction": self.friction,
            "patches": [p.to_dict() for p in self.patches],
            "control_period": self.control_period,
            "integrator": f"RK4, {self.substeps} step(s) per control period, torques held",
            "actuator": "ideal" if self.motor is None else "motor",
            "motor": None if self.motor is None else self.motor.to_dict(),
            "ttwr_mj": __version__,
        }


#: Substeps of the probe plant that the factories build to read the tyres' stiffest rate.
PROBE_SUBSTEPS = 1 << 20


def stable_substeps(rate: float, control_period: float) -> int:
    """The fewest Runge-Kutta steps per control period [s] that a mode of rate [1/s] allows
    with a margin of 2 (rate x h <= RK4_STABILITY / 2), at least 1."""
    return max(1, math.ceil(2.0 * rate * control_period / RK4_STABILITY))


def make_tyre_plant(robot: RobotParams, tyre: TyreParams, control_period: float,
                    motor: MotorParams | None = None, patches: Sequence[GroundPatch] = (),
                    friction: float = 1.0, substeps: int | None = None) -> TyrePlant:
    """The tyre plant of one scenario; ``substeps`` None: :func:`stable_substeps` of the
    tyres' stiffest mode on this ground."""
    if substeps is None:
        probe = TyrePlant(robot, tyre, control_period, PROBE_SUBSTEPS, motor, patches, friction)
        substeps = stable_substeps(float(probe.model.tyre_rate(probe.ground.largest)),
                                   probe.control_period)
    return TyrePlant(robot, tyre, control_period, substeps, motor, patches, friction)
