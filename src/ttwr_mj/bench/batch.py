"""Batched MuJoCo stepping (``ttwr-mj bench --only batch``): the sweep's batched closed loop
against the open-loop replay of its torques, and friction-sweep throughput. :class:`BatchTimer`
times one batch both ways (the Monte Carlo benchmark's too)."""

from __future__ import annotations

import heapq
import math
import os
import tempfile
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import mujoco
import numpy as np

from ttwr_mj.core.contract import Observation
from ttwr_mj.core.params import RobotParams
from ttwr_mj.jobs.cases import Sweep, SweepResult
from ttwr_mj.jobs.pool import worker_context
from ttwr_mj.jobs.sweep import run_sweep
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.batch import BatchMujocoPlant
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.loop import run_batch_closed_loop
from ttwr_mj.sim.run import batch_controller
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.friction.cases import FRICTION_SWEEP, friction_configs


class _TorqueLog:
    """A vectorised controller that also keeps every torque it returns (for an open-loop
    replay)."""

    vectorised = True

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.torques: list[tuple[np.ndarray, np.ndarray]] = []

    def reset(self, scenario: Scenario) -> None:
        self.controller.reset(scenario)
        self.torques = []

    def __call__(self, obs: Observation) -> tuple[Any, Any]:
        right, left = self.controller(obs)
        self.torques.append((right, left))  # new arrays each call: no copy needed
        return right, left


class _Replay:
    """A vectorised controller that returns the torques a :class:`_TorqueLog` kept, in order:
    the closed loop's runner and plant without the controller's work."""

    vectorised = True

    def __init__(self, torques: Sequence[tuple[np.ndarray, np.ndarray]]) -> None:
        self.torques = torques
        self.calls = 0

    def reset(self, scenario: Scenario) -> None:
        self.calls = 0

    def __call__(self, obs: Observation) -> tuple[np.ndarray, np.ndarray]:
        self.calls += 1
        return self.torques[self.calls - 1]


class BatchTimer:
    """One batch of the benchmark: the MuJoCo ``scenarios`` (one per simulation, differing in
    robot, friction and tractor COM; with the drives of the first, as
    :func:`ttwr_mj.sim.run.run_batch` has them), timed in closed loop with the paper's
    controller (of each case's robot, or of ``controller_robot`` for every case) and as an
    open-loop replay of the closed loop's torques (the same physics). ``offsets`` (N, 4)
    shift each case's start as :func:`ttwr_mj.sim.run.run_batch` does (an ensemble's
    members); default none."""

    def __init__(self, scenarios: Sequence[Scenario], nthread: int,
                 controller_robot: RobotParams | None = None, offsets: Any = None) -> None:
        self.scenario = sc = scenarios[0]
        self.start = np.array([[*sc.path.start_pose(), s.phi0] for s in scenarios])
        if offsets is not None:
            self.start = self.start + np.asarray(offsets, dtype=float)
        robots = [s.robot for s in scenarios]
        self.plant = BatchMujocoPlant(robots, [s.mujoco for s in scenarios], nthread=nthread,
                                      motor=sc.drive, grounds=[s.ground for s in scenarios])
        self.scenarios = list(scenarios)
        self.controller = _TorqueLog(batch_controller(sc, robots, controller_robot))
        self.periods = np.zeros(len(scenarios), dtype=int)  # control periods each case ran
        self.steps = 0  # physics steps of one closed loop, summed over the simulations
        self.physics_s = 0.0  # wall time of the last closed loop's Batch.step calls [s]
        self.calls = 0  # and their number (the control periods of the batch)

    @classmethod
    def cycloid(cls, frictions: Sequence[float], t_end: float, nthread: int) -> BatchTimer:
        """The cycloid preset at each of ``frictions``, run for ``t_end`` [s]."""
        sc = replace(preset("cycloid"), t_end=t_end)
        return cls([replace(sc, ground=replace(sc.ground, friction=float(f)))
                    for f in frictions], nthread)

    def closed(self) -> float:
        """Wall time [s] of the closed loop (the sweep's runner, recording every 10 ms); the
        part of it spent in ``Batch.step`` (the physics, with the forward passes of the
        recorded periods) in :attr:`physics_s`, over :attr:`calls` calls."""
        sc, plant = self.scenario, self.plant
        plant.reset(*self.start.T)
        step = plant.batch.step
        self.physics_s, self.calls = 0.0, 0

        def timed(*args: Any, **kwargs: Any) -> None:
            begin = time.perf_counter()
            try:
                step(*args, **kwargs)
            finally:
                self.physics_s += time.perf_counter() - begin
                self.calls += 1

        plant.batch.step = timed  # an attribute of this batch only, removed below
        try:
            start = time.perf_counter()
            run_batch_closed_loop(plant, self.controller, self.scenarios)
            seconds = time.perf_counter() - start
        finally:
            del plant.batch.step
        # a case stopped by a failure ran fewer periods; its clock says how many
        self.periods = np.rint(plant.batch.bind("time") / sc.control_period).astype(int)
        self.steps = int(self.periods.sum()) * sc.mujoco.control_substeps
        return seconds

    def replayed(self) -> float:
        """Wall time [s] of the last closed loop run again by the same runner, recording as
        it did, with its torques replayed instead of the controller's call: what the runner
        and the plant cost beside the physics, without the controller."""
        plant = self.plant
        plant.reset(*self.start.T)
        replay = _Replay(self.controller.torques)
        start = time.perf_counter()
        run_batch_closed_loop(plant, replay, self.scenarios)
        seconds = time.perf_counter() - start
        if replay.calls != len(self.controller.torques):
            raise RuntimeError(f"benchmark: the replay took {replay.calls} control periods, "
                               f"the closed loop {len(self.controller.torques)}")
        return seconds

    def raw(self, slots: int | None = None) -> float:
        """Wall time [s] of the last closed loop's torques replayed open loop, each case for
        the periods it ran: ``Batch.step`` alone, no Python controller, no recording; the
        torques clipped to the drives' limit as the plant clips them. With ``slots`` at most
        that many cases step at once, each case starting as soon as a slot frees, in order
        (the slot refill of the sweeps, without its wait for a recorded period): the
        ceiling of a sweep that steps ``slots`` cases at once over all its workers."""
        plant, nsub = self.plant, self.scenario.mujoco.control_substeps
        lim = math.inf if plant.motor is None else plant.motor.torque_limit
        plant.reset(*self.start.T)
        ctrl = plant.batch.bind("ctrl")
        act_r, act_l = plant.plants[0].index.actuators(names.MOTORS)
        stage = int(mujoco.mjtStage.mjSTAGE_VEL)
        periods = self.periods
        begin = _schedule(periods, len(periods) if slots is None else slots)
        end = begin + periods
        right, left = (np.clip(np.array(t), -lim, lim) for t in zip(*self.controller.torques,
                                                                    strict=True))
        cases = np.arange(len(periods))
        start = time.perf_counter()
        for k in range(int(end.max())):
            live = (begin <= k) & (k < end)
            ids = None if live.all() else np.flatnonzero(live)
            rows = slice(None) if ids is None else ids
            local = k - begin[rows]
            ctrl[rows, act_r] = right[local, cases[rows]]
            ctrl[rows, act_l] = left[local, cases[rows]]
            plant.batch.step(ids, nstep=nsub, stage=stage)
        return time.perf_counter() - start


