"""The tyre-force plant of N robots at once (implements
:class:`ttwr_mj.plants.base.BatchPlant`), the batched twin of
:class:`~ttwr_mj.plants.tyre.plant.TyrePlant`.

It integrates the state of every case as arrays (N,) with the dynamics of
:meth:`~ttwr_mj.plants.tyre.model.TyreModel.batch` and the same
:func:`~ttwr_mj.plants.analytic.rk4_step`, so case i does the arithmetic of the scalar plant
of case i (``tests/plants/tyre/test_tyre_batch.py``). The cases may differ in robot, tyre (of one
law), floor friction and the patches' frictions; they share the control period, the
substeps, the drives and the patches' geometry.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ttwr_mj import __version__
from ttwr_mj.core.contract import Observation
from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError, require_positive
from ttwr_mj.core.motor import Envelope
from ttwr_mj.core.params import GroundPatch, MotorParams, RobotParams, require_friction
from ttwr_mj.core.trajectory import Status
from ttwr_mj.plants.analytic import RK4_STABILITY, rk4_step
from ttwr_mj.plants.base import check_slots
from ttwr_mj.plants.tyre.model import COLUMNS, STATE, Ground, TyreModel, rows
from ttwr_mj.plants.tyre.params import TyreParams
from ttwr_mj.plants.tyre.plant import (
    PROBE_SUBSTEPS,
    relaxation_message,
    require_stable,
    require_substeps,
    stable_substeps,
)


class BatchTyrePlant:
    """N TTWRs on tyres advanced together (implements
    :class:`~ttwr_mj.plants.base.BatchPlant`).

    Parameters
    ----------
    robots, tyres:
        One robot and one tyre per case (equal lengths K >= 1; the tyres of one law).
    control_period:
        Time [s] advanced per :meth:`advance`, default 1 ms.
    substeps:
        Runge-Kutta steps per control period (checked against every case's tyres).
    motor:
        The drives of every case, or None for ideal torque sources.
    patches:
        Each case's ground patches (None: none), of one geometry; their frictions may differ.
    friction:
        Each case's floor friction (K,), or one for all.
    slots:
        Cases stepped at once (default all; :class:`~ttwr_mj.plants.base.BatchPlant`):
        slot i starts with case i, and :meth:`load` puts any case into a slot. The
        substeps are checked against every case, loaded or not.
    """

    columns = COLUMNS

    def __init__(self, robots: Sequence[RobotParams], tyres: Sequence[TyreParams], *,
                 control_period: float = 1e-3, substeps: int = 1,
                 motor: MotorParams | None = None,
                 patches: Sequence[Sequence[GroundPatch]] | None = None,
                 friction: float | Sequence[float] = 1.0, slots: int | None = None) -> None:
        n = len(robots)
        if n < 1 or len(tyres) != n:
            raise ParameterError(f"BatchTyrePlant needs one tyre per robot and at least one "
                                 f"case: got {n} robots, {len(tyres)} tyres")
        grounds = [()] * n if patches is None else [tuple(p) for p in patches]
        shapes = {tuple((p.center, p.size, p.yaw) for p in g) for g in grounds}
        if len(grounds) != n or len(shapes) > 1:
            raise ParameterError("BatchTyrePlant: the cases must have one list of ground "
                                 "patches each, of the same geometry (only their frictions "
                                 "may differ)")
        floors = np.broadcast_to(np.asarray(friction, dtype=float), (n,))
        for i, f in enumerate(floors.tolist()):
            require_friction("BatchTyrePlant", f"friction[{i}]", f)
        self.size = check_slots("BatchTyrePlant", slots, n)
        self.robots, self.tyres = tuple(robots), tuple(tyres)
        self.patches = tuple(grounds)
        self.friction = floors.copy()
        self.motor = motor
        self._envelope = None if motor is None else Envelope(motor)
        self._frictions = np.array(  # every case's, (K, P + 1)
            [[*(p.friction for p in g), f] for g, f in zip(grounds, floors, strict=True)])
        self.rate = float(np.max(TyreModel.batch(self.robots, self.tyres).tyre_rate(
            self._frictions.max(axis=1))))  # the stiffest tyre mode of all the cases [1/s]
        self.ground = Ground(grounds[0], self._frictions[:self.size].copy())
        self.model = TyreModel.batch(self.robots[:self.size], self.tyres[:self.size])
        self._case = list(range(self.size))  # the case in each slot
        self.control_period = require_positive("BatchTyrePlant", "control_period",
                                               control_period)
        self.substeps = require_substeps("BatchTyrePlant", substeps)
        self._h = self.control_period / substeps
        require_stable("BatchTyrePlant", self.rate, self._h, self.control_period, substeps)
        self.path: Curve | None = None
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, x: Any, y: Any, theta: Any, phi: Any) -> None:
        n = self.size
        self.clock = 0.0
        self._own_clocks = False  # the slots share the clock until one is loaded
        self._t = np.zeros(n)  # per-slot time [s]: frozen cases keep theirs
        self.state = [np.broadcast_to(np.asarray(c, dtype=float), (n,)).copy()
                      for c in (x, y, theta, phi)] + [np.zeros(n) for _ in STATE[4:]]
        self._failed = np.zeros(n, dtype=bool)
        self._failures: dict[int, tuple[Status, str]] = {}
        self._check(np.ones(n, dtype=bool))

    def load(self, slot: int, case: int, x: float, y: float, theta: float, phi: float
             ) -> None:
        """Put case ``case`` at rest into slot ``slot``, as :meth:`reset` places it: its
        clock at 0, its failure cleared; the other slots are untouched."""
        if self._case[slot] != case:
            self.model.put(slot, self.robots[case], self.tyres[case])
            self.ground.table[slot] = self._frictions[case]
            self._case[slot] = case
        self._own_clocks = True
        self._t[slot] = 0.0
        for k, column in enumerate(self.state):
            column[slot] = (x, y, theta, phi)[k] if k < 4 else 0.0
        self._failed[slot] = False
        self._failures.pop(slot, None)
        one = np.zeros(self.size, dtype=bool)
        one[slot] = True
        self._check(one)

    def measure(self) -> Observation:
        st = self.state
        x, y, th, phi = st[:4]
        x0, y0, th0 = self.model.trailer_pose(x, y, th, phi, np)
        v = st[4] * np.cos(th) + st[5] * np.sin(th)
        t = self._t.copy() if self._own_clocks else self.clock
        return Observation(t, st[20], v, st[6], phi, self.model.mu * phi, x, y, th, x0, y0,
                           th0, self.path)

    def advance(self, torque_right: np.ndarray, torque_left: np.ndarray,
                active: np.ndarray, record_next: bool = False) -> None:
        moving = active & ~self._failed
        self.clock += self.control_period
        if not moving.any():
            return
        model, ground, env, h = self.model, self.ground, self._envelope, self._h
        st = self.state
        with np.errstate(all="ignore"):  # frozen or failing cases: checked below, per case
            for _ in range(self.substeps):
                st = rk4_step(lambda z: model.rhs(z, torque_right, torque_left, ground, env,
                                                  np), st, h)
        self.state = [np.where(moving, new, old) for new, old in zip(st, self.state,
                                                                    strict=True)]
        self._t = np.where(moving, self._t + self.control_period, self._t)
        self._check(moving)

    def _fail(self, case: int, status: Status, message: str) -> None:
        self._failed[case] = True
        self._failures[case] = (status, message)

    def _check(self, cases: np.ndarray) -> None:
        state = np.array(self.state)  # (len(STATE), N)
        finite = np.isfinite(state).all(axis=0)
        with np.errstate(invalid="ignore"):
            _, _, vx, _, _ = self.model.wheels(self.state, np)
            stiffness = np.max(np.abs(np.array(vx)), axis=0) * self.model.inv_sigma * self._h
        for i in np.flatnonzero(cases & ~finite):
            self._fail(int(i), Status.DIVERGED,
                       f"t = {self._t[i]:.4f} s: non-finite state {state[:, i].tolist()}")
        if not self.model.coulomb:
            for i in np.flatnonzero(cases & finite & (stiffness > RK4_STABILITY)):
                self._fail(int(i), Status.DIVERGED, relaxation_message(self._t[i],
                                                                       stiffness[i]))

    def failed(self) -> np.ndarray:
        return self._failed.copy()

    def recordable(self) -> np.ndarray:
        """Mask of the cases whose current state is finite."""
        return np.isfinite(np.array(self.state)).all(axis=0)

    def failure(self, case: int) -> tuple[Status, str] | None:
        return self._failures.get(case)

    def sample(self) -> np.ndarray:
        """(N, 1 + len(STATE)): per case t, then the state."""
        return np.column_stack([self._t, *self.state])

    def decode(self, samples: np.ndarray) -> np.ndarray:
        return rows(self.model, self.ground, samples)

    def meta(self, case: int) -> dict[str, Any]:
        """Everything needed to reproduce case ``case`` on its own."""
        return {
            "engine": "tyre",
            "robot": self.robots[case].to_dict(),
            "tyre": self.tyres[case].to_dict(),
            "friction": float(self.friction[case]),
            "patches": [p.to_dict() for p in self.patches[case]],
            "control_period": self.control_period,
            "integrator": f"RK4, {self.substeps} step(s) per control period, torques held; "
                          f"vectorised over {self.size} cases",
            "actuator": "ideal" if self.motor is None else "motor",
            "motor": None if self.motor is None else self.motor.to_dict(),
            "ttwr_mj": __version__,
        }


def make_batch_tyre_plant(robots: Sequence[RobotParams], tyres: Sequence[TyreParams],
                          control_period: float, motor: MotorParams | None = None,
                          patches: Sequence[Sequence[GroundPatch]] | None = None,
                          friction: float | Sequence[float] = 1.0,
                          substeps: int | None = None, slots: int | None = None
                          ) -> BatchTyrePlant:
    """The batched tyre plant of K scenarios on ``slots`` slots (default K). ``substeps``
    None: the fewest Runge-Kutta steps that every case's stiffest tyre mode allows
    (:func:`~ttwr_mj.plants.tyre.plant.stable_substeps`)."""
    if substeps is None:
        probe = BatchTyrePlant(robots, tyres, control_period=control_period,
                               substeps=PROBE_SUBSTEPS, motor=motor, patches=patches,
                               friction=friction, slots=1)
        substeps = stable_substeps(probe.rate, probe.control_period)
    return BatchTyrePlant(robots, tyres, control_period=control_period, substeps=substeps,
                          motor=motor, patches=patches, friction=friction, slots=slots)
