"""The main job on every core (``ttwr-mj bench --only validate``): ``ttwr-mj validate`` on all
cores against the same runs made one by one (``--workers 1``), each a fresh command, and the
bound on the ratio that the two costs no second core shares set (:func:`speedup_bound`)."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from typing import Any

import numpy as np

from ttwr_mj.jobs.pool import LocalExecutor
from ttwr_mj.sim.config import PRESETS, preset
from ttwr_mj.sim.run import run_scenario
from ttwr_mj.studies.validation import default_engines

#: The command line of ``ttwr-mj``, in this Python.
_COMMAND = (sys.executable, "-c", "import sys; from ttwr_mj.cli import main; "
                                  "sys.exit(main(sys.argv[1:]))")


def _seconds(scenarios: list[str], workers: int) -> float:
    """Wall time [s] of one ``ttwr-mj validate`` of ``scenarios`` on ``workers`` processes,
    from its start (imports included, as a user waits for it) to its exit."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([*_COMMAND, "validate", "--scenario", *scenarios, "--out",
                        os.path.join(tmp, "out"), "--workers", str(workers)],
                       check=True, capture_output=True)
        return time.perf_counter() - start


def _start_s() -> float:
    """Wall time [s] of a fresh command that imports ``ttwr-mj validate`` and exits: what this
    process does before its first run, which no other core can take."""
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import ttwr_mj.cli.validate"], check=True,
                   capture_output=True)
    return time.perf_counter() - start


def worker_start_s() -> float:
    """The seconds a fresh worker of ``validate``'s pool spends before its first run is as
    fast as its next: its imports and its first run's one-off costs (0.5 s of the cycloid on
    MuJoCo, the first task ``validate`` gives it: the first call minus the second). Measure
    it in a fresh process: the fork server of a process holds what its first pool preloaded
    (:func:`ttwr_mj.jobs.pool.worker_context`)."""
    scenario = replace(preset("cycloid"), t_end=0.5)
    executor = LocalExecutor(1)
    try:
        calls = []
        for _ in range(2):
            start = time.perf_counter()
            executor.submit(run_scenario, scenario, "mujoco").result()
            calls.append(time.perf_counter() - start)
    finally:
        executor.close()
    return calls[0] - calls[1]


def _worker_start_s() -> float:
    """:func:`worker_start_s` in a fresh command."""
    out = subprocess.run([sys.executable, "-c", "from ttwr_mj.bench.validate import "
                          "worker_start_s; print(worker_start_s())"],
                         check=True, capture_output=True, text=True)
    return float(out.stdout.split()[-1])


def speedup_bound(one_by_one: float, start: float, worker_start: float, workers: int) -> float:
    """The most ``workers`` processes can speed up a command that takes ``one_by_one`` [s]
    alone, of which its first ``start`` seconds are this process's own (its imports), when
    each other worker spends ``worker_start`` seconds before it is as fast (its imports and
    first-run costs): the rest, ``one_by_one - start`` plus the started workers' starts,
    shared evenly by ``k`` processes, ``one_by_one / (start + (one_by_one - start + (k - 1)
    worker_start) / k)``, at the best ``k`` up to ``workers`` (a worker that would start after
    the work is done is not started). The tasks' grain (six runs and three figures' pairs)
    only lowers it."""
    return max(one_by_one / (start + (one_by_one - start + (k - 1) * worker_start) / k)
               for k in range(1, workers + 1))


def measure(quick: bool) -> dict[str, Any]:
    """``ttwr-mj validate`` as a user runs it (the three presets on the default engines,
    :func:`ttwr_mj.studies.validation.default_engines`; the circle alone with ``quick``):
    each time a fresh command, from its start to its exit (imports, the worker pool's start,
    figures and files included), on all cores (``validate_s``) and one by one
    (``--workers 1``, ``validate_one_by_one_s``), in interleaved rounds of alternating order
    (1 with ``quick``, else 4), medians; ``validate_speedup`` = one by one / all cores. In the
    same rounds, the two costs that bound it (:func:`speedup_bound`, ``validate_speedup_bound``
    on the pool's processes): the command's own start (``validate_start_s``) and a worker's
    (``validate_worker_start_s``)."""
    cores = os.cpu_count() or 1
    scenarios = ["circle"] if quick else list(PRESETS)
    runs = len(scenarios) * len(default_engines())
    rounds = 1 if quick else 4
    pooled, alone, starts, worker_starts = [], [], [], []
    for r in range(rounds):
        for workers in ((cores, 1) if r % 2 == 0 else (1, cores)):
            (pooled if workers == cores else alone).append(_seconds(scenarios, workers))
        starts.append(_start_s())
        worker_starts.append(_worker_start_s())
    seconds, one_by_one = float(np.median(pooled)), float(np.median(alone))
    start, worker_start = float(np.median(starts)), float(np.median(worker_starts))
    return {"validate_runs": runs, "validate_workers": cores, "validate_rounds": rounds,
            "validate_s": seconds, "validate_one_by_one_s": one_by_one,
            "validate_speedup": one_by_one / seconds, "validate_start_s": start,
            "validate_worker_start_s": worker_start,
            "validate_speedup_bound": speedup_bound(one_by_one, start, worker_start,
                                                    min(cores, runs))}