def _schedule(periods: np.ndarray, slots: int) -> np.ndarray:
    """The control period at which each case starts when ``slots`` step at once: the first
    ``slots`` at 0, each next one (in order) when the earliest running one ends."""
    ends = [0] * min(slots, len(periods))
    begin = np.zeros(len(periods), dtype=int)
    for i, n in enumerate(periods.tolist()):
        begin[i] = heapq.heappop(ends)
        heapq.heappush(ends, begin[i] + n)
    return begin


#: Interleaved repeats of the small friction sweep on one worker and on every core.
SWEEP_REPEATS = 3
#: Seconds a benchmark process waits for the others at a barrier before giving up.
_BARRIER_TIMEOUT_S = 600.0


#: Rounds of a sweep benchmark against raw stepping of its cases (1 with ``quick``).
SWEEP_ROUNDS = 3


def sweep_against_raw(name: str, sweep: Sweep, configs: Sequence[dict[str, Any]],
                      timer: BatchTimer, workers: int, rounds: int
                      ) -> tuple[dict[str, Any], SweepResult]:
    """A sweep of ``configs`` through the crash-safe runner on ``workers`` processes, timed
    from the start of the worker pool to the last case file, paired in each of ``rounds``
    rounds with :meth:`BatchTimer.raw` of its cases on ``workers`` x ``sweep.batch_size``
    slots (the ceiling; ``timer.closed()`` must have recorded their torques), and the
    records of the first sweep. The figures, named ``<name>_*``: ``cases_per_min`` and
    ``raw_cases_per_min`` (the median seconds over the rounds), ``raw_steps_per_s``,
    ``ratio_rounds`` (raw / sweep in each round: paired, the machine's drift within a round
    cancels), their median ``ratio``, and ``rounds``."""
    sweep_s, raw_s, first = [], [], None
    for _ in range(rounds):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            result = run_sweep(sweep, configs, tmp, workers=workers, progress=False)
            sweep_s.append(time.perf_counter() - start)
        first = first or result
        raw_s.append(timer.raw(slots=workers * sweep.batch_size))
    ratios = np.divide(raw_s, sweep_s)
    cases, raw = len(configs), float(np.median(raw_s))
    return ({f"{name}_cases_per_min": 60.0 * cases / float(np.median(sweep_s)),
             f"{name}_raw_cases_per_min": 60.0 * cases / raw,
             f"{name}_raw_steps_per_s": timer.steps / raw,
             f"{name}_ratio": float(np.median(ratios)),
             f"{name}_ratio_rounds": ratios.tolist(), f"{name}_rounds": rounds}, first)


