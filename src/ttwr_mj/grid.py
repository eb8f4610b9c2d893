"""Many closed-loop runs at once: the batch plant interface, its runner and the vectorised
slip-free plant (parameter grids such as Fig. 7 in one integration).

N cases that share the path, the speed target, the gains and the control period but differ
in their robot (mu, a, masses) are integrated together: the state of every case is an array
of shape (N,), the controller is called once per control period on the arrays (see
:class:`~ttwr_mj.controller.Controller`), and the slip-free dynamics are those of
:meth:`~ttwr_mj.model.SlipFreeModel.batch` integrated by the shared
:func:`~ttwr_mj.analytic_plant.rk4_step`. Each case stops on its own (end of the path, t_end,
singularity |beta| -> pi/2, divergence): it is frozen, its record closed, while the others go
on. Case i of a batch does the arithmetic of the scalar run of case i, so its trajectory
equals that of :func:`ttwr_mj.simulate.run_closed_loop` with an
:class:`~ttwr_mj.analytic_plant.AnalyticPlant` to rounding.

:class:`BatchPlant` is the interface the runner :func:`run_batch_closed_loop` needs; a batched
MuJoCo plant can implement it too.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any, Protocol

import numpy as np

from . import __version__
from .analytic_plant import STATE_COLUMNS, rk4_step
from .controller import Controller
from .errors import ParameterError, require_positive
from .model import BETA_LIMIT, SlipFreeModel
from .params import RobotParams
from .scenario import Scenario, preset
from .simulate import make_controller, run_scenario
from .trajectory import Status, Trajectory

#: The (mu, a) grid of Fig. 7: mu in [-8, 0.8] by 0.2 (45 values), a in [0.2, 0.8] m by 0.02
#: m (31 values). It holds the values of Fig. 5 and 6 (mu = 0, 0.8, -4, -5.6, -8; a = 0.2, 0.4).
FIG7_MU = tuple(round(-8.0 + 0.2 * i, 10) for i in range(45))
FIG7_LINK = tuple(round(0.2 + 0.02 * i, 10) for i in range(31))


class BatchPlant(Protocol):
    """N simulated TTWRs advanced together, one control period at a time.

    All cases share one clock and one control period; a case that has failed (or that the
    runner has frozen) keeps its state. Arrays are of shape (N,) unless stated.

    Attributes
    ----------
    size:
        The number of cases N.
    control_period:
        Time [s] one :meth:`advance` call moves the active cases forward (torques held).
    columns:
        Names of the values of each row of :meth:`decode`: those of
        :attr:`ttwr_mj.plant.Plant.columns`.
    """

    size: int
    control_period: float
    columns: tuple[str, ...]

    def reset(self, x: Any, y: Any, theta: Any, phi: Any) -> None:
        """Place every robot at rest: P at (x, y) [m], yaw theta, hitch angle phi [rad]
        (floats for all cases or arrays (N,))."""
        ...

    def measure(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t [s] of the active cases, s [m], v [m/s], omega [rad/s], phi [rad])."""
        ...

    def advance(self, torque_right: np.ndarray, torque_left: np.ndarray,
                active: np.ndarray, record_next: bool = False) -> None:
        """Hold the wheel torques T_r, T_l [N m] for one control period on the cases where
        the boolean mask ``active`` is true; the others keep their state. ``record_next``
        says that :meth:`sample` follows (a plant may prepare the sample in the step)."""
        ...

    def failed(self) -> np.ndarray:
        """Boolean mask of the cases that have failed (a failed case stays failed)."""
        ...

    def failure(self, case: int) -> tuple[Status, str] | None:
        """None while case ``case`` is valid, else its status and a message."""
        ...

    def sample(self) -> np.ndarray:
        """The current sample of every case in the plant's raw form, shape (N, K): a new
        array, cheap to take. :meth:`decode` turns it into rows."""
        ...

    def decode(self, samples: np.ndarray) -> np.ndarray:
        """Rows (..., N, len(columns)) from samples (..., N, K) of :meth:`sample`, stacked
        along any leading axes (the runner decodes many control periods in one call)."""
        ...

    def meta(self, case: int) -> dict[str, Any]:
        """Everything needed to reproduce case ``case`` on its own."""
        ...


