"""The main job on every core (``ttwr-mj bench --only validate``): ``ttwr-mj validate`` on all
cores against the same runs made one by one (``--workers 1``), each a fresh command, and the
bound on the ratio that the two costs no second core shares set (:func:`speedup_bound`)."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from typing import Any

import numpy as np

from ttwr_mj.sim.config import PRESETS
from ttwr_mj.studies.validation import default_engines

#: The command line of ``ttwr-mj``, in this Python: its console script's call.
_COMMAND = (sys.executable, "-c", "import sys; from ttwr_mj.cli import console; "
                                  "sys.exit(console())")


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
    """Wall time [s] from the launch of a fresh process until it has imported ``ttwr-mj
    validate`` (its exit not counted: the process prints the wall clock, ``time.time()``,
    which every process of the machine shares, once its imports are done): what this
    process does before its first run, which no other core can take."""
    start = time.time()
    out = subprocess.run([sys.executable, "-c", "import ttwr_mj.cli.validate, time; "
                          "print(repr(time.time()))"], check=True, capture_output=True,
                         text=True)
    return float(out.stdout.split()[-1]) - start


#: A fresh process that starts as ``ttwr-mj validate`` does (the clock, then the workers'
#: fork server with the command's worker modules, then the command's imports), runs the
#: first task ``validate`` gives a worker (0.5 s of the cycloid on MuJoCo) twice on a pool
#: of one, and prints when a worker ran as fast as its next run: the end of the first run
#: from the start, minus the second run (:func:`_worker_ready_s`). It imports only what the
#: command imports, not the bench.
_READY = """
import time
start = time.perf_counter()
from ttwr_mj.cli import WORKER_MODULES
from ttwr_mj.jobs.pool import LocalExecutor, start_server
start_server(WORKER_MODULES["validate"])
import ttwr_mj.cli.validate
from dataclasses import replace
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_scenario
scenario = replace(preset("cycloid"), t_end=0.5)
executor = LocalExecutor(1, preload=WORKER_MODULES["validate"])
ends = []
for _ in range(2):
    executor.submit(run_scenario, scenario, "mujoco").result()
    ends.append(time.perf_counter())
executor.close()
print((ends[0] - start) - (ends[1] - ends[0]))
"""


def _worker_ready_s() -> float:
    """The seconds from the start of a fresh ``ttwr-mj validate`` until a worker of its pool
    runs as fast as its next run (its fork server's imports, beside the command's, and its
    first run's one-off costs), measured by :data:`_READY` in a fresh process (a process
    keeps the fork server its first pool started, :func:`ttwr_mj.jobs.pool.worker_context`;
    the interpreter's own start before the clock is not counted)."""
    out = subprocess.run([sys.executable, "-c", _READY], check=True, capture_output=True,
                         text=True)
    return float(out.stdout.split()[-1])


def speedup_bound(one_by_one: float, start: float, worker_ready: float, workers: int
                  ) -> float:
    """The most ``workers`` processes can speed up a command that takes ``one_by_one`` [s]
    alone, of which its first ``start`` seconds are this process's own (its imports), when
    each other worker is ready ``worker_ready`` seconds after the command started (its fork
    server's imports beside the command's, then its first run's one-off costs) and takes no
    work before the command's start is over: the work, ``one_by_one - start``, shared evenly
    by ``k`` processes, this one from ``start`` and the others from ``max(worker_ready,
    start)``, ends at ``(one_by_one + (k - 1) max(worker_ready, start)) / k``; the bound is
    ``one_by_one`` over that, at the best ``k`` up to ``workers`` (a worker that would be
    ready after the work is done is not started). The tasks' grain (six runs and six
    figures) only lowers it."""
    ready = max(worker_ready, start)
    return max(one_by_one / ((one_by_one + (k - 1) * ready) / k)
               for k in range(1, workers + 1))


def measure(quick: bool) -> dict[str, Any]:
    """``ttwr-mj validate`` as a user runs it (the three presets on the default engines,
    :func:`ttwr_mj.studies.validation.default_engines`; the circle alone with ``quick``):
    each time a fresh command, from its start to its exit (imports, the worker pool's start,
    figures and files included), on all cores (``validate_s``) and one by one
    (``--workers 1``, ``validate_one_by_one_s``), in interleaved rounds of alternating order
    (1 with ``quick``, else 4), medians; ``validate_speedup`` = one by one / all cores. In the
    same rounds, the two costs that bound it (:func:`speedup_bound`, ``validate_speedup_bound``
    on the pool's processes): the command's own start (``validate_start_s``) and when a worker
    is ready (``validate_worker_ready_s``)."""
    cores = os.cpu_count() or 1
    scenarios = ["circle"] if quick else list(PRESETS)
    runs = len(scenarios) * len(default_engines())
    rounds = 1 if quick else 4
    pooled, alone, starts, readies = [], [], [], []
    for r in range(rounds):
        for workers in ((cores, 1) if r % 2 == 0 else (1, cores)):
            (pooled if workers == cores else alone).append(_seconds(scenarios, workers))
        starts.append(_start_s())
        readies.append(_worker_ready_s())
    seconds, one_by_one = float(np.median(pooled)), float(np.median(alone))
    start, ready = float(np.median(starts)), float(np.median(readies))
    return {"validate_runs": runs, "validate_workers": cores, "validate_rounds": rounds,
            "validate_s": seconds, "validate_one_by_one_s": one_by_one,
            "validate_speedup": one_by_one / seconds, "validate_start_s": start,
            "validate_worker_ready_s": ready,
            "validate_speedup_bound": speedup_bound(one_by_one, start, ready,
                                                    min(cores, runs))}
