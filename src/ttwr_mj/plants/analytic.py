"""The slip-free analytic plants: the reduced dynamics (Eq. 16) integrated under the torques,
for one robot (:class:`AnalyticPlant`), for N robots at once (:class:`BatchAnalyticPlant`,
parameter grids such as Fig. 7 in one integration) and for a tractor pulling a chain of
trailers (:class:`ChainPlant`).

They integrate Mbar V_dot + C = B T together with the kinematics (Eq. 13), with the torques
held constant over each control period (zero-order hold, as a digital controller and the
MuJoCo plant do), by classical Runge-Kutta with ``substeps`` stages per period. They do not
take the shortcut V_dot = H: the torques computed by the controller are fed back through the
forward dynamics, so model and controller are checked together. With a ``motor`` the held
command goes through the drive's envelope (:class:`~ttwr_mj.core.motor.Envelope`) at the
slip-free wheel speeds of every Runge-Kutta stage, as MuJoCo's ``dcmotor`` applies it at every
physics step: the two plants saturate alike.

The batch integrates the state of every case as arrays of shape (N,) with the dynamics of
:meth:`~ttwr_mj.core.model.SlipFreeModel.batch` and the same :func:`rk4_step`, so case i does
the arithmetic of the scalar plant of case i and their trajectories agree to rounding
(``tests/plants/test_analytic.py``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict
from typing import Any

import numpy as np

from ttwr_mj import __version__
from ttwr_mj.core.chain import ChainModel
from ttwr_mj.core.contract import Observation, observation_type
from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError, require_positive
from ttwr_mj.core.model import BETA_LIMIT, SingularityError, SlipFreeModel
from ttwr_mj.core.motor import Envelope, wheel_spins
from ttwr_mj.core.params import MotorParams, RobotParams
from ttwr_mj.core.regime import jackknifed
from ttwr_mj.core.topology import Topology
from ttwr_mj.core.trajectory import BASE_COLUMNS, SPIN_COLUMNS, Status
from ttwr_mj.plants.base import FlatState, check_slots

#: |lambda h| beyond which classical Runge-Kutta diverges on a decaying mode (the stability
#: region of RK4 meets the negative real axis at -2.785): a numerical failure, not physics.
RK4_STABILITY = 2.785

STATE_COLUMNS = (*(c for c in BASE_COLUMNS if c not in ("T_r", "T_l")), *SPIN_COLUMNS)
_new = tuple.__new__


def rk4_step(rhs: Callable[[list], list], state: list, h: float) -> list:
    """One classical Runge-Kutta step of dx/dt = rhs(x) for a state given as a list of
    floats or of equally shaped arrays (elementwise arithmetic only)."""
    k1 = rhs(state)
    k2 = rhs([a + 0.5 * h * b for a, b in zip(state, k1, strict=True)])
    k3 = rhs([a + 0.5 * h * b for a, b in zip(state, k2, strict=True)])
    k4 = rhs([a + h * b for a, b in zip(state, k3, strict=True)])
    return [a + h / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4)
            for a, b1, b2, b3, b4 in zip(state, k1, k2, k3, k4, strict=True)]


class AnalyticPlant(FlatState):
    """Slip-free plant implementing :class:`ttwr_mj.plants.base.Plant`; its state is
    [x, y, theta, phi, v, omega, s].

    Parameters
    ----------
    robot:
        Robot parameters.
    control_period:
        Time [s] advanced per :meth:`advance` (torques held), default 1 ms.
    substeps:
        Runge-Kutta steps per control period.
    motor:
        The drives of the driven wheels, or None for ideal torque sources.
    """

    columns = STATE_COLUMNS

    def __init__(self, robot: RobotParams, control_period: float = 1e-3, substeps: int = 1,
                 motor: MotorParams | None = None) -> None:
        self.robot = robot
        self.motor = motor
        self._envelope = None if motor is None else Envelope(motor)
        self.model = SlipFreeModel(robot)
        self.control_period = require_positive("AnalyticPlant", "control_period", control_period)
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ParameterError("must be an integer >= 1", owner="AnalyticPlant",
                                 field="substeps", value=substeps, valid="an integer >= 1")
        self.substeps = substeps
        self._h = self.control_period / substeps  # the Runge-Kutta step [s]
        self.path: Curve | None = None
        self._failure: tuple[Status, str] | None = None
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, x: float, y: float, theta: float, phi: float) -> None:
        self.t = 0.0
        self.state = [float(x), float(y), float(theta), float(phi), 0.0, 0.0, 0.0]
        self._failure = None
        self._check()

    def measure(self) -> Observation:
        """The observation of the state: Q and theta0 from Theorem 1's geometry
        (:meth:`SlipFreeModel.trailer_pose`) and beta = mu phi, as the trajectory's rows."""
        x, y, th, phi, v, om, s = self.state
        x0, y0, th0 = self.model.trailer_pose(x, y, th, phi)
        return _new(Observation, (self.t, s, v, om, phi, self.model.mu * phi, x, y, th, x0, y0,
                                  th0, self.path))

    def _rhs(self, st: list[float], tr: float, tl: float) -> list[float]:
        _, _, th, phi, v, om, _ = st
        if abs(self.model.mu * phi) >= BETA_LIMIT:
            raise SingularityError("beta reached the singularity pi/2")
        env = self._envelope
        if env is not None:
            spin_r, spin_l = wheel_spins(v, om, self.model.r, self.model.d)
            tr, tl = env.apply(tr, spin_r), env.apply(tl, spin_l)
        dv, dom, dphi = self.model.accelerations(phi, v, om, tr, tl)
        return [v * math.cos(th), v * math.sin(th), om, dphi, dv, dom, v]

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> Observation | None:
        if self._failure is not None:
            return None
        return self._integrate(
            lambda st: rk4_step(lambda x: self._rhs(x, torque_right, torque_left), st, self._h),
            Status.JACKKNIFED)

    def _check(self) -> None:
        phi, v = self.state[3], self.state[4]
        if not all(math.isfinite(v) for v in self.state):
            self._failure = (Status.DIVERGED, f"t = {self.t:.4f} s: non-finite state {self.state}")
        elif -self.model.hitch_rate(phi, v) * self._h > RK4_STABILITY:
            self._failure = (Status.DIVERGED, stiff_message(
                self.t, -self.model.hitch_rate(phi, v) * self._h))
        else:
            self._failure = jackknifed(self.t, [self.model.mu * self.state[3]])

    def decode(self, samples: Sequence[list[float]]) -> np.ndarray:
        return _rows(self.model, np.asarray(samples, dtype=float).reshape(len(samples), 8))

    def meta(self) -> dict[str, Any]:
        return _meta(self, "robot", self.robot.to_dict())


