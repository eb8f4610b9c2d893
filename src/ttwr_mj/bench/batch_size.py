"""Cases per batch (``ttwr-mj bench --only batch-size``): the batched closed loop against the
open-loop replay of its torques at sizes from 8 to 512, and the memory a case takes."""

from __future__ import annotations

import gc
import os
from typing import Any

import numpy as np

from ttwr_mj.bench.batch import BatchTimer

#: The batch sizes measured.
SIZES = (8, 16, 32, 64, 128, 256, 512)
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
    ``batch_size_memory_mb_per_case``: the resident memory the batch added when built in the
    first round (its plants, models and data, the batch's), per case [MB];
    ``batch_size_default``: the smallest size whose closed-loop rate is within :data:`FLAT` of
    the fastest. The default is chosen by the closed loop's rate, not by the ratio: past the
    size at which a batch's data leave the cache raw stepping itself slows, and the ratio
    rises with no run getting faster (``docs/choices.md``, "Why 32 cases a batch").
    """
    sizes = SIZES[:4] if quick else SIZES
    t_end, rounds = (0.5, 1) if quick else (1.0, ROUNDS)
    memory: dict[str, float] = {}
    closed: dict[int, list[float]] = {n: [] for n in sizes}
    raw: dict[int, list[float]] = {n: [] for n in sizes}
    for r in range(rounds):
        for n in sizes:  # built anew each round: where its data land in memory varies
            gc.collect()
            before = _rss_bytes()
            timer = BatchTimer.cycloid(np.geomspace(0.7, 1.5, n).tolist(), t_end, nthread=1)
            if r == 0:
                memory[str(n)] = (_rss_bytes() - before) / n / 2**20
            seconds = timer.closed()  # sets timer.steps
            closed[n].append(timer.steps / seconds)
            raw[n].append(timer.steps / timer.raw())
            del timer
    rate = {str(n): float(np.median(r)) for n, r in closed.items()}
    best = max(rate.values())
    default = next(int(n) for n, r in rate.items() if r >= (1.0 - FLAT) * best)
    return {"batch_size_sizes": list(sizes), "batch_size_rounds": rounds,
            "batch_size_ratio": {str(n): float(np.median(np.divide(closed[n], raw[n])))
                                 for n in sizes},
            "batch_size_closed_steps_per_s": rate,
            "batch_size_raw_steps_per_s": {str(n): float(np.median(r)) for n, r in raw.items()},
            "batch_size_memory_mb_per_case": memory, "batch_size_default": default}
