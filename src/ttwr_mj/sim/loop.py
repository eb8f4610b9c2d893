"""The closed loop: one controller, any plant, one trajectory record; for one robot
(:func:`run_closed_loop`) and for N robots advanced together (:func:`run_batch_closed_loop`).

The two runners do the same thing in the same order, case by case: reset the controller for
the scenario, call it on the plant's observation (:class:`~ttwr_mj.core.contract.Observation`,
the controller contract of :mod:`ttwr_mj.core.contract`), record a sample every
``record_period`` (rounded to whole control periods) and at the last step, stop at ``t_end``
or at the goal (:func:`at_goal`: P within the path tolerance of the path's end, once it has
travelled the path's length; a robot that skidded off the path drives on until it gets
there or t_end), and stop a case whose plant fails, whose controller
returns a non-finite torque (``diverged``) or whose controller raises or returns anything but
two torques (``error``, a message naming the controller: never a traceback), with its status
and message, its state at the failure recorded when it is one of the run
(:meth:`~ttwr_mj.plants.base.Plant.recordable`: finite, and not the reference pose MuJoCo
resets to after a warning). In a batch a stopped case is frozen while the others go on.
Samples are kept raw (:meth:`~ttwr_mj.plants.base.Plant.sample`) and decoded into rows in
chunks, so recording costs little on the per-step path. Each row holds the commanded torques
``T_r``, ``T_l`` and the torques the drives applied (:data:`APPLIED_COLUMNS`, from the plant's
motor at the row's wheel spin rates; equal to the commanded ones with ideal actuators).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from ttwr_mj.core.contract import Observation, TorqueController, controller_name
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.motor import Envelope
from ttwr_mj.core.params import MotorParams
from ttwr_mj.core.regime import CRITERIA
from ttwr_mj.core.trajectory import APPLIED_COLUMNS, SPIN_COLUMNS, Status, Trajectory
from ttwr_mj.plants.base import BatchPlant, Plant
from ttwr_mj.sim.scenario import Scenario


def with_applied(data: dict[str, np.ndarray], motor: MotorParams | None) -> dict[str, np.ndarray]:
    """``data`` with the applied torques (:data:`APPLIED_COLUMNS`): the commanded T_r, T_l
    through the drives' envelope at the rows' wheel spins, or copies of them (ideal)."""
    torques = (data["T_r"], data["T_l"])
    if motor is None:
        applied = [t.copy() for t in torques]
    else:
        env = Envelope(motor)
        applied = [env.apply(t, data[c], np) for t, c in zip(torques, SPIN_COLUMNS,
                                                               strict=True)]
    return {**data, **dict(zip(APPLIED_COLUMNS, applied, strict=True))}


def _raised(controller: Any, t: float, exc: BaseException, where: str = "") -> str:
    return (f"t = {t:.4f} s: controller {controller_name(controller)} raised{where} "
            f"{type(exc).__name__}: {exc}")


def _malformed(controller: Any, t: float, result: Any) -> str:
    text = repr(result)
    text = text if len(text) <= 80 else text[:77] + "..."
    return (f"t = {t:.4f} s: controller {controller_name(controller)} returned {text}, not "
            "two torques (T_r, T_l) [N m]")


def _non_finite(controller: Any, t: float) -> str:
    return f"t = {t:.4f} s: controller {controller_name(controller)} returned non-finite torques"


def _reset(controller: Any, scenario: Scenario) -> str | None:
    """``controller.reset(scenario)``; the failure message if it raised, else None."""
    try:
        controller.reset(scenario)
    except Exception as exc:  # a user's controller: the run is flagged, never a traceback
        return _raised(controller, 0.0, exc, " in reset(scenario):")
    return None


def at_goal(path_end: np.ndarray, s: Any, x: Any, y: Any, s_end: float) -> Any:
    """Whether P has reached the goal: travelled at least the path's length ``s_end`` [m]
    and within the path tolerance (:data:`~ttwr_mj.core.regime.CRITERIA`) of the path's end
    point ``path_end`` (floats or arrays)."""
    return (s >= s_end) & (np.hypot(x - path_end[0], y - path_end[1])
                           <= CRITERIA.path_tolerance)


#: The torques recorded at a sample where the controller gave none (it raised).
NO_TORQUE = (math.nan, math.nan)


def run_closed_loop(
    plant: Plant, controller: TorqueController, scenario: Scenario, *,
    t_end: float | None = None, record_period: float | None = None,
    meta: dict[str, Any] | None = None, progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """Drive ``plant`` with ``controller`` along ``scenario``'s path until t_end [s] or the
    goal (:func:`at_goal`).

    The runner sets the plant's ``path`` to the scenario's (the observations carry it), calls
    ``controller.reset(scenario)``, then the controller on every observation. Samples are
    recorded every ``record_period`` [s] (rounded to whole control periods; default the
    scenario's) and at the last step; ``progress``, if given, is called with the simulated
    time [s] at each; ``t_end`` defaults to the scenario's duration. A plant
    failure (singularity, divergence) or a non-finite torque (``diverged``), or a controller
    that raises or returns anything but two torques (``error``), stops the run: the
    trajectory so far is returned with the status and a message naming the controller (the
    torques of the sample where the controller raised are NaN).
    """
    t_end = scenario.duration if t_end is None else t_end
    record_period = scenario.record_period if record_period is None else record_period
    s_end = scenario.path.length
    goal = scenario.path.position(s_end)
    n_record = max(1, round(record_period / plant.control_period))
    n_steps = math.ceil(t_end / plant.control_period - 1e-9)
    plant.path = scenario.path
    samples: list[Any] = []
    torques: list[tuple[float, float]] = []
    status, message = Status.OK, ""
    advance, sample, isfinite = plant.advance, plant.sample, math.isfinite  # the hot loop's
    obs = plant.measure()
    failed = _reset(controller, scenario)
    step = 0
    while failed is None:
        try:
            result = controller(obs)
        except Exception as exc:  # a user's controller: the run is flagged, never a traceback
            failed = _raised(controller, obs.t, exc)
            break
        try:
            torque_right, torque_left = result
            finite = isfinite(torque_right) and isfinite(torque_left)
        except (TypeError, ValueError):
            failed = _malformed(controller, obs.t, result)
            break
        done = step >= n_steps or (obs.s >= s_end and at_goal(goal, obs.s, obs.x, obs.y,
                                                             s_end))
        if step % n_record == 0 or done:
            samples.append(sample())
            torques.append((torque_right, torque_left))
            if progress is not None:
                progress(obs.t)
        if done:
            break
        if not finite:
            status, message = Status.DIVERGED, _non_finite(controller, obs.t)
            break
        step += 1
        measured = advance(torque_right, torque_left, step % n_record == 0)
        if measured is None:
            status, message = plant.failure()
            if plant.recordable():
                samples.append(sample())
                torques.append((torque_right, torque_left))
            break
        obs = measured
    if failed is not None:
        status, message = Status.ERROR, failed
        samples.append(sample())
        torques.append(NO_TORQUE)
    table = np.column_stack([plant.decode(samples), np.array(torques, dtype=float)])
    columns = [*plant.columns, "T_r", "T_l"]
    data = {name: table[:, i].copy() for i, name in enumerate(columns)}
    return Trajectory(data=with_applied(data, plant.motor), meta=dict(meta or {}),
                      status=status, message=message)


class _Recorder:
    """Per-case sample tables in one block (columns, cases, samples) that grows as samples
    come, up to ``limit`` samples a case, so that memory follows the simulated time, not the
    time limit.

    Samples are kept raw (:meth:`BatchPlant.sample`) and decoded ``chunk`` control periods at
    a time, so that the per-period cost of recording is one copy of the raw sample.
    """

    #: Samples per case of the first block (10 s at the 10 ms record period).
    FIRST = 1024

    def __init__(self, plant: BatchPlant, cases: int, limit: int, chunk: int = 64) -> None:
        self.plant = plant
        self.columns = [*plant.columns, "T_r", "T_l"]
        self.limit = limit
        self.store = np.empty((len(self.columns), cases, min(self.FIRST, limit)))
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
        added = masks.sum(axis=0)
        need = int((self.count + added).max())
        if need > self.store.shape[2]:  # double the block (amortised O(1) per sample)
            size = min(max(need, 2 * self.store.shape[2]), self.limit)
            grown = np.empty((*self.store.shape[:2], size))
            grown[:, :, :self.store.shape[2]] = self.store
            self.store = grown
        at = self.count + np.cumsum(masks, axis=0) - 1  # slot of each recorded sample
        period, case = np.nonzero(masks)
        self.store[:, case, at[period, case]] = table[period, case].T
        self.count += added

    def data(self, case: int) -> dict[str, np.ndarray]:
        self.flush()
        k = self.count[case]
        return {name: self.store[c, case, :k] for c, name in enumerate(self.columns)}


class _CaseByCase:
    """Torques of the N cases of a batch: one call of a vectorised controller on the
    observation of arrays, or one call per active case of its own scalar controller.

    ``__call__(obs, active)`` returns (T_r, T_l, failures): arrays (N,) and a dict of the
    cases whose controller raised or returned anything but two torques (shape (N,) each for
    a vectorised one), ``{case: message}``; their torques are NaN. A non-finite torque is
    left in the arrays (the runner flags it as ``diverged``).
    """

    def __init__(self, controller: TorqueController | Sequence[TorqueController],
                 n: int) -> None:
        self.n = n
        self.shape = (n,)
        if isinstance(controller, Sequence):
            if len(controller) != n:
                raise ParameterError(f"run_batch_closed_loop: {len(controller)} controllers "
                                     f"for {n} cases")
            self.cases: list[TorqueController] | None = list(controller)
        else:
            if not getattr(controller, "vectorised", False):
                raise ParameterError(
                    f"run_batch_closed_loop: controller {controller_name(controller)} is not "
                    "vectorised (no vectorised = True): give one instance per case")
            self.cases = None
        self.controller = controller

    def reset(self, scenarios: Sequence[Scenario]) -> dict[int, str]:
        """Reset each controller for its case's scenario (a vectorised one for the first);
        the failures, as from :meth:`__call__`."""
        if self.cases is None:
            failed = _reset(self.controller, scenarios[0])
            return {} if failed is None else dict.fromkeys(range(self.n), failed)
        out = {}
        for i, (ctrl, sc) in enumerate(zip(self.cases, scenarios, strict=True)):
            failed = _reset(ctrl, sc)
            if failed is not None:
                out[i] = failed
        return out

    def __call__(self, obs: Observation, active: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, dict[int, str]]:
        if self.cases is None:
            return self._vectorised(obs, active)
        right, left = np.zeros(self.n), np.zeros(self.n)
        failures = {}
        rows = list(zip(*(np.asarray(a).tolist() for a in obs[1:12]), strict=True))
        t, path = float(obs.t), obs.path
        for i in np.flatnonzero(active).tolist():
            ctrl = self.cases[i]
            try:
                result = ctrl(tuple.__new__(Observation, (t, *rows[i], path)))
            except Exception as exc:  # a user's controller: flagged, never a traceback
                failures[i] = _raised(ctrl, t, exc)
                continue
            try:
                right[i], left[i] = result
            except (TypeError, ValueError):
                failures[i] = _malformed(ctrl, t, result)
        for i in failures:
            right[i] = left[i] = math.nan
        return right, left, failures

    def _vectorised(self, obs: Observation, active: np.ndarray
                    ) -> tuple[np.ndarray, np.ndarray, dict[int, str]]:
        ctrl = self.controller
        try:
            result = ctrl(obs)
        except Exception as exc:
            failed = _raised(ctrl, obs.t, exc)
        else:
            try:
                right, left = result
            except (TypeError, ValueError):
                right = left = None
            if getattr(right, "shape", None) == self.shape \
                    and getattr(left, "shape", None) == self.shape:
                return right, left, {}
            failed = _malformed(ctrl, obs.t, result)
        nan = np.full(self.n, math.nan)
        return nan, nan.copy(), dict.fromkeys(np.flatnonzero(active).tolist(), failed)


def run_batch_closed_loop(
    plant: BatchPlant, controller: TorqueController | Sequence[TorqueController],
    scenarios: Sequence[Scenario], *, t_end: float | None = None,
    record_period: float | None = None, meta: Sequence[dict[str, Any]] | None = None,
) -> list[Trajectory]:
    """Drive the N cases of ``plant`` until each reaches t_end [s] or the goal
    (:func:`at_goal`) or fails; one trajectory per case.

    ``controller`` is a vectorised controller (``vectorised = True``: called once per control
    period on the observation of arrays, reset for ``scenarios[0]``) or a sequence of N
    controllers, one per case (each reset for its case's scenario and called on its case's
    scalar observation while the case runs). ``scenarios`` holds the scenario of each case;
    they share the path (the first's is the plant's), ``t_end`` (default the first's
    duration) and ``record_period`` (default the first's).

    Case by case this is :func:`run_closed_loop`: samples every
    ``record_period`` (rounded to whole control periods) and at the last step; a failure, a
    non-finite torque or a controller error stops the case with its status and message, its
    last finite sample recorded. A stopped case is frozen while the others go on; the loop
    ends when none is left. ``meta`` holds one metadata dict per case.
    """
    n = plant.size
    if meta is not None and len(meta) != n:
        raise ParameterError(f"run_batch_closed_loop: {len(meta)} meta dicts for {n} cases")
    if len(scenarios) != n:
        raise ParameterError(f"run_batch_closed_loop: {len(scenarios)} scenarios for {n} "
                             "cases")
    first = scenarios[0]
    t_end = first.duration if t_end is None else t_end
    record_period = first.record_period if record_period is None else record_period
    s_end = first.path.length
    goal = first.path.position(s_end)
    n_record = max(1, round(record_period / plant.control_period))
    n_steps = math.ceil(t_end / plant.control_period - 1e-9)
    command = _CaseByCase(controller, n)
    plant.path = first.path
    recorder = _Recorder(plant, n, n_steps // n_record + 3)
    status = [Status.OK] * n
    message = [""] * n
    active = np.ones(n, dtype=bool)
    step = 0

    def stop(failures: dict[int, str]) -> None:
        """Stop the cases whose controller failed (raised, or gave no torques) at the current
        state: their sample recorded with NaN torques, status ``error``."""
        if not failures:
            return
        stopped = np.zeros(n, dtype=bool)
        stopped[list(failures)] = True
        nan = np.full(n, math.nan)
        recorder.add(stopped & active, plant.sample(), nan, nan)
        for i, text in failures.items():
            status[i], message[i] = Status.ERROR, text
        active[stopped] = False

    with np.errstate(all="ignore"):  # frozen and failing cases are detected per case below
        obs = plant.measure()
        stop(command.reset(scenarios))
        running = bool(active.any())
        while running:
            torque_right, torque_left, failures = command(obs, active)
            if failures:
                stop(failures)
                if not active.any():
                    break
            s = obs.s
            if step >= n_steps:
                done = active.copy()
            elif s.max() >= s_end:  # some case may be at the goal (or frozen there)
                done = active & at_goal(goal, s, obs.x, obs.y, s_end)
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
                    message[i] = _non_finite(command.cases[i] if command.cases else controller,
                                             obs.t)
                active &= ~bad
                ending = True
            if ending and not active.any():
                break
            plant.advance(torque_right, torque_left, active,
                          record_next=(step + 1) % n_record == 0)
            newly = active & plant.failed()
            if newly.any():
                recorder.add(newly & plant.recordable(), plant.sample(), torque_right,
                             torque_left)
                for i in np.flatnonzero(newly):
                    status[i], message[i] = plant.failure(int(i))
                active &= ~newly
                if not active.any():
                    break
            obs = plant.measure()
            step += 1
    metas = meta or [{} for _ in range(n)]
    return [Trajectory(data=with_applied(recorder.data(i), plant.motor), meta=dict(metas[i]),
                       status=status[i], message=message[i]) for i in range(n)]