class BatchAnalyticPlant:
    """The slip-free plant of :class:`AnalyticPlant` for N robots at once (implements
    :class:`~ttwr_mj.plants.base.BatchPlant`).

    Parameters
    ----------
    robots:
        One parameter set per case (length N >= 1).
    control_period:
        Time [s] advanced per :meth:`advance`, default 1 ms.
    substeps:
        Runge-Kutta steps per control period.
    motor:
        The drives of every case, or None for ideal torque sources.
    slots:
        Cases stepped at once (default all): slot i starts with case i, and :meth:`load`
        puts any case of ``robots`` into a slot.

    Notes
    -----
    A case is ``jackknifed`` when |beta| = |mu phi| reaches ``BETA_LIMIT`` (the hitch limit,
    :data:`~ttwr_mj.core.regime.HITCH_LIMIT`) at any Runge-Kutta stage of a period (that
    period is then not committed, as in the scalar plant) or after it; it has diverged when
    its state is not finite. Where the scalar plant gets a math domain error from a
    non-finite stage and calls it jackknifed, numpy gives NaN and the case is called
    diverged.
    """

    columns = STATE_COLUMNS

    def __init__(self, robots: Sequence[RobotParams], control_period: float = 1e-3,
                 substeps: int = 1, motor: MotorParams | None = None,
                 slots: int | None = None) -> None:
        if len(robots) < 1:
            raise ParameterError("BatchAnalyticPlant.robots must hold at least one robot")
        self.motor = motor
        self._envelope = None if motor is None else Envelope(motor)
        self.robots = tuple(robots)
        self.size = check_slots("BatchAnalyticPlant", slots, len(self.robots))
        self.model = SlipFreeModel.batch(list(self.robots[:self.size]))
        self._case = list(range(self.size))  # the case in each slot
        self.control_period = require_positive("BatchAnalyticPlant", "control_period",
                                               control_period)
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ParameterError("must be an integer >= 1", owner="BatchAnalyticPlant",
                                 field="substeps", value=substeps, valid="an integer >= 1")
        self.substeps = substeps
        self._h = self.control_period / substeps  # the Runge-Kutta step [s]
        self.path: Curve | None = None
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, x: Any, y: Any, theta: Any, phi: Any) -> None:
        n = self.size
        zero = np.zeros(n)
        self.clock = 0.0
        self._own_clocks = False  # the slots share the clock until one is loaded
        self._t = zero.copy()  # per-slot time [s]: frozen cases keep theirs
        self.state = [np.broadcast_to(np.asarray(c, dtype=float), (n,)).copy()
                      for c in (x, y, theta, phi)] + [zero.copy(), zero.copy(), zero.copy()]
        self._failed = np.zeros(n, dtype=bool)
        self._failures: dict[int, tuple[Status, str]] = {}
        self._check(np.ones(n, dtype=bool))

    def load(self, slot: int, case: int, x: float, y: float, theta: float, phi: float
             ) -> None:
        """Put case ``case`` (of ``robots``) at rest into slot ``slot``, as :meth:`reset`
        places it: its clock at 0, its failure cleared; the other slots are untouched."""
        if self._case[slot] != case:
            self.model.put(slot, self.robots[case])
            self._case[slot] = case
        self._own_clocks = True
        self._t[slot] = 0.0
        for column, value in zip(self.state, (x, y, theta, phi, 0.0, 0.0, 0.0), strict=True):
            column[slot] = value
        self._failed[slot] = False
        self._failures.pop(slot, None)
        one = np.zeros(self.size, dtype=bool)
        one[slot] = True
        self._check(one)

    def measure(self) -> Observation:
        x, y, th, phi, v, om, s = self.state
        x0, y0, th0 = self.model.trailer_pose(x, y, th, phi, np)
        t = self._t.copy() if self._own_clocks else self.clock
        return Observation(t, s, v, om, phi, self.model.mu * phi, x, y, th, x0, y0, th0,
                           self.path)

    def _rhs(self, st: list[np.ndarray], tr: np.ndarray, tl: np.ndarray,
             singular: np.ndarray) -> list[np.ndarray]:
        _, _, th, phi, v, om, _ = st
        singular |= np.abs(self.model.mu * phi) >= BETA_LIMIT
        env = self._envelope
        if env is not None:
            spin_r, spin_l = wheel_spins(v, om, self.model.r, self.model.d)
            tr, tl = env.apply(tr, spin_r, np), env.apply(tl, spin_l, np)
        dv, dom, dphi = self.model.accelerations(phi, v, om, tr, tl, np)
        return [v * np.cos(th), v * np.sin(th), om, dphi, dv, dom, v]

    def advance(self, torque_right: np.ndarray, torque_left: np.ndarray,
                active: np.ndarray, record_next: bool = False) -> None:
        moving = active & ~self._failed
        self.clock += self.control_period
        if not moving.any():
            return
        h = self.control_period / self.substeps
        singular = np.zeros(self.size, dtype=bool)
        st = self.state
        with np.errstate(all="ignore"):  # frozen or failing cases: checked below, per case
            for _ in range(self.substeps):
                st = rk4_step(lambda x: self._rhs(x, torque_right, torque_left, singular), st, h)
        stage_singular = moving & singular
        commit = moving & ~singular
        for i in np.flatnonzero(stage_singular):
            self._fail(int(i), Status.JACKKNIFED,
                       f"t = {self._t[i]:.4f} s: beta reached the singularity pi/2")
        self.state = [np.where(commit, new, old) for new, old in zip(st, self.state, strict=True)]
        self._t = np.where(commit, self._t + self.control_period, self._t)
        self._check(commit)

    def _fail(self, case: int, status: Status, message: str) -> None:
        self._failed[case] = True
        self._failures[case] = (status, message)

    def _check(self, cases: np.ndarray) -> None:
        state = np.array(self.state)  # (7, N)
        finite = np.isfinite(state).all(axis=0)
        with np.errstate(invalid="ignore"):
            beta = self.model.mu * state[3]
            singular = finite & (np.abs(beta) >= BETA_LIMIT)
            stiffness = -self.model.hitch_rate(state[3], state[4], np) * self._h
        for i in np.flatnonzero(cases & ~finite):
            self._fail(int(i), Status.DIVERGED,
                       f"t = {self._t[i]:.4f} s: non-finite state {state[:, i].tolist()}")
        for i in np.flatnonzero(cases & finite & (stiffness > RK4_STABILITY)):
            self._fail(int(i), Status.DIVERGED, stiff_message(self._t[i], stiffness[i]))
        for i in np.flatnonzero(cases & singular):
            self._fail(int(i), *jackknifed(float(self._t[i]), [float(beta[i])]))

    def failed(self) -> np.ndarray:
        return self._failed.copy()

    def recordable(self) -> np.ndarray:
        """Mask of the cases whose current state is finite."""
        return np.isfinite(np.array(self.state)).all(axis=0)

    def failure(self, case: int) -> tuple[Status, str] | None:
        return self._failures.get(case)

    def sample(self) -> np.ndarray:
        """(N, 8): per case t, then the state x, y, theta, phi, v, omega, s."""
        return np.column_stack([self._t, *self.state])

    def decode(self, samples: np.ndarray) -> np.ndarray:
        return _rows(self.model, samples)

    def meta(self, case: int) -> dict[str, Any]:
        """Everything needed to reproduce case ``case`` (of ``robots``) on its own."""
        return {
            "engine": "analytic",
            "robot": self.robots[case].to_dict(),
            "control_period": self.control_period,
            "integrator": f"RK4, {self.substeps} step(s) per control period, torques held; "
                          f"vectorised over {self.size} cases",
            "actuator": "ideal" if self.motor is None else "motor",
            "motor": None if self.motor is None else self.motor.to_dict(),
            "ttwr_mj": __version__,
        }


