"""The paper's torque controller (Section 5): LQR on the tangential motion with a preview
term, integral sliding mode on the yaw rate, and the torque map of Eq. 28.

The controller implements the controller contract (:mod:`ttwr_mj.core.contract`): called on
an observation it reads only the measured state (t, s, v, omega, phi) of it
(:meth:`PaperController.torques`, the law itself) and returns the wheel torques (T_r, T_l); it
does not know which plant it drives, and never sees a position. It works on plain floats
(one robot, the per-step path of a simulation) or on numpy arrays of states (many cases
sharing the path, the speed profile and the gains: the vectorised grids and batched sweeps).

Disturbances (Eq. 37) enter the tangential error system Delta X = (s - s~, v - v~) exactly as
Eq. 37 writes them, at the controller-plant interface so that they act on any plant:
the first component d_s drifts the arc-length state of the LQR (d/dt s_c = v + d_s, an
odometry error), the second d_v adds to the tangential acceleration the torque map realises
(V_dot = (h1 + d_v, h2), an actuation error). The curvature lookup k(s) of the dynamic target
uses the plant's arc length s. See ``docs/choices.md``.

Under saturation (a :class:`~ttwr_mj.core.params.MotorParams` drive, ``docs/choices.md``,
"The controller under saturation") two options of :class:`PaperGains` change what the
controller does; with ideal actuators (``motor=None``) neither has any effect:

- ``allocation``: ``"wheel"`` sends the printed torques and lets each drive clip its own
  (the paper's controller as printed); ``"steering"`` allocates them inside the drives'
  envelopes keeping the torque difference (steering) before the sum (speed)
  (:meth:`~ttwr_mj.core.motor.Envelope.steering_first`).
- ``anti_windup``: conditional integration of the two integral parts while the drives
  saturate. The LQR's reference (s~, v~, the preview b, all functions of time) runs on its
  own clock tau, which stops while the speed channel could not deliver the acceleration
  asked for (the arc-length error s - s~, the integral of the speed error, stops growing:
  the target waits for the robot instead of running away); the sliding surface's integral
  of omega~' (Eq. 26) is held while the steering channel saturates.

Saturation is judged from the controller's own estimate of the envelope at its slip-free wheel
speeds (v +- omega d/2) / r; the drive applies the true envelope at the true wheel speeds.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import solve_continuous_are

from ttwr_mj.core.chain import ChainModel
from ttwr_mj.core.contract import Observation
from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.motor import Envelope, wheel_spins
from ttwr_mj.core.params import MotorParams, PaperGains
from ttwr_mj.core.profiles import SpeedProfile, check_target

__all__ = [
    "DISTURBANCES",
    "PaperController",
    "Preview",
    "check_disturbance",
    "lqr_gain",
]

DISTURBANCES = ("none", "d1", "d2")


def check_disturbance(name: str) -> str:
    """Return ``name`` if it is a known disturbance (Eq. 37), else raise ParameterError."""
    if name not in DISTURBANCES:
        raise ParameterError(f"disturbance = {name!r} is not one of {', '.join(DISTURBANCES)}")
    return name


def lqr_gain(params: PaperGains) -> tuple[np.ndarray, np.ndarray]:
    """LQR of the tangential subsystem (Eq. 20, 23-24).

    Returns the gain K = B^T P / w_c, shape (1, 2), and the stabilising Riccati solution P,
    shape (2, 2), of -PA - A^T P + P B B^T P / w_c - Q = 0 for A = [[0, 1], [0, 0]],
    B = [0, 1]^T: P by ``scipy.linalg.solve_continuous_are`` and K by ``numpy.linalg.solve``,
    the two calls python-control's ``lqr`` makes without slycot (the tests hold this to
    ``control.lqr`` and to the closed form; python-control itself is not imported, since it
    imports matplotlib and scipy.signal, part of every worker's start:
    ``docs/choices.md``, "What a process imports").
    """
    a = np.array([[0.0, 1.0], [0.0, 0.0]])
    b = np.array([[0.0], [1.0]])
    q = np.diag([params.q_s, params.q_v])
    r = np.array([[params.w_c]])
    p = solve_continuous_are(a, b, q, r)
    return np.linalg.solve(r, b.T @ p), p


class Preview:
    """The preview term b(t) of Eq. 24 tabulated on a uniform time grid t_i = i dt.

    b solves db/dt = -(A - B B^T P / w_c)^T b - P eta, b(+inf) = 0, with eta = A X~ - dX~/dt
    = (0, -dv~/dt). Only B^T b = b[1] enters h1; it is tabulated from t = 0 to the horizon
    and taken as 0 beyond (where dv~/dt has died out). The table is filled from the dense
    output of one backward solve in blocks of ``BLOCK`` points as the run reaches them, so
    its memory follows the simulated time, not the horizon (a run that ends at the end of
    its path long before a large t_end tabulates only what it used).
    """

    #: Grid points evaluated at a time (65.5 s of b at dt = 1 ms, 0.5 MB).
    BLOCK = 65536

    #: Neglected forcing: the solve starts where |dv~/dt| stays below this fraction of
    #: ``atol`` x slowest rate / |P[:, 1]|, so what it leaves out of b is at most that
    #: fraction of ``atol`` (and it never starts in forcing of 1e-175 that the solver's error
    #: estimate cannot resolve: an invalid division, and steps that grow past the ramp).
    NEGLECT = 1e-3
    #: Absolute tolerance of the backward solve.
    ATOL = 1e-12

    def __init__(self, solution: Any, dt: float, size: int, start: float = math.inf) -> None:
        self._solution = solution  # b(t) of the backward solve (scipy OdeSolution)
        self.dt = dt  # grid spacing [s]
        self.size = size  # grid points from t = 0 to the horizon
        self.start = start  # where the backward solve started [s]: b = 0 after it
        self._table: list[float] = []  # b[1](i dt), plain floats for the per-step path

    @classmethod
    def solve(
        cls, speed: SpeedProfile, gain: np.ndarray, riccati: np.ndarray, horizon: float,
        dt: float = 1e-3,
    ) -> Preview:
        a_cl = np.array([[0.0, 1.0], [0.0, 0.0]]) - np.array([[0.0], [1.0]]) @ gain
        # Integrate backward from well past the horizon, where b has forgotten b(+inf) = 0,
        # or from where the forcing has died out if that comes first (b = 0 after it).
        slowest = float(np.min(np.abs(np.linalg.eigvals(a_cl).real)))
        tol = cls.NEGLECT * cls.ATOL * slowest / float(np.max(np.abs(riccati[:, 1])))
        t_far = min(horizon + 30.0 / slowest, speed.quiet_after(tol))
        m = -a_cl.T

        def rhs(t: float, b: np.ndarray) -> np.ndarray:
            eta1 = -speed(t)[1]
            return m @ b - riccati[:, 1] * eta1

        sol = solve_ivp(rhs, (t_far, 0.0), [0.0, 0.0], method="DOP853", rtol=1e-10,
                        atol=cls.ATOL, dense_output=True)
        # the grid of np.arange(0, horizon + 2 dt, dt): t_i = i * dt
        return cls(sol.sol, dt, math.ceil((horizon + 2.0 * dt) / dt), t_far)

    def _extend(self, need: int) -> list[float]:
        """The table filled to at least ``need`` points (at most ``size``)."""
        tab = self._table
        stop = min(self.size, max(need, len(tab) + self.BLOCK))
        times = np.arange(len(tab), stop, dtype=float) * self.dt
        inside = times[times <= self.start]  # b = 0 past the start of the solve
        tab.extend(self._solution(inside)[1].tolist() if len(inside) else [])
        tab.extend([0.0] * (len(times) - len(inside)))
        return tab

    def at(self, t: float) -> float:
        """b[1](t) by linear interpolation (plain float; 0 past the horizon)."""
        x = t / self.dt
        i = int(x)
        tab = self._table
        if i >= len(tab) - 1:
            if i >= self.size - 1:
                return 0.0
            tab = self._extend(i + 2)
        f = x - i
        return tab[i] + f * (tab[i + 1] - tab[i])


class PaperController:
    """LQR + integral sliding mode torque controller (Eq. 17-28), a
    :class:`~ttwr_mj.core.contract.TorqueController` (vectorised: it accepts observations
    of many cases as arrays).

    Parameters
    ----------
    model:
        The slip-free model whose torque map (Eq. 28) turns (h1, h2) into torques. For many
        cases at once, a model built by :meth:`SlipFreeModel.batch`; for a train, its
        :class:`~ttwr_mj.core.chain.ChainModel` (one case: the map reads every hitch angle
        of the observation, ``docs/model.md`` section 9).
    path:
        The reference curve: its curvature k(s) and dk/ds.
    speed:
        The tangential speed target v~(t) (Eq. 22 or Eq. 35).
    params:
        Gains (gamma, epsilon, lambda, zeta, Q, w_c).
    target:
        ``"dynamic"`` (Eq. 17/36: omega~ = k(s) v) or ``"static"`` (Eq. 35: omega~ = k(s~) v~).
    disturbance:
        ``"none"``, ``"d1"`` or ``"d2"`` (Eq. 37, Section 6.1).
    horizon:
        Time [s] up to which the preview b(t) is tabulated (the run's t_end).
    motor:
        The drives of the driven wheels (their envelope is what ``params.allocation`` and
        ``params.anti_windup`` work with), or None for ideal actuators.
    """

    vectorised = True

    #: The per-case state of a run (reset by :meth:`reset`, per slot by :meth:`restart`):
    #: e(0), the odometry drift and its rate, the anti-windup's paused time, flags, held
    #: integral and last omega~.
    _STATE = ("_e0", "_s_offset", "_d_s", "_paused", "_hold_clock", "_hold_surface", "_held",
              "_w_prev")

    def __init__(
        self, model: SlipFreeModel | ChainModel, path: Curve, speed: SpeedProfile,
        params: PaperGains, *, target: str = "dynamic", disturbance: str = "none",
        horizon: float = 30.0, motor: MotorParams | None = None,
    ) -> None:
        self.model = model
        #: the observation's hitch angles a train's torque map reads (none: the first's)
        self._hitches = model.topology.hitches()[::2] if isinstance(model, ChainModel) else ()
        self.path = path
        self.speed = speed
        self.params = params
        self.target = check_target(target)
        self.disturbance = check_disturbance(disturbance)
        self.gain, self.riccati = lqr_gain(params)
        self.preview = Preview.solve(speed, self.gain, self.riccati, horizon)
        self._k10 = -float(self.riccati[1, 0]) / params.w_c
        self._k11 = -float(self.riccati[1, 1]) / params.w_c
        self._inv_wc = 1.0 / params.w_c
        self._gamma_zeta = params.gamma / params.zeta
        self._lam, self._eps = params.lam, params.epsilon
        self._dynamic = self.target == "dynamic"
        self._preview_at = self.preview.at
        self._curvature_at = path.curvature_at
        ds, k_tab, dk_tab = path.curvature_table()
        self._s_grid = np.arange(len(k_tab)) * ds
        # k + i dk/ds: np.interp interpolates the real and imaginary parts with the same
        # weights, so one call gives both on the array path
        self._kdk_tab = k_tab + 1j * dk_tab
        self._vectorised = False
        self.envelope = None if motor is None else Envelope(motor)
        self._steering = self.envelope is not None and params.allocation == "steering"
        self._anti_windup = self.envelope is not None and params.anti_windup
        self._saturating = self._steering or self._anti_windup
        self.reset()

    def reset(self, scenario: Any = None) -> None:
        """Forget the run: the next call starts a new one (omega(0), e(0), odometry, the
        anti-windup's clock and held integral). ``scenario`` (the contract's argument) is not
        read: the controller was built for its scenario
        (:func:`ttwr_mj.sim.run.make_controller`)."""
        self._started = False
        self._e0: Any = 0.0
        self._s_offset: Any = 0.0
        self._d_s: Any = 0.0
        self._t_prev = 0.0
        self._paused: Any = 0.0  # time the anti-windup's reference clock stood still [s]
        self._hold_clock: Any = False  # the speed channel saturated at the last call
        self._hold_surface: Any = False  # the steering channel saturated at the last call
        self._held: Any = 0.0  # omega~' integrated while the steering channel saturated
        self._w_prev: Any = 0.0  # omega~ at the last call
        self._fresh: Any = True  # the cases not called since they (re)started
        self._restarts: list[int] = []  # slots to restart at the next call
        self._known: dict[float, int] = {}  # t -> its row of _table
        self._table = np.empty((1024, 4))  # (v~, dv~/dt, s~, b[1]) at the times of _known

    def restart(self, slot: int, scenario: Any = None) -> None:
        """Start the case in slot ``slot`` of a batch anew, as :meth:`reset` starts every
        case, the other slots' runs going on: a batch that refills its slots
        (:func:`ttwr_mj.sim.loop.run_batch_closed_loop`) calls it as it loads the slot's
        next case; its observations then carry one time per slot (``t`` an array) and every
        term of time is evaluated per case. With a :meth:`SlipFreeModel.batch` model the
        torque map of the slot becomes that of ``scenario.robot``."""
        self._restarts.append(slot)
        if isinstance(self.model.mu, np.ndarray):
            self.model.put(slot, scenario.robot)

    def _start(self, t: np.ndarray) -> None:
        """Per-case state arrays for the times ``t`` of a batch with a clock per slot, with
        the pending restarts applied (their cases fresh, their state as :meth:`reset`
        leaves it)."""
        if not isinstance(self._fresh, np.ndarray):  # the first call: every case starts
            for name in self._STATE:
                setattr(self, name, np.broadcast_to(getattr(self, name), t.shape).copy())
            self._fresh = np.ones(t.shape, dtype=bool)
            self._t_prev = t
        elif not self._restarts:  # no case starts: nothing to reset
            return
        slots = self._restarts
        self._restarts = []
        for name in self._STATE:
            getattr(self, name)[slots] = 0.0
        self._fresh[slots] = True
        self._t_prev = np.where(self._fresh, t, self._t_prev)

    def _reference_at(self, t: np.ndarray) -> tuple[Any, Any, Any, Any]:
        """(v~, dv~/dt, s~, b[1]) at each case's own time ``t``: the scalar
        :meth:`SpeedProfile.__call__` and :meth:`Preview.at` of each time (every case passes
        through the same times, so each is evaluated once and kept)."""
        known = self._known
        times = t.tolist()
        rows = list(map(known.get, times))
        if None in rows:  # times not met before
            for i, x in enumerate(times):
                if rows[i] is None:
                    row = known.get(x)
                    if row is None:
                        row = known[x] = len(known)
                        if row == len(self._table):  # double it
                            self._table = np.concatenate([self._table,
                                                          np.empty_like(self._table)])
                        self._table[row] = (*self.speed(x), self._preview_at(x))
                    rows[i] = row
        values = self._table[rows]
        return values[:, 0], values[:, 1], values[:, 2], values[:, 3]

    def _reference(self, tau: Any) -> tuple[Any, Any, Any, Any]:
        """(v~, dv~/dt, s~, b[1]) at the reference time ``tau`` (a float, or one per case)."""
        if isinstance(tau, np.ndarray):
            rows = np.array([(*self.speed(x), self._preview_at(x)) for x in tau.tolist()])
            return rows[:, 0], rows[:, 1], rows[:, 2], rows[:, 3]
        return (*self.speed(tau), self._preview_at(tau))

    def _curvature(self, s: Any) -> tuple[Any, Any]:
        if self._vectorised:
            kdk = np.interp(s, self._s_grid, self._kdk_tab)
            return kdk.real, kdk.imag
        return self._curvature_at(s)

    def __call__(self, obs: Observation) -> tuple[Any, Any]:
        """Wheel torques (T_r, T_l) [N m] for the observation ``obs``: :meth:`torques` of its
        measured state (t, s, v, omega, phi; for a train's model every hitch angle)."""
        if self._hitches:
            return self.torques(obs.t, obs.s, obs.v, obs.omega,
                                [getattr(obs, name) for name in self._hitches])
        return self.torques(obs.t, obs.s, obs.v, obs.omega, obs.phi)

    def torques(self, t: float, s: Any, v: Any, omega: Any, phi: Any) -> tuple[Any, Any]:
        """Wheel torques (T_r, T_l) [N m] for the measured state at time t [s].

        ``s`` [m], ``v`` [m/s], ``omega`` [rad/s], ``phi`` [rad] are floats, or arrays of the
        same shape for many cases (then the torques are arrays too).
        """
        first = not self._started
        if first:
            self._vectorised = isinstance(v, np.ndarray)
            self._started = True
            self._t_prev = t
        clocks = isinstance(t, np.ndarray)  # a batch whose slots have clocks of their own
        if clocks:
            self._start(t)
        if self._anti_windup:  # the reference clock stops while the speed channel saturates
            self._paused = self._paused + (t - self._t_prev) * self._hold_clock
            vt, dvt, st, preview = self._reference(t - self._paused)
        elif clocks:
            vt, dvt, st, preview = self._reference_at(t)
        else:
            vt, dvt, st = self.speed(t)
            preview = self._preview_at(t)
        # Arc-length state of the LQR: drifts by the integral of d_s (Eq. 37, first row;
        # without a disturbance d_s and the drift stay 0)
        if self.disturbance != "none":
            self._s_offset = self._s_offset + self._d_s * (t - self._t_prev)
        self._t_prev = t
        ds_err = s - (st - self._s_offset)
        dv_err = v - vt
        # Eq. 24: h1 = -(1/w_c) B^T (P dX + b), with k = -P[1, :] / w_c.
        h1 = self._k10 * ds_err + self._k11 * dv_err - preview * self._inv_wc
        if self.disturbance == "none":
            accel = h1
        elif self.disturbance == "d1":
            self._d_s, d_v = 5.0 * ds_err, 10.5 * dv_err
            accel = h1 + d_v
        else:  # d2
            sin, cos = ((np.array([math.sin(x) for x in t.tolist()]),
                         np.array([math.cos(x) for x in t.tolist()])) if clocks
                        else (math.sin(t), math.cos(t)))
            self._d_s, d_v = 0.2 * sin, 0.4 * cos
            accel = h1 + d_v
        # Yaw-rate target and its derivative (Eq. 17/36 dynamic, Eq. 35 static).
        if self._dynamic:
            k, dk = self._curvature(s)
            w_t = k * v
            dw_t = dk * v * v + k * accel
        else:
            k, dk = self._curvature(st)
            w_t = k * vt
            dw_t = dk * vt * vt + k * dvt
        e = omega - w_t
        if clocks:  # the cases that start now (below, as on the first call)
            fresh, self._fresh = self._fresh, np.zeros(t.shape, dtype=bool)
            self._e0 = np.where(fresh, e, self._e0)
            self._w_prev = np.where(fresh, w_t, self._w_prev)
        elif first:
            self._e0 = e  # S(omega(0)) = 0: the sliding surface starts through the initial state
            self._w_prev = w_t
        # S(omega) of Eq. 26 with omega~(0) := omega(0) is zeta (e - e0); zeta > 0, so its
        # sign is that of e - e0.
        surface = e - self._e0
        if self._anti_windup:  # the integral of omega~' held while the steering saturates
            self._held = self._held + (w_t - self._w_prev) * self._hold_surface
            self._w_prev = w_t
            surface = surface + self._held
        sign = np.sign(surface) if self._vectorised else (surface > 0.0) - (surface < 0.0)
        h2 = dw_t - self._lam * e - (self._gamma_zeta + self._eps * abs(e)) * sign  # Eq. 25-27
        lib = np if self._vectorised else math
        torques = self.model.torques(phi, v, omega, accel, h2, lib)
        if not self._saturating:
            return torques
        return self._saturate(*torques, v, omega, lib)

    def _saturate(self, torque_right: Any, torque_left: Any, v: Any, omega: Any,
                  lib: ModuleType) -> tuple[Any, Any]:
        """The torques sent to the drives under saturation (``allocation``), and the
        saturation flags of the anti-windup, from the envelope at the slip-free wheel
        speeds."""
        env = self.envelope
        spin_r, spin_l = wheel_spins(v, omega, self.model.r, self.model.d)
        if self._steering:
            out_r, out_l = env.steering_first(torque_right, torque_left, spin_r, spin_l, lib)
        else:
            out_r = env.apply(torque_right, spin_r, lib)
            out_l = env.apply(torque_left, spin_l, lib)
        if self._anti_windup:
            total, asked = out_r + out_l, torque_right + torque_left
            tol = 1e-9 * (1.0 + abs(asked))
            self._hold_clock = asked - total > tol  # more forward torque asked than given
            self._hold_surface = abs((torque_right - torque_left) - (out_r - out_l)) > tol
        if self._steering:
            return out_r, out_l
        return torque_right, torque_left  # each drive clips its own
