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
#: A ratio within this fraction of the best one has stopped rising.
FLAT = 0.02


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
    sweep's worker runs it), 2 s simulated (0.5 s with ``quick``), timed closed loop
    (:meth:`BatchTimer.closed`: the paper's controller on arrays, recording every 10 ms) and
    as the open-loop replay of its torques (:meth:`BatchTimer.raw`).

    ``batch_size_ratio``: closed / raw by size; ``batch_size_memory_mb_per_case``: the
    resident memory the batch added when built (its plants, models and data, the batch's),
    per case [MB]; ``batch_size_default``: the smallest size whose ratio is within
    :data:`FLAT` of the best, where the ratio stops rising.
    """
    sizes = SIZES[:4] if quick else SIZES
    t_end = 0.5 if quick else 2.0
    ratio, memory = {}, {}
    for n in sizes:
        gc.collect()
        before = _rss_bytes()
        timer = BatchTimer.cycloid(np.geomspace(0.7, 1.5, n).tolist(), t_end, nthread=1)
        memory[str(n)] = (_rss_bytes() - before) / n / 2**20
        closed = timer.closed()
        ratio[str(n)] = timer.raw() / closed
        del timer
    best = max(ratio.values())
    default = next(int(n) for n, r in ratio.items() if r >= (1.0 - FLAT) * best)
    return {"batch_size_sizes": list(sizes), "batch_size_ratio": ratio,
            "batch_size_memory_mb_per_case": memory, "batch_size_default": default}