def _rows(model: SlipFreeModel, samples: np.ndarray) -> np.ndarray:
    """Rows (..., len(STATE_COLUMNS)) from samples (..., 8) of [t, x, y, theta, phi, v,
    omega, s]: the trailer pose from Theorem 1's geometry (:meth:`SlipFreeModel.trailer_pose`),
    beta = mu phi (Eq. 4) and the slip-free wheel spins (Eq. 5-6); the model's parameters
    broadcast over the case axis."""
    t, x, y, th, phi, v, om, s = np.moveaxis(samples, -1, 0)
    with np.errstate(invalid="ignore"):  # a failed case's NaN state
        x0, y0, th0 = model.trailer_pose(x, y, th, phi, np)
        beta = model.mu * phi
        spin_r, spin_l = wheel_spins(v, om, model.r, model.d)
    return np.stack([t, x, y, th, x0, y0, th0, phi, beta, v, om, s, spin_r, spin_l], axis=-1)


def stiff_message(t: float, stiffness: float) -> str:
    """The failure message of a hitch mode too stiff for the Runge-Kutta step."""
    return (f"t = {t:.4f} s: the hitch mode is too stiff for the integration step: "
            f"|v g'(phi)| h = {stiffness:.3g} > {RK4_STABILITY} (RK4's stability limit; the "
            "link a (1 - mu) is short for this speed: use more substeps or a shorter period)")


