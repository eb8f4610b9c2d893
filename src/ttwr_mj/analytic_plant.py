"""The slip-free analytic plant: the reduced dynamics (Eq. 16) integrated under the torques.

It integrates Mbar V_dot + C = B T together with the kinematics (Eq. 13), with the torques held
constant over each control period (zero-order hold, as a digital controller and the MuJoCo
plant do), by classical Runge-Kutta with ``substeps`` stages per period. It does not take the
shortcut V_dot = H: the torques computed by the controller are fed back through the forward
dynamics, so model and controller are checked together.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

from . import __version__
from .errors import require_positive
from .model import BETA_LIMIT, SlipFreeModel
from .params import RobotParams
from .trajectory import BASE_COLUMNS, Status

STATE_COLUMNS = tuple(c for c in BASE_COLUMNS if c not in ("T_r", "T_l"))


def rk4_step(rhs: Callable[[list], list], state: list, h: float) -> list:
    """One classical Runge-Kutta step of dx/dt = rhs(x) for a state given as a list of
    floats or of equally shaped arrays (elementwise arithmetic only)."""
    k1 = rhs(state)
    k2 = rhs([a + 0.5 * h * b for a, b in zip(state, k1, strict=True)])
    k3 = rhs([a + 0.5 * h * b for a, b in zip(state, k2, strict=True)])
    k4 = rhs([a + h * b for a, b in zip(state, k3, strict=True)])
    return [a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(state, k1, k2, k3, k4, strict=True)]


class AnalyticPlant:
    """Slip-free plant implementing :class:`ttwr_mj.plant.Plant`.

    Parameters
    ----------
    robot:
        Robot parameters.
    control_period:
        Time [s] advanced per :meth:`advance` (torques held), default 1 ms.
    substeps:
        Runge-Kutta steps per control period.
    """

    columns = STATE_COLUMNS

    def __init__(self, robot: RobotParams, control_period: float = 1e-3, substeps: int = 1) -> None:
        self.robot = robot
        self.model = SlipFreeModel(robot)
        self.control_period = require_positive("AnalyticPlant", "control_period", control_period)
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ValueError(f"AnalyticPlant.substeps = {substeps!r} must be an integer >= 1")
        self.substeps = substeps
        self._failure: tuple[Status, str] | None = None
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, x: float, y: float, theta: float, phi: float) -> None:
        self.t = 0.0
        self.state = [float(x), float(y), float(theta), float(phi), 0.0, 0.0, 0.0]
        self._failure = None
        self._check()

    def measure(self) -> tuple[float, float, float, float, float]:
        _, _, _, phi, v, om, s = self.state
        return self.t, s, v, om, phi

    def _rhs(self, st: list[float], tr: float, tl: float) -> list[float]:
        _, _, th, phi, v, om, _ = st
        if abs(self.model.mu * phi) >= BETA_LIMIT:
            raise ArithmeticError("beta reached the singularity pi/2")
        dv, dom, dphi = self.model.accelerations(phi, v, om, tr, tl)
        return [v * math.cos(th), v * math.sin(th), om, dphi, dv, dom, v]

    def advance(self, torque_right: float, torque_left: float) -> None:
        if self._failure is not None:
            return
        h = self.control_period / self.substeps
        st = self.state
        try:
            for _ in range(self.substeps):
                st = rk4_step(lambda x: self._rhs(x, torque_right, torque_left), st, h)
        except (ArithmeticError, ValueError) as exc:
            self._failure = (Status.SINGULAR, f"t = {self.t:.4f} s: {exc}")
            return
        self.state = st
        self.t += self.control_period
        self._check()

    def _check(self) -> None:
        if not all(math.isfinite(v) for v in self.state):
            self._failure = (Status.DIVERGED, f"t = {self.t:.4f} s: non-finite state {self.state}")
        elif abs(self.model.mu * self.state[3]) >= BETA_LIMIT:
            beta = self.model.mu * self.state[3]
            self._failure = (
                Status.SINGULAR,
                f"t = {self.t:.4f} s: |beta| = {abs(beta):.4f} rad reached the singularity "
                f"pi/2 of the slip-free model (cos beta = {math.cos(beta):.2e})",
            )

    def failure(self) -> tuple[Status, str] | None:
        return self._failure

    def row(self) -> list[float]:
        x, y, th, phi, v, om, s = self.state
        x0, y0, th0 = self.model.trailer_pose(x, y, th, phi)
        return [self.t, x, y, th, x0, y0, th0, phi, self.robot.mu * phi, v, om, s]

    def meta(self) -> dict[str, Any]:
        return {
            "engine": "analytic",
            "robot": self.robot.to_dict(),
            "control_period": self.control_period,
            "integrator": f"RK4, {self.substeps} step(s) per control period, torques held",
            "ttwr_mj": __version__,
        }