def _bench_worker(frictions: list[float], t_end: float, rounds: int, barrier: Any,
                  results: Any) -> None:
    """A worker process of :func:`measure`: its shard as one batch on one thread, timed
    closed loop, closed loop with its torques replayed, then open loop, in step with the
    other workers (four barriers a round: the fourth lets the parent time its own batch
    while the workers wait)."""
    timer = BatchTimer.cycloid(frictions, t_end, nthread=1)
    times = []
    for _ in range(rounds):
        barrier.wait()
        closed = timer.closed()
        barrier.wait()
        replayed = timer.replayed()
        barrier.wait()
        raw = timer.raw()
        barrier.wait()
        times.append((closed, raw, timer.steps, replayed, timer.physics_s, timer.calls))
    results.put(times)


def measure(quick: bool) -> dict[str, Any]:
    """Batched MuJoCo stepping: a closed-loop sweep against its open-loop ceiling, and
    friction-sweep throughput.

    The cases: ``cores`` x ``FRICTION_SWEEP.batch_size`` cycloid cases at speed scale 1 with
    frictions log-spaced from 0.7 to 1.5 (all slip-free), 1 s of the path each so that all
    stop together; setup (compiling, settling, the controller's preview) is not timed.

    - ``batch_closed_loop_steps_per_s``: the closed loop as a sweep runs it: one worker
      process per core, each a batch of ``batch_size`` cases on one thread, driven by the
      paper's controller on arrays through :func:`ttwr_mj.sim.loop.run_batch_closed_loop`,
      recording every 10 ms (with the contact columns and their ``mj_forward``).
    - ``batch_raw_steps_per_s``, the ceiling: the same motion stepped open loop with the
      torques the closed loop applied (``Batch.step`` only), the faster of the same worker
      processes (``batch_raw_processes_steps_per_s``) and one batch of all the cases on
      ``cores`` native threads (``batch_raw_threads_steps_per_s``).
    - ``batch_ratio``: raw / closed wall time of each round (the faster ceiling of the
      round), the median over the rounds, each round's in ``batch_ratio_rounds``: paired
      within a round, so that the machine's drift between rounds cancels.
    - ``batch_replayed_loop_steps_per_s``: the workers' closed loop run again by the same
      runner with its torques replayed instead of the controller's call
      (:meth:`BatchTimer.replayed`), and ``batch_controller_share``, the controller's share of
      the wall time that separates the closed loop from the ceiling, (closed - replayed) /
      (closed - raw) in each round, the median (``batch_controller_share_rounds``); the rest
      is the runner's and the plant's (state update, checks, recording).
    - ``batch_closed_loop_threads_steps_per_s``: for comparison, the closed loop of the one
      batch on ``cores`` threads (:meth:`BatchTimer.closed` with ``nthread = cores``).
    - Where the closed loop's wall time goes, in the workers' batches: the time spent in its
      own ``Batch.step`` calls (:attr:`BatchTimer.physics_s`: the physics, with the forward
      pass of each recorded period; ``batch_physics_us_per_period`` a control period),
      and the rest, ``batch_python_us_per_period``, the Python of a control period
      (controller, state update, runner, recording), each the median over the rounds of
      the slowest worker's. ``batch_physics_ratio`` = raw / the
      closed loop's own physics, paired within each round and the median: the ratio a
      closed loop whose Python cost nothing would reach (below 1 by the recorded periods'
      forward passes and what the Python evicts from the caches).

    Physics steps per second are summed over the simulations; each configuration is timed in
    ``rounds`` interleaved rounds and its median taken. Then a small friction sweep (circle,
    4 frictions x 4 speed scales, 2 with ``quick``: one call of 4 cases per speed scale; a
    case is a MuJoCo run and its analytic twin, setup included) with 1 worker process and
    with one per core, :data:`SWEEP_REPEATS` times interleaved (once with ``quick``):
    ``sweep_cases_per_min_*``, the medians, and ``sweep_speedup``, the median of the
    repeats' ratios (all cores / one worker). The start of the worker pool is part of what
    it measures, as in any sweep.
    """
    cores = os.cpu_count() or 1
    size, t_end, rounds = (4, 1.0, 1) if quick else (FRICTION_SWEEP.batch_size, 1.0, 5)
    frictions = np.geomspace(0.7, 1.5, cores * size).tolist()
    context = worker_context([__name__])  # the sweep's, so its fork server serves both
    barrier = context.Barrier(cores + 1, timeout=_BARRIER_TIMEOUT_S)
    results = context.Queue()
    workers = [context.Process(target=_bench_worker,
                               args=(frictions[w::cores], t_end, rounds, barrier, results))
               for w in range(cores)]
    for worker in workers:
        worker.start()
    try:
        whole = BatchTimer.cycloid(frictions, t_end, nthread=cores)
        one: list[tuple[float, float]] = []
        for _ in range(rounds):
            for _ in range(4):  # the workers' closed loop, replay, open loop, this batch
                barrier.wait()
            one.append((whole.closed(), whole.raw()))
        shards = [results.get(timeout=_BARRIER_TIMEOUT_S) for _ in workers]
    finally:
        barrier.abort()
        for worker in workers:
            worker.join(timeout=_BARRIER_TIMEOUT_S)
    steps = sum(shard[0][2] for shard in shards)
    if steps != whole.steps:
        raise RuntimeError(f"benchmark: the workers stepped {steps} times, the one batch "
                           f"{whole.steps}")
    del whole  # its batch's threads, before the sweeps below use the cores

    def rate(times: np.ndarray | Sequence[float]) -> float:
        return steps / float(np.median(times))

    # each round's wall times: the slowest worker's, and the faster ceiling
    closed_s = np.array([max(shard[r][0] for shard in shards) for r in range(rounds)])
    replayed_s = np.array([max(shard[r][3] for shard in shards) for r in range(rounds)])
    raw_processes_s = np.array([max(shard[r][1] for shard in shards) for r in range(rounds)])
    raw_threads_s = np.array([c[1] for c in one])
    raw_s = np.minimum(raw_processes_s, raw_threads_s)
    ratios = raw_s / closed_s  # paired within each round: the machine's drift cancels
    shares = (closed_s - replayed_s) / (closed_s - raw_s)
    # each round's slowest worker (the one that sets closed_s): its physics and its Python
    slowest = [max((shard[r] for shard in shards), key=lambda times: times[0])
               for r in range(rounds)]
    physics_s = np.array([times[4] for times in slowest])
    python_us = [1e6 * (times[0] - times[4]) / times[5] for times in slowest]
    physics_us = [1e6 * times[4] / times[5] for times in slowest]
    out: dict[str, Any] = {
        "batch_sims": cores * size, "batch_workers": cores, "batch_size": size,
        "batch_rounds": rounds, "batch_raw_steps_per_s": rate(raw_s),
        "batch_raw_processes_steps_per_s": rate(raw_processes_s),
        "batch_raw_threads_steps_per_s": rate(raw_threads_s),
        "batch_closed_loop_steps_per_s": rate(closed_s),
        "batch_ratio": float(np.median(ratios)), "batch_ratio_rounds": ratios.tolist(),
        "batch_replayed_loop_steps_per_s": rate(replayed_s),
        "batch_controller_share": float(np.median(shares)),
        "batch_controller_share_rounds": shares.tolist(),
        "batch_closed_loop_threads_steps_per_s": rate([c[0] for c in one]),
        "batch_python_us_per_period": float(np.median(python_us)),
        "batch_physics_us_per_period": float(np.median(physics_us)),
        "batch_physics_ratio": float(np.median(raw_s / physics_s)),
    }
    configs = friction_configs(["circle"], [1.0, 0.3, 0.1, 0.03],
                               [1.0, 2.0] if quick else [0.5, 1.0, 2.0, 3.0],
                               t_end=4.0 if quick else 20.0)
    rates: dict[str, list[float]] = {"1_worker": [], "all_cores": []}
    for _ in range(1 if quick else SWEEP_REPEATS):  # interleaved: one worker, then all cores
        for label, n in (("1_worker", 1), ("all_cores", cores)):
            with tempfile.TemporaryDirectory() as tmp:
                start = time.perf_counter()
                run_sweep(FRICTION_SWEEP, configs, tmp, workers=n, progress=False)
                rates[label].append(60.0 * len(configs) / (time.perf_counter() - start))
    for label, values in rates.items():
        out[f"sweep_cases_per_min_{label}"] = float(np.median(values))
    out["sweep_speedup"] = float(np.median(np.divide(rates["all_cores"], rates["1_worker"])))
    out["sweep_cases"], out["sweep_repeats"] = len(configs), len(rates["1_worker"])
    return out