class ChainPlant(FlatState):
    """The slip-free plant of a tractor and its chain of trailers
    (:class:`~ttwr_mj.core.chain.ChainModel`), integrated as :class:`AnalyticPlant` is: RK4
    with ``substeps`` steps per control period, the torques held, through the drives'
    envelope with a ``motor``. Its state is [x, y, theta, phi_0 .. phi_{N-1}, v, omega, s].

    Its methods are those of :class:`~ttwr_mj.plants.base.Plant` with the topology in place
    of the robot: :meth:`reset` takes the first hitch's angle (the others straight) or one
    per trailer, :meth:`measure` returns the record of
    :func:`~ttwr_mj.core.contract.observation_type` (every trailer's pose and hitch; for one
    trailer the fields and values of :class:`AnalyticPlant`'s observation) and
    :attr:`columns` are the topology's base columns. The ``analytic`` engine runs a train on
    it (``docs/model.md``, section 9).
    """

    def __init__(self, topology: Topology, control_period: float = 1e-3, substeps: int = 1,
                 motor: MotorParams | None = None) -> None:
        self.topology = topology
        self.model = ChainModel(topology)
        self.motor = motor
        self._envelope = None if motor is None else Envelope(motor)
        self.control_period = require_positive("ChainPlant", "control_period", control_period)
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ParameterError("must be an integer >= 1", owner="ChainPlant",
                                 field="substeps", value=substeps, valid="an integer >= 1")
        self.substeps = substeps
        self._h = self.control_period / substeps
        self.columns = (*(c for c in topology.base_columns() if c not in ("T_r", "T_l")),
                        *SPIN_COLUMNS)
        self.observation_type = observation_type(self.model.n)
        self.path: Curve | None = None
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, x: float, y: float, theta: float, phi: float | Sequence[float]) -> None:
        """Place the chain at rest: P at (x, y) [m], tractor yaw theta, the first hitch at
        ``phi`` [rad] and the others straight, or each hitch at its angle of ``phi``."""
        phis = [phi, *[0.0] * (self.model.n - 1)] if np.ndim(phi) == 0 else list(phi)
        if len(phis) != self.model.n:
            raise ParameterError(f"must hold one hitch angle per trailer ({self.model.n})",
                                 owner="ChainPlant", field="phis", value=tuple(phis),
                                 valid=f"{self.model.n} angles")
        self.t = 0.0
        self.state = [float(x), float(y), float(theta), *map(float, phis), 0.0, 0.0, 0.0]
        self._failure: tuple[Status, str] | None = None
        self._check()

    def measure(self) -> tuple:
        """t, s, v, omega, each hitch's (phi_k, beta_k), the tractor's pose, each trailer's
        pose (Eq. 7, :meth:`~ttwr_mj.core.chain.ChainModel.poses`) and the path."""
        n, st = self.model.n, self.state
        x, y, th, phis, (v, om, s) = st[0], st[1], st[2], st[3:3 + n], st[3 + n:]
        hitches = [a for mu, phi in zip(self.model.mu, phis, strict=True) for a in (phi, mu * phi)]
        poses = [c for pose in self.model.poses(x, y, th, phis) for c in pose]
        return self.observation_type(self.t, s, v, om, *hitches, x, y, th, *poses, self.path)

    def _rhs(self, st: list[float], tr: float, tl: float) -> list[float]:
        v, om = st[-3], st[-2]
        env = self._envelope
        if env is not None:
            spin_r, spin_l = wheel_spins(v, om, self.model.r, self.model.d)
            tr, tl = env.apply(tr, spin_r), env.apply(tl, spin_l)
        return [*self.model.derivative(st[:-1], tr, tl), v]

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> tuple | None:
        """Hold the torques for one control period; the new :meth:`measure`, or None once
        the chain has failed (:meth:`failure`)."""
        if self._failure is not None:
            return None
        return self._integrate(
            lambda st: rk4_step(lambda x: self._rhs(x, torque_right, torque_left), st, self._h),
            Status.JACKKNIFED)

    def _check(self) -> None:
        n, st = self.model.n, self.state
        phis, v, om = st[3:3 + n], st[3 + n], st[4 + n]
        if not all(math.isfinite(c) for c in st):
            self._failure = (Status.DIVERGED, f"t = {self.t:.4f} s: non-finite state {st}")
            return
        self._failure = jackknifed(self.t, [mu * phi for mu, phi
                                            in zip(self.model.mu, phis, strict=True)])
        if self._failure is not None:
            return
        stiffness = max(-rate * self._h for rate in self.model.hitch_rates(phis, v, om))
        if stiffness > RK4_STABILITY:
            self._failure = (Status.DIVERGED, stiff_message(self.t, stiffness))

    def decode(self, samples: Sequence[list[float]]) -> np.ndarray:
        """Rows in the order of :attr:`columns`: the poses from the geometry, beta_k =
        mu_k phi_k and the slip-free spins of the driven wheels."""
        n, rows = self.model.n, []
        for t, x, y, th, *rest in samples:
            phis, (v, om, s) = rest[:n], rest[n:]
            poses = [c for pose in self.model.poses(x, y, th, phis) for c in pose]
            hitches = [a for mu, p in zip(self.model.mu, phis, strict=True) for a in (p, mu * p)]
            rows.append([t, x, y, th, *poses, *hitches, v, om, s,
                         *wheel_spins(v, om, self.model.r, self.model.d)])
        return np.array(rows, dtype=float).reshape(len(rows), len(self.columns))

    def meta(self) -> dict[str, Any]:
        """What reproduces the plant: the topology, the integration, the drives, versions."""
        return _meta(self, "topology", asdict(self.topology))


def _meta(plant: AnalyticPlant | ChainPlant, key: str, robot: dict[str, Any]) -> dict[str, Any]:
    """The metadata of a scalar slip-free plant, its robot recorded under ``key``."""
    return {
        "engine": "analytic",
        key: robot,
        "control_period": plant.control_period,
        "integrator": f"RK4, {plant.substeps} step(s) per control period, torques held",
        "actuator": "ideal" if plant.motor is None else "motor",
        "motor": None if plant.motor is None else plant.motor.to_dict(),
        "ttwr_mj": __version__,
    }
