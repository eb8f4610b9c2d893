"""Cases per batch (``ttwr-mj bench --only batch-size``): the batched closed loop against the
open-loop replay of its torques at sizes from 8 to 512 on one thread, at the sizes that
matter on every core as a sweep runs them (a batch a core), and the memory a case takes."""

from __future__ import annotations

import gc
import os
import subprocess
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from ttwr_mj.bench.batch import BatchTimer
from ttwr_mj.jobs.pool import worker_context

#: The batch sizes measured on one thread.
SIZES = (8, 16, 32, 64, 128, 256, 512)
#: The sizes measured on every core, one batch of each size a core (a sweep's workers).
CORE_SIZES = (32, 64, 128, 256)
#: Seconds a benchmark process waits for the others at a barrier before giving up.
_BARRIER_TIMEOUT_S = 600.0
#: A size within this fraction of the best closed-loop rate is as fast (the rounds' medians
#: still move by a few per cent from run to run on these machines).
FLAT = 0.03
#: Interleaved timing rounds (each size closed loop then replayed, size after size).
ROUNDS = 3


def _rss_bytes() -> float:
    """This process's resident memory [bytes] (``/proc/self/statm``; NaN where there is none)."""
    try:
        with open("/proc/self/statm") as f:
            return float(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except OSError:
        return float("nan")


def batch_memory_bytes(cases: int) -> float:
    """The resident memory [bytes] that building the benchmark's batch of ``cases`` cycloid
    cases (:meth:`BatchTimer.cycloid`) adds to this process, after a batch of one case built
    first and kept (the one-off costs of a process's first batch: its caches, the presets
    read). Meant for a fresh process (:func:`_memory_mb_per_case`): in one that freed a batch
    before, the new batch reuses the freed memory and adds less than it holds."""
    warm = BatchTimer.cycloid([1.0], 1.0, nthread=1)
    before = _rss_bytes()
    timer = BatchTimer.cycloid(np.geomspace(0.7, 1.5, cases).tolist(), 1.0, nthread=1)
    added = _rss_bytes() - before
    del timer, warm
    return added


def _memory_mb_per_case(cases: int) -> float:
    """:func:`batch_memory_bytes` of ``cases`` in a fresh process, per case [MB]."""
    out = subprocess.run([sys.executable, "-c", "from ttwr_mj.bench.batch_size import "
                          f"batch_memory_bytes; print(repr(batch_memory_bytes({cases})))"],
                         check=True, capture_output=True, text=True)
    return float(out.stdout.split()[-1]) / cases / 2**20


def measure(quick: bool) -> dict[str, Any]:
    """For each size of :data:`SIZES` (up to 64 with ``quick``): that many cycloid cases with
    frictions log-spaced from 0.7 to 1.5 (all slip-free) as one batch on one thread (as a
    sweep's worker runs it), 1 s simulated (0.5 s with ``quick``), timed closed loop
    (:meth:`BatchTimer.closed`: the paper's controller on arrays, recording every 10 ms) and
    as the open-loop replay of its torques (:meth:`BatchTimer.raw`), in :data:`ROUNDS`
    interleaved rounds (1 with ``quick``), each batch built anew each round; each figure the
    median over the rounds. (Batches built once and timed round after round gave one size
    raw rates a factor 1.8 apart in two processes, 40k and 72k steps/s at 64 cases, which no
    code path explains; where the batch's data land in memory is the likely cause, and a
    batch built anew each round averages over it.)

    ``batch_size_ratio``: closed / raw by size; ``batch_size_closed_steps_per_s`` and
    ``batch_size_raw_steps_per_s``: the physics steps a second of each;
    ``batch_size_memory_mb_per_case``: the resident memory a batch of each size adds, per
    case [MB] (its plants, models and data, the batch's), each built in a fresh process
    (:func:`batch_memory_bytes`: here, each batch would reuse the memory the one before it
    freed; ``results/versions/bench-whole-a33de58.json``, measured so, holds -0.08 MB a
    case at 32 cases and 0.09 at 64);
    ``batch_size_default``: the smallest size whose closed-loop rate is within :data:`FLAT` of
    the fastest. The default is chosen by the closed loop's rate, not by the ratio: past the
    size at which a batch's data leave the cache raw stepping itself slows, and the ratio
    rises with no run getting faster (``docs/choices.md``, "Why 64 cases a batch").

    Then the same on every core, as a sweep runs its batches (:func:`on_every_core`): the
    ``batch_size_cores_*`` figures, and ``batch_size_cores_default``, the engine's default.
    """
    sizes = SIZES[:4] if quick else SIZES
    t_end, rounds = (0.5, 1) if quick else (1.0, ROUNDS)
    memory = {str(n): _memory_mb_per_case(n) for n in sizes}
    closed: dict[int, list[float]] = {n: [] for n in sizes}
    raw: dict[int, list[float]] = {n: [] for n in sizes}
    for _ in range(rounds):
        for n in sizes:  # built anew each round: where its data land in memory varies
            gc.collect()
            timer = BatchTimer.cycloid(np.geomspace(0.7, 1.5, n).tolist(), t_end, nthread=1)
            seconds = timer.closed()  # sets timer.steps
            closed[n].append(timer.steps / seconds)
            raw[n].append(timer.steps / timer.raw())
            del timer
    rate = {str(n): float(np.median(r)) for n, r in closed.items()}
    out = {"batch_size_sizes": list(sizes), "batch_size_rounds": rounds,
           "batch_size_ratio": {str(n): float(np.median(np.divide(closed[n], raw[n])))
                                for n in sizes},
           "batch_size_closed_steps_per_s": rate,
           "batch_size_raw_steps_per_s": {str(n): float(np.median(r)) for n, r in raw.items()},
           "batch_size_memory_mb_per_case": memory, "batch_size_default": _smallest_fast(rate)}
    return {**out, **on_every_core(CORE_SIZES[:2] if quick else CORE_SIZES, t_end, rounds)}


def _smallest_fast(rate: dict[str, float]) -> int:
    """The smallest size (the keys, in increasing order) whose rate is within :data:`FLAT`
    of the fastest."""
    best = max(rate.values())
    return next(int(n) for n, r in rate.items() if r >= (1.0 - FLAT) * best)


def _core_worker(frictions: dict[int, list[float]], t_end: float, rounds: int, barrier: Any,
                 results: Any) -> None:
    """A worker process of :func:`on_every_core`: each round, each size's batch of its
    ``frictions`` built anew, then timed closed loop and replayed open loop, each in step
    with the other workers (a barrier before each)."""
    times = []
    for _ in range(rounds):
        for n, values in frictions.items():
            gc.collect()
            timer = BatchTimer.cycloid(values, t_end, nthread=1)
            barrier.wait()
            closed = timer.closed()
            barrier.wait()
            times.append((n, closed, timer.raw(), timer.steps))
            del timer
    results.put(times)


def on_every_core(sizes: Sequence[int], t_end: float, rounds: int) -> dict[str, Any]:
    """Batch sizes as a sweep runs them: one worker process a core, each one batch of
    ``n`` cycloid cases (frictions log-spaced from 0.7 to 1.5 over all of them) on one thread,
    for each ``n`` of ``sizes``; timed closed loop and replayed open loop together on every
    core, in ``rounds`` interleaved rounds, each batch built anew.

    By size, the physics steps a second summed over the workers (each round's wall time the
    slowest worker's), the medians over the rounds: ``batch_size_cores_closed_steps_per_s``,
    ``batch_size_cores_raw_steps_per_s``; ``batch_size_cores_ratio``, the median of the
    rounds' raw / closed; ``batch_size_cores_default``, the smallest size whose closed-loop
    rate is within :data:`FLAT` of the fastest: MuJoCo's ``batch_size``
    (:data:`ttwr_mj.sim.engines.MUJOCO`, ``docs/choices.md``).
    """
    cores = os.cpu_count() or 1
    shards = {n: np.geomspace(0.7, 1.5, cores * n).tolist() for n in sizes}
    context = worker_context([__name__])
    barrier = context.Barrier(cores, timeout=_BARRIER_TIMEOUT_S)
    results = context.Queue()
    workers = [context.Process(target=_core_worker, args=(
        {n: values[w::cores] for n, values in shards.items()}, t_end, rounds, barrier, results))
        for w in range(cores)]
    for worker in workers:
        worker.start()
    try:
        logs = [results.get(timeout=_BARRIER_TIMEOUT_S) for _ in workers]
    finally:
        barrier.abort()
        for worker in workers:
            worker.join(timeout=_BARRIER_TIMEOUT_S)
    closed: dict[int, list[float]] = {n: [] for n in sizes}
    raw: dict[int, list[float]] = {n: [] for n in sizes}
    ratio: dict[int, list[float]] = {n: [] for n in sizes}
    for k, (n, *_) in enumerate(logs[0]):  # the same (round, size) order in every worker
        closed_s = max(log[k][1] for log in logs)
        raw_s = max(log[k][2] for log in logs)
        steps = sum(log[k][3] for log in logs)
        closed[n].append(steps / closed_s)
        raw[n].append(steps / raw_s)
        ratio[n].append(raw_s / closed_s)
    rate = {str(n): float(np.median(closed[n])) for n in sizes}
    return {"batch_size_cores": cores, "batch_size_cores_sizes": list(sizes),
            "batch_size_cores_closed_steps_per_s": rate,
            "batch_size_cores_raw_steps_per_s": {str(n): float(np.median(raw[n]))
                                                 for n in sizes},
            "batch_size_cores_ratio": {str(n): float(np.median(ratio[n])) for n in sizes},
            "batch_size_cores_default": _smallest_fast(rate)}
