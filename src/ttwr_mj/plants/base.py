"""The plant interfaces: one simulated robot (:class:`Plant`) and N robots advanced together
(:class:`BatchPlant`), shared by the slip-free analytic plants and the MuJoCo plants.

A plant is a simulated robot advanced under the two wheel torques. The closed-loop runners
(:func:`ttwr_mj.sim.loop.run_closed_loop` and :func:`ttwr_mj.sim.loop.run_batch_closed_loop`)
only use these interfaces, so every study and metric works on every plant.

What a controller sees is the plant's :class:`~ttwr_mj.core.contract.Observation`, returned
by ``measure`` and (on the scalar plant) by ``advance``; it carries the plant's ``path``, the
target curve that the runners set before a run.

Recording is in two steps on both: :meth:`Plant.sample` copies the raw state cheaply once per
recorded period, and :meth:`Plant.decode` turns many samples into trajectory rows at once,
so that recording costs little on the per-step path.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any, Protocol

import numpy as np

from ttwr_mj.core.contract import Observation
from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import MotorParams, RobotParams
from ttwr_mj.core.trajectory import Status


class Plant(Protocol):
    """A simulated TTWR.

    Attributes
    ----------
    robot:
        The robot parameters the plant was built from.
    motor:
        The drives that turn the commanded torques into the applied ones
        (:mod:`ttwr_mj.core.motor`), or None for ideal torque sources.
    control_period:
        Time [s] one :meth:`advance` call moves the plant forward (torques held constant).
    path:
        The target curve its observations carry (:attr:`Observation.path`), or None; the
        runners set it to their scenario's path.
    columns:
        Names of the values of each row of :meth:`decode`: every column of
        :data:`ttwr_mj.core.trajectory.BASE_COLUMNS` except ``T_r`` and ``T_l``, the driven
        wheels' spin rates (:data:`~ttwr_mj.core.trajectory.SPIN_COLUMNS`), then the plant's
        own (contact columns on MuJoCo).
    """

    robot: RobotParams
    motor: MotorParams | None
    control_period: float
    path: Curve | None
    columns: tuple[str, ...]

    def reset(self, x: float, y: float, theta: float, phi: float) -> None:
        """Place the robot at rest: P at (x, y) [m], tractor yaw theta, hitch angle phi [rad]."""
        ...

    def measure(self) -> Observation:
        """Return what the controller sees (:class:`~ttwr_mj.core.contract.Observation`:
        t [s], s [m], v [m/s], omega [rad/s], phi, beta [rad], P, Q [m], their yaws, path)."""
        ...

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> Observation | None:
        """Hold the wheel torques T_r, T_l [N m] for one control period and return the new
        :meth:`measure`, or None once the plant has failed (:meth:`failure` says why).
        ``record_next`` says that :meth:`sample` follows (a plant may prepare the sample in
        the step)."""
        ...

    def failure(self) -> tuple[Status, str] | None:
        """None while the state is valid, else the status and a message (run must stop)."""
        ...

    def recordable(self) -> bool:
        """Whether the current state is one of the run (finite, not reset by the engine):
        after a failure, the runner records it as the last sample only then."""
        ...

    def sample(self) -> Any:
        """The current state in the plant's raw form: a new object, cheap to take."""
        ...

    def decode(self, samples: Sequence[Any]) -> np.ndarray:
        """Rows (len(samples), len(columns)) in the order of :attr:`columns`."""
        ...

    def meta(self) -> dict[str, Any]:
        """Everything needed to reproduce the plant (parameters, settings, versions)."""
        ...


