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
resets to after a warning). In a batch a stopped case is frozen while the others go on, or,
when the batch refills its slots, its slot takes the next queued case.
Samples are kept raw (:meth:`~ttwr_mj.plants.base.Plant.sample`) and decoded into rows in
chunks, so recording costs little on the per-step path. Each row holds the commanded torques
``T_r``, ``T_l`` and the torques the drives applied (:data:`APPLIED_COLUMNS`, from the plant's
motor at the row's wheel spin rates; equal to the commanded ones with ideal actuators).
"""

from __future__ import annotations

import functools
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
    """Each case's sample table (columns, samples), grown as its samples come, up to
    ``limit`` samples a case, so that memory follows the simulated time, not the time limit.

    Samples of the batch's slots are kept raw (:meth:`BatchPlant.sample`) and decoded
    ``chunk`` control periods at a time, so that the per-period cost of recording is one copy
    of the raw sample; each slot's rows go to the table of the case in it
    (:meth:`assign`, which decodes what is pending first: decoding reads the slot's case).
    """

    #: Samples of a case's first block (10 s at the 10 ms record period).
    FIRST = 1024

    def __init__(self, plant: BatchPlant, cases: int, limit: int, chunk: int = 64) -> None:
        self.plant = plant
        self.columns = [*plant.columns, "T_r", "T_l"]
        self.limit = limit
        self.tables: list[np.ndarray | None] = [None] * cases
        self.count = [0] * cases
        self.case_of = list(range(min(plant.size, cases)))  # the case in each slot
        self.chunk = chunk
        self._pending: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []

    def assign(self, slot: int, case: int) -> None:
        """Record slot ``slot``'s samples from now on as case ``case``'s."""
        self.flush()
        self.case_of[slot] = case

    def add(self, mask: np.ndarray, sample: np.ndarray, tr: np.ndarray,
            tl: np.ndarray) -> None:
        """Record ``sample`` (N, M) with torques (N,) for the slots where ``mask`` is true."""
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
        for slot in np.flatnonzero(masks.any(axis=0)).tolist():
            rows = table[masks[:, slot], slot].T  # (columns, samples)
            case = self.case_of[slot]
            have, store = self.count[case], self.tables[case]
            need = have + rows.shape[1]
            if store is None or need > store.shape[1]:  # double it (amortised O(1) a sample)
                size = min(max(need, self.FIRST, 2 * (0 if store is None else store.shape[1])),
                           self.limit)
                grown = np.empty((len(self.columns), size))
                if store is not None:
                    grown[:, :have] = store[:, :have]
                store = self.tables[case] = grown
            store[:, have:need] = rows
            self.count[case] = need

    def data(self, case: int) -> dict[str, np.ndarray]:
        self.flush()
        store, k = self.tables[case], self.count[case]
        if store is None:
            store = np.empty((len(self.columns), 0))
        return {name: store[c, :k] for c, name in enumerate(self.columns)}


class _CaseByCase:
    """Torques of the N slots of a batch: one call of a vectorised controller on the
    observation of arrays, or one call per active slot of the scalar controller of the case
    in it.

    ``__call__(obs, active, case_of)`` returns (T_r, T_l, failures): arrays (N,) and a dict of
    the slots whose controller raised or returned anything but two torques (shape (N,) each
    for a vectorised one), ``{slot: message}``; their torques are NaN. A non-finite torque is
    left in the arrays (the runner flags it as ``diverged``).
    """

    def __init__(self, controller: TorqueController | Sequence[TorqueController],
                 cases: int, slots: int) -> None:
        self.n = slots
        self.shape = (slots,)
        if isinstance(controller, Sequence):
            if len(controller) != cases:
                raise ParameterError(f"run_batch_closed_loop: {len(controller)} controllers "
                                     f"for {cases} cases")
            self.cases: list[TorqueController] | None = list(controller)
        else:
            if not getattr(controller, "vectorised", False):
                raise ParameterError(
                    f"run_batch_closed_loop: controller {controller_name(controller)} is not "
                    "vectorised (no vectorised = True): give one instance per case")
            self.cases = None
        self.controller = controller

    def of(self, case: int) -> Any:
        """The controller of case ``case`` (the vectorised one for every case)."""
        return self.controller if self.cases is None else self.cases[case]

    def reset(self, scenarios: Sequence[Scenario]) -> dict[int, str]:
        """Reset each controller for its case's scenario, case i in slot i (a vectorised one
        for the first); the failures, as from :meth:`__call__`."""
        if self.cases is None:
            failed = _reset(self.controller, scenarios[0])
            return {} if failed is None else dict.fromkeys(range(self.n), failed)
        out = {}
        for i, (ctrl, sc) in enumerate(zip(self.cases, scenarios, strict=True)):
            failed = _reset(ctrl, sc)
            if failed is not None:
                out[i] = failed
        return out

    def start(self, slot: int, case: int, scenario: Scenario) -> str | None:
        """Start case ``case`` in slot ``slot``: its own controller reset for its scenario,
        or the vectorised one restarted in the slot (``restart(slot, scenario)``); the
        failure message if it raised, else None."""
        if self.cases is not None:
            return _reset(self.cases[case], scenario)
        try:
            self.controller.restart(slot, scenario)
        except Exception as exc:  # a user's controller: the case is flagged, never a traceback
            return _raised(self.controller, 0.0, exc, f" in restart({slot}, scenario):")
        return None

    def __call__(self, obs: Observation, active: np.ndarray, case_of: Sequence[int]
                 ) -> tuple[np.ndarray, np.ndarray, dict[int, str]]:
        if self.cases is None:
            return self._vectorised(obs, active)
        right, left = np.zeros(self.n), np.zeros(self.n)
        failures = {}
        rows = list(zip(*(np.asarray(a).tolist() for a in obs[1:12]), strict=True))
        times = obs.t.tolist() if isinstance(obs.t, np.ndarray) else [float(obs.t)] * self.n
        path = obs.path
        for i in np.flatnonzero(active).tolist():
            ctrl, t = self.cases[case_of[i]], times[i]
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
            failed = functools.partial(_raised, ctrl, exc=exc)
        else:
            try:
                right, left = result
            except (TypeError, ValueError):
                right = left = None
            if getattr(right, "shape", None) == self.shape \
                    and getattr(left, "shape", None) == self.shape:
                return right, left, {}
            failed = functools.partial(_malformed, ctrl, result=result)
        nan = np.full(self.n, math.nan)
        times = obs.t.tolist() if isinstance(obs.t, np.ndarray) else [obs.t] * self.n
        return nan, nan.copy(), {i: failed(t=times[i]) for i in np.flatnonzero(active).tolist()}


def run_batch_closed_loop(
    plant: BatchPlant, controller: TorqueController | Sequence[TorqueController],
    scenarios: Sequence[Scenario], *, starts: Any = None, t_end: float | None = None,
    record_period: float | None = None, meta: Sequence[dict[str, Any]] | None = None,
) -> list[Trajectory]:
    """Drive the K cases of ``scenarios`` on the N slots of ``plant`` until each reaches
    t_end [s] or the goal (:func:`at_goal`) or fails; one trajectory per case.

    Without ``starts`` the plant holds the cases, case i in slot i (K = N), placed by the
    caller (:meth:`BatchPlant.reset`); they share the clock and the observation's ``t`` is
    a float. With ``starts`` (K, 4), each case's start (x, y, heading, phi), the runner
    refills the slots (slot refill): it loads case k into a free slot
    (:meth:`BatchPlant.load`) from ``starts[k]``, cases in order, so that a slot whose case
    has ended takes the next one (at the next recorded control period, so that every slot
    records at the same periods) and the batch never waits for its slowest case; each slot
    has its own clock and the observation's ``t`` is an array (N,). A case's run does not
    depend on its slot, its batch or when it was loaded (``tests/sim/test_batch_invariance.py``).

    ``controller`` is a vectorised controller (``vectorised = True``: called once per control
    period on the observation of arrays, reset for ``scenarios[0]``; to refill it must also
    have ``restart(slot, scenario)``, called as a case starts in a slot) or a sequence of K
    controllers, one per case (each reset for its case's scenario as it starts and called
    on its case's scalar observation while the case runs). The scenarios share the path
    (the first's is the plant's), ``t_end`` (default the first's duration) and
    ``record_period`` (default the first's).

    Case by case this is :func:`run_closed_loop`: samples every
    ``record_period`` (rounded to whole control periods) and at the last step; a failure, a
    non-finite torque or a controller error stops the case with its status and message, its
    last finite sample recorded. A stopped case is frozen while the others go on; the loop
    ends when none is left. ``meta`` holds one metadata dict per case.
    """
    n, slots = len(scenarios), plant.size
    if meta is not None and len(meta) != n:
        raise ParameterError(f"run_batch_closed_loop: {len(meta)} meta dicts for {n} cases")
    refill = starts is not None
    if refill:
        starts = np.asarray(starts, dtype=float)
        if starts.shape != (n, 4):
            raise ParameterError(f"run_batch_closed_loop: starts of shape {starts.shape} for "
                                 f"{n} cases: must be ({n}, 4)")
    elif n != slots:
        raise ParameterError(f"run_batch_closed_loop: {n} scenarios for {slots} cases")
    first = scenarios[0]
    t_end = first.duration if t_end is None else t_end
    record_period = first.record_period if record_period is None else record_period
    s_end = first.path.length
    goal = first.path.position(s_end)
    n_record = max(1, round(record_period / plant.control_period))
    n_steps = math.ceil(t_end / plant.control_period - 1e-9)
    command = _CaseByCase(controller, n, slots)
    if refill and command.cases is None and not callable(getattr(controller, "restart", None)):
        raise ParameterError(
            f"run_batch_closed_loop: controller {controller_name(controller)} has no "
            "restart(slot, scenario): it cannot run a batch that refills its slots")
    plant.path = first.path
    recorder = _Recorder(plant, n, n_steps // n_record + 3)
    case_of = recorder.case_of
    status = [Status.OK] * n
    message = [""] * n
    active = np.zeros(slots, dtype=bool)
    begun = np.zeros(slots, dtype=int)  # the control period at which each slot's case began
    waiting = iter(range(n if refill else 0))  # the cases not yet loaded, in order
    left = n if refill else 0  # how many
    step = 0
    earliest = 0  # the earliest of begun

    def stop(failures: dict[int, str]) -> None:
        """Stop the slots whose controller failed (raised, or gave no torques) at the current
        state: their sample recorded with NaN torques, their case's status ``error``."""
        if not failures:
            return
        stopped = np.zeros(slots, dtype=bool)
        stopped[list(failures)] = True
        nan = np.full(slots, math.nan)
        recorder.add(stopped & active, plant.sample(), nan, nan)
        for i, text in failures.items():
            status[case_of[i]], message[case_of[i]] = Status.ERROR, text
        active[stopped] = False

    def fill(broken: str | None) -> None:
        """Load the next cases into the free slots and start their controllers (a case
        whose controller fails to start stops at once and frees its slot again)."""
        nonlocal left, earliest
        for slot in np.flatnonzero(~active).tolist():
            while left:
                case = next(waiting)
                left -= 1
                recorder.assign(slot, case)
                plant.load(slot, case, *starts[case].tolist())
                begun[slot] = step
                active[slot] = True
                failed = broken or command.start(slot, case, scenarios[case])
                if failed is None:
                    break
                stop({slot: failed})
        earliest = int(begun.min())

    with np.errstate(all="ignore"):  # frozen and failing cases are detected per case below
        if refill:
            broken = _reset(controller, first) if command.cases is None else None
        else:
            active[:] = True
            stop(command.reset(scenarios))
        while True:
            if left and step % n_record == 0:
                fill(broken)
            if not active.any():
                if not left:
                    break
                step += n_record - step % n_record  # to the next refill
                continue
            obs = plant.measure()
            torque_right, torque_left, failures = command(obs, active, case_of)
            if failures:
                stop(failures)
                if not active.any():
                    step += 1
                    continue
            s = obs.s
            # no slot reaches its time limit before the earliest began plus n_steps
            over = active & (step - begun >= n_steps) if step - earliest >= n_steps else None
            if s.max() >= s_end:  # some case may be at the goal (or frozen there)
                done = active & at_goal(goal, s, obs.x, obs.y, s_end)
                if over is not None:
                    done |= over
            else:
                done = over
            ending = done is not None and bool(done.any())
            if step % n_record == 0:
                recorder.add(active, plant.sample(), torque_right, torque_left)
            elif ending:
                recorder.add(done, plant.sample(), torque_right, torque_left)
            if ending:
                active &= ~done
            if not math.isfinite((torque_right + torque_left).sum()):  # find the cases
                bad = active & ~(np.isfinite(torque_right) & np.isfinite(torque_left))
                times = np.broadcast_to(obs.t, (slots,))
                for i in np.flatnonzero(bad).tolist():
                    case = case_of[i]
                    status[case] = Status.DIVERGED
                    message[case] = _non_finite(command.of(case), times[i])
                active &= ~bad
            if active.any():
                plant.advance(torque_right, torque_left, active,
                              record_next=(step + 1) % n_record == 0)
                newly = active & plant.failed()
                if newly.any():
                    recorder.add(newly & plant.recordable(), plant.sample(), torque_right,
                                 torque_left)
                    for i in np.flatnonzero(newly).tolist():
                        status[case_of[i]], message[case_of[i]] = plant.failure(i)
                    active &= ~newly
            step += 1
    metas = meta or [{} for _ in range(n)]
    return [Trajectory(data=with_applied(recorder.data(i), plant.motor), meta=dict(metas[i]),
                       status=status[i], message=message[i]) for i in range(n)]