class BatchAnalyticPlant:
    """The slip-free plant of :class:`~ttwr_mj.analytic_plant.AnalyticPlant` for N robots at
    once (implements :class:`BatchPlant`).

    Parameters
    ----------
    robots:
        One parameter set per case (length N >= 1).
    control_period:
        Time [s] advanced per :meth:`advance`, default 1 ms.
    substeps:
        Runge-Kutta steps per control period.

    Notes
    -----
    A case is singular when |beta| = |mu phi| reaches ``BETA_LIMIT`` at any Runge-Kutta stage
    of a period (that period is then not committed, as in the scalar plant) or after it; it
    has diverged when its state is not finite. Where the scalar plant gets a math domain
    error from a non-finite stage and calls it singular, numpy gives NaN and the case is
    called diverged.
    """

    columns = STATE_COLUMNS

    def __init__(self, robots: Sequence[RobotParams], control_period: float = 1e-3,
                 substeps: int = 1) -> None:
        if len(robots) < 1:
            raise ParameterError("BatchAnalyticPlant.robots must hold at least one robot")
        self.robots = tuple(robots)
        self.size = len(self.robots)
        self.model = SlipFreeModel.batch(list(self.robots))
        self.control_period = require_positive("BatchAnalyticPlant", "control_period",
                                               control_period)
        if isinstance(substeps, bool) or not isinstance(substeps, int) or substeps < 1:
            raise ParameterError(f"BatchAnalyticPlant.substeps = {substeps!r} must be an "
                                 "integer >= 1")
        self.substeps = substeps
        self.reset(0.0, 0.0, 0.0, 0.0)

    def reset(self, x: Any, y: Any, theta: Any, phi: Any) -> None:
        n = self.size
        zero = np.zeros(n)
        self.clock = 0.0
        self._t = zero.copy()  # per-case time [s]: frozen cases keep theirs
        self.state = [np.broadcast_to(np.asarray(c, dtype=float), (n,)).copy()
                      for c in (x, y, theta, phi)] + [zero.copy(), zero.copy(), zero.copy()]
        self._failed = np.zeros(n, dtype=bool)
        self._failures: dict[int, tuple[Status, str]] = {}
        self._check(np.ones(n, dtype=bool))

    def measure(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        _, _, _, phi, v, om, s = self.state
        return self.clock, s, v, om, phi

    def _rhs(self, st: list[np.ndarray], tr: np.ndarray, tl: np.ndarray,
             singular: np.ndarray) -> list[np.ndarray]:
        _, _, th, phi, v, om, _ = st
        singular |= np.abs(self.model.mu * phi) >= BETA_LIMIT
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
            self._fail(int(i), Status.SINGULAR,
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
        for i in np.flatnonzero(cases & ~finite):
            self._fail(int(i), Status.DIVERGED,
                       f"t = {self._t[i]:.4f} s: non-finite state {state[:, i].tolist()}")
        for i in np.flatnonzero(cases & singular):
            b = float(beta[i])
            self._fail(int(i), Status.SINGULAR,
                       f"t = {self._t[i]:.4f} s: |beta| = {abs(b):.4f} rad reached the "
                       f"singularity pi/2 of the slip-free model (cos beta = {math.cos(b):.2e})")

    def failed(self) -> np.ndarray:
        return self._failed.copy()

    def failure(self, case: int) -> tuple[Status, str] | None:
        return self._failures.get(case)

    def sample(self) -> np.ndarray:
        """(N, 8): per case t, then the state x, y, theta, phi, v, omega, s."""
        return np.column_stack([self._t, *self.state])

    def decode(self, samples: np.ndarray) -> np.ndarray:
        t, x, y, th, phi, v, om, s = np.moveaxis(samples, -1, 0)
        with np.errstate(invalid="ignore"):
            x0, y0, th0 = self.model.trailer_pose(x, y, th, phi, np)
            beta = self.model.mu * phi
        return np.stack([t, x, y, th, x0, y0, th0, phi, beta, v, om, s], axis=-1)

    def meta(self, case: int) -> dict[str, Any]:
        return {
            "engine": "analytic",
            "robot": self.robots[case].to_dict(),
            "control_period": self.control_period,
            "integrator": f"RK4, {self.substeps} step(s) per control period, torques held; "
                          f"vectorised over {self.size} cases",
            "ttwr_mj": __version__,
        }


class _Recorder:
    """Per-case sample tables in one preallocated block (columns, cases, samples).

    Samples are kept raw (:meth:`BatchPlant.sample`) and decoded ``chunk`` control periods at
    a time, so that the per-period cost of recording is one copy of the raw sample.
    """

    def __init__(self, plant: BatchPlant, cases: int, capacity: int, chunk: int = 64) -> None:
        self.plant = plant
        self.columns = [*plant.columns, "T_r", "T_l"]
        self.store = np.empty((len(self.columns), cases, capacity))
        self.count = np.zeros(cases, dtype=int)
        self.chunk = chunk
        self._pending: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def add(self, mask: np.ndarray, sample: np.ndarray, tr: np.ndarray,
            tl: np.ndarray) -> None:
        """Record ``sample`` (N, K) with torques (N,) for the cases where ``mask`` is true."""
        self._pending.append((mask.copy(), sample, np.array(tr, dtype=float),
                              np.array(tl, dtype=float)))
        if len(self._pending) >= self.chunk:
            self.flush()

    def flush(self) -> None:
        """Decode the pending samples and append them to each case's table, in order."""
        if not self._pending:
            return
        masks, samples, tr, tl = (np.stack(p) for p in zip(*self._pending, strict=True))
        self._pending = []
        table = np.concatenate([self.plant.decode(samples), tr[..., None], tl[..., None]],
                               axis=-1)  # (periods, N, columns)
        at = self.count + np.cumsum(masks, axis=0) - 1  # slot of each recorded sample
        period, case = np.nonzero(masks)
        self.store[:, case, at[period, case]] = table[period, case].T
        self.count += masks.sum(axis=0)

    def data(self, case: int) -> dict[str, np.ndarray]:
        self.flush()
        k = self.count[case]
        return {name: self.store[c, case, :k] for c, name in enumerate(self.columns)}


def run_batch_closed_loop(
    plant: BatchPlant, controller: Controller, *, t_end: float, s_end: float,
    record_period: float, meta: Sequence[dict[str, Any]] | None = None,
) -> list[Trajectory]:
    """Drive the N cases of ``plant`` with ``controller`` (called on arrays) until each
    reaches t_end [s] or arc length s_end [m] or fails; one trajectory per case.

    Case by case this is :func:`ttwr_mj.simulate.run_closed_loop`: samples every
    ``record_period`` (rounded to whole control periods) and at the last step; a failure or a
    non-finite torque stops the case with its status and message, its last finite sample
    recorded. A stopped case is frozen while the others go on; the loop ends when none is
    left. ``meta`` holds one metadata dict per case.
    """
    n = plant.size
    if meta is not None and len(meta) != n:
        raise ParameterError(f"run_batch_closed_loop: {len(meta)} meta dicts for {n} cases")
    n_record = max(1, round(record_period / plant.control_period))
    n_steps = math.ceil(t_end / plant.control_period - 1e-9)
    controller.reset()
    recorder = _Recorder(plant, n, n_steps // n_record + 3)
    status = [Status.OK] * n
    message = [""] * n
    active = np.ones(n, dtype=bool)
    step = 0
    with np.errstate(all="ignore"):  # frozen and failing cases are detected per case below
        t, s, v, omega, phi = plant.measure()
        while True:
            torque_right, torque_left = controller(t, s, v, omega, phi)
            if step >= n_steps:
                done = active.copy()
            elif s.max() >= s_end:  # some case is at the end of the path (or frozen there)
                done = active & (s >= s_end)
            else:
                done = None
            ending = done is not None and bool(done.any())
            if step % n_record == 0:
                recorder.add(active, plant.sample(), torque_right, torque_left)
            elif ending:
                recorder.add(done, plant.sample(), torque_right, torque_left)
            if ending:
                active &= ~done
            if not math.isfinite((torque_right + torque_left).sum()):  # find the cases
                bad = active & ~(np.isfinite(torque_right) & np.isfinite(torque_left))
                for i in np.flatnonzero(bad):
                    status[i] = Status.DIVERGED
                    message[i] = f"t = {t:.4f} s: the controller returned non-finite torques"
                active &= ~bad
                ending = True
            if ending and not active.any():
                break
            plant.advance(torque_right, torque_left, active,
                          record_next=(step + 1) % n_record == 0)
            newly = active & plant.failed()
            if newly.any():
                sample = plant.sample()
                finite = np.isfinite(plant.decode(sample)).all(axis=1)
                recorder.add(newly & finite, sample, torque_right, torque_left)
                for i in np.flatnonzero(newly):
                    status[i], message[i] = plant.failure(int(i))
                active &= ~newly
                if not active.any():
                    break
            t, s, v, omega, phi = plant.measure()
            step += 1
    metas = meta or [{} for _ in range(n)]
    return [Trajectory(data=recorder.data(i), meta=dict(metas[i]), status=status[i],
                       message=message[i]) for i in range(n)]


def grid_robots(base: RobotParams, mus: Sequence[float],
                links: Sequence[float]) -> list[RobotParams]:
    """``base`` with every (a, mu) of the grid, a-major: case i * len(mus) + j has
    a = links[i] [m], mu = mus[j]."""
    return [replace(base, link_length=float(a), mu=float(m)) for a in links for m in mus]


def run_batch_scenario(scenario: Scenario, robots: Sequence[RobotParams],
                       phi0: Any = None) -> list[Trajectory]:
    """Run ``scenario`` once per robot on the vectorised slip-free plant.

    Parameters
    ----------
    scenario:
        Path, speed target, gains, target kind, disturbance, duration and periods shared by
        all cases (its own ``robot`` is not used).
    robots:
        One parameter set per case.
    phi0:
        Initial hitch angle [rad]: a float or an array (N,); default ``scenario.phi0``.

    Returns
    -------
    list of Trajectory
        Case i's trajectory, with the metadata of ``run_scenario`` for
        ``replace(scenario, robot=robots[i])`` (versions left out).
    """
    phi0 = scenario.phi0 if phi0 is None else phi0
    phis = np.broadcast_to(np.asarray(phi0, dtype=float), (len(robots),))
    plant = BatchAnalyticPlant(robots, control_period=scenario.control_period)
    controller = make_controller(scenario, plant.model)
    x, y, heading = scenario.path.start_pose()
    plant.reset(x, y, heading, phis)
    meta = [{"engine": "analytic",
             "scenario": replace(scenario, robot=r, phi0=float(p)).describe(),
             "plant": plant.meta(i)} for i, (r, p) in enumerate(zip(robots, phis, strict=True))]
    return run_batch_closed_loop(plant, controller, t_end=scenario.duration,
                                 s_end=scenario.path.length,
                                 record_period=scenario.record_period, meta=meta)


def benchmark(quick: bool = False, loop_cases: int | None = None) -> dict[str, Any]:
    """Time the Fig. 7 grid (cycloid, mu x a, full closed-loop runs) vectorised and as a loop
    of scalar runs (:func:`ttwr_mj.simulate.run_scenario`), in one process.

    ``quick`` uses a 9 x 5 grid and runs of 5 s instead of 45 x 31 and 20 s. ``loop_cases``
    times the loop on the first cases only and extrapolates per case to the grid
    (``grid_loop_cases`` says how many were run, ``grid_loop_extrapolated`` whether); the
    default runs the whole loop. Times are wall-clock seconds.
    """
    sc = preset("cycloid")
    mus, links = FIG7_MU, FIG7_LINK
    if quick:
        sc = replace(sc, t_end=5.0)
        mus, links = tuple(np.linspace(-8.0, 0.8, 9)), tuple(np.linspace(0.2, 0.8, 5))
    robots = grid_robots(sc.robot, mus, links)
    n_loop = len(robots) if loop_cases is None else max(1, min(loop_cases, len(robots)))
    start = time.perf_counter()
    run_batch_scenario(sc, robots)
    vectorised = time.perf_counter() - start
    start = time.perf_counter()
    for robot in robots[:n_loop]:
        run_scenario(replace(sc, robot=robot))
    loop = (time.perf_counter() - start) * len(robots) / n_loop
    return {
        "grid_cases": len(robots),
        "grid_shape": [len(links), len(mus)],
        "grid_run_s": sc.duration,
        "grid_vectorised_s": vectorised,
        "grid_loop_s": loop,
        "grid_loop_cases": n_loop,
        "grid_loop_extrapolated": n_loop < len(robots),
        "grid_speedup": loop / vectorised,
    }