class BatchPlant(Protocol):
    """Simulated TTWRs advanced together in N slots, one control period at a time.

    The plant is built for K >= N cases (its ``robots`` and the like); slot i starts with
    case i, and :meth:`load` puts any case into a slot (slot refill: the runner loads the
    next case into a slot whose case has ended). The slots share the control period; after
    :meth:`reset` they share one clock, after a :meth:`load` each has its own. A case that
    has failed (or that the runner has frozen) keeps its state. Arrays are of shape (N,)
    unless stated.

    Attributes
    ----------
    size:
        The number of slots N.
    motor:
        The drives of every case (:attr:`Plant.motor`), or None.
    control_period:
        Time [s] one :meth:`advance` call moves the active cases forward (torques held).
    path:
        The target curve of every case (:attr:`Plant.path`).
    columns:
        Names of the values of each row of :meth:`decode`: those of :attr:`Plant.columns`.
    """

    size: int
    motor: MotorParams | None
    control_period: float
    path: Curve | None
    columns: tuple[str, ...]

    def reset(self, x: Any, y: Any, theta: Any, phi: Any) -> None:
        """Place the robot of every slot at rest: P at (x, y) [m], yaw theta, hitch angle
        phi [rad] (floats for all slots or arrays (N,)); the slots share the clock, at 0."""
        ...

    def load(self, slot: int, case: int, x: float, y: float, theta: float, phi: float
             ) -> None:
        """Put case ``case`` (0 .. K - 1) into slot ``slot`` at rest as :meth:`reset` places
        it, its own clock at 0 and its failure cleared (a case whose start fails, as in
        :meth:`reset`, starts failed); the other slots keep their state and clocks."""
        ...

    def measure(self) -> Observation:
        """The :class:`~ttwr_mj.core.contract.Observation` of every slot: ``t`` [s] the
        shared clock of the active cases (a float) after :meth:`reset`, each slot's own
        clock (an array (N,), a new one each call) once a case was loaded; the other fields
        but ``path`` arrays (N,)."""
        ...

    def advance(self, torque_right: np.ndarray, torque_left: np.ndarray,
                active: np.ndarray, record_next: bool = False) -> None:
        """Hold the wheel torques T_r, T_l [N m] for one control period on the cases where
        the boolean mask ``active`` is true; the others keep their state. ``record_next``
        says that :meth:`sample` follows (a plant may prepare the sample in the step)."""
        ...

    def failed(self) -> np.ndarray:
        """Boolean mask (N,) of the slots whose case has failed (it stays failed until
        another case is loaded into its slot)."""
        ...

    def failure(self, case: int) -> tuple[Status, str] | None:
        """None while the case in slot ``case`` is valid, else its status and a message."""
        ...

    def recordable(self) -> np.ndarray:
        """Mask (N,) of the slots whose current state is one of their case's run (finite,
        not reset by the engine): :meth:`Plant.recordable` per slot."""
        ...

    def sample(self) -> np.ndarray:
        """The current sample of every slot in the plant's raw form, shape (N, M): a new
        array, cheap to take. :meth:`decode` turns it into rows."""
        ...

    def decode(self, samples: np.ndarray) -> np.ndarray:
        """Rows (..., N, len(columns)) from samples (..., N, M) of :meth:`sample`, stacked
        along any leading axes (the runner decodes many control periods in one call), with
        the constants of the cases in the slots now: decode a slot's samples before another
        case is loaded into it."""
        ...

    def meta(self, case: int) -> dict[str, Any]:
        """Everything needed to reproduce case ``case`` (0 .. K - 1, once it has been in a
        slot) on its own."""
        ...


def check_slots(owner: str, slots: int | None, cases: int) -> int:
    """The slots of a batched plant of ``cases`` cases: ``slots`` (an integer in [1,
    cases]), or all the cases for None; else ParameterError."""
    if slots is None:
        return cases
    if isinstance(slots, bool) or not isinstance(slots, int) or not 1 <= slots <= cases:
        raise ParameterError(f"must be an integer in [1, {cases}] (the batch's cases)",
                             owner=owner, field="slots", value=slots, valid=f"1 .. {cases}")
    return slots


class FlatState:
    """What a plant whose state is a flat list of floats shares (the slip-free plants' and the
    tyre plant's): :meth:`Plant.failure`, :meth:`Plant.recordable` and :meth:`Plant.sample`
    over its time ``t`` [s], its ``state`` and its ``_failure`` (None while valid). A sample
    is ``[t, *state]``, in the order of the plant's state (its class says which)."""

    t: float
    state: list[float]
    control_period: float
    substeps: int
    _failure: tuple[Status, str] | None
    _check: Callable[[], None]  # the plant's judgement of a new state: sets _failure
    measure: Callable[[], Observation]

    def _integrate(self, step: Callable[[list[float]], list[float]], error: Status
                   ) -> Observation | None:
        """One control period: ``substeps`` calls of ``step`` (one integration step of the
        state, the torques held) from the current state; an arithmetic error fails the run
        with ``error``. Then the time moves on, ``_check`` judges the new state, and the new
        :meth:`measure` is returned, or None once failed."""
        st = self.state
        try:
            for _ in range(self.substeps):
                st = step(st)
        except (ArithmeticError, ValueError) as exc:
            self._failure = (error, f"t = {self.t:.4f} s: {exc}")
            return None
        self.state = st
        self.t += self.control_period
        self._check()
        return None if self._failure is not None else self.measure()

    def failure(self) -> tuple[Status, str] | None:
        return self._failure

    def recordable(self) -> bool:
        """Whether the current state is finite (a failed period is never committed)."""
        return all(math.isfinite(v) for v in self.state)

    def sample(self) -> list[float]:
        """``[t, *state]``: the time and the state."""
        return [self.t, *self.state]
