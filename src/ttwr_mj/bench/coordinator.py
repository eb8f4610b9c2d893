"""The sweep runner's own cost per case (``ttwr-mj bench --only coordinator``), and the number
of workers past which it, not the workers, sets a sweep's pace.

One process coordinates a sweep (:func:`ttwr_mj.jobs.sweep.run_sweep`): it keys the cases,
submits their calls, writes every case file as its call returns (temporary file, fsync,
rename) and reads them all back. The workers run the cases meanwhile. With W workers and a
case costing ``c`` seconds of a worker, the workers finish W / c cases a second, and the
coordinator at most 1 / k, k its cost per case; so a sweep scales with its workers until
W = c / k and is bound by its coordinator beyond, whatever the cores (a local pool; on Dask
the scheduler adds its cost per task, which this does not measure). k and c are measured
here; W = c / k is the extrapolation to machines with more cores than this one.
"""

from __future__ import annotations

import statistics
import tempfile
import time
from collections.abc import Mapping
from typing import Any

from ttwr_mj.core.trajectory import Status
from ttwr_mj.jobs.cases import Outcome, Sweep
from ttwr_mj.jobs.sweep import run_sweep
from ttwr_mj.studies.mismatch.cases import MISMATCH_SWEEP, plan_monte_carlo

#: Interleaved repeats of each timing (medians reported).
ROUNDS = 3


def no_work(configs: list[dict[str, Any]]) -> list[Outcome]:
    """A case function that does nothing: one ``ok`` outcome a case, with one metric."""
    return [Outcome(Status.OK, {"x": c["x"]}) for c in configs]


def one_group(config: Mapping[str, Any]) -> int:
    """Every case in one group: calls of up to ``queue x batch_size`` cases, as a sweep's."""
    return 0


#: Calls of the Monte Carlo's size (``queue x batch_size`` cases), or one call a case.
GROUPED = Sweep(name="coordinator", run=no_work, group=one_group,
                batch_size=MISMATCH_SWEEP.batch_size, queue=MISMATCH_SWEEP.queue)
ALONE = Sweep(name="coordinator", run=no_work)


def _seconds(sweep: Sweep, cases: int) -> float:
    configs = [{"x": x} for x in range(cases)]
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_sweep(sweep, configs, tmp, workers=1, progress=False)
        return time.perf_counter() - start


def measure(quick: bool) -> dict[str, Any]:
    """The coordinator's cost per case, a Monte Carlo case's cost on one worker, and their
    ratio.

    - ``coordinator_s_per_case``: cases that do nothing through :func:`run_sweep` on one
      worker, in calls of the Monte Carlo's size (``queue x batch_size``); the slope between
      ``small`` and ``large`` cases (so the pool's start, a fixed cost, drops out; its fork
      server started by an untimed sweep first), the median of :data:`ROUNDS` interleaved
      rounds. ``coordinator_s_per_case_alone``: the same, one
      call a case (a sweep whose cases cannot share a batch).
    - ``coordinator_case_s``: a worker's seconds per case of the Monte Carlo of the cycloid on
      MuJoCo (default spreads, seed 0, one batch of ``batch_size`` cases through
      :func:`run_sweep` on one worker: setup, the batch, the metrics and the files).
    - ``coordinator_workers_bound`` = ``coordinator_case_s / coordinator_s_per_case``: the
      workers past which such a sweep is bound by its coordinator.
    """
    small, large = (16, 64) if quick else (256, 2048)
    _seconds(ALONE, 2)  # the worker pool's fork server starts once a process: not timed
    slopes: dict[str, list[float]] = {"grouped": [], "alone": []}
    for _ in range(1 if quick else ROUNDS):
        for label, sweep in (("grouped", GROUPED), ("alone", ALONE)):
            few = _seconds(sweep, small)
            slopes[label].append((_seconds(sweep, large) - few) / (large - small))
    size, t_end = (4, 1.0) if quick else (MISMATCH_SWEEP.batch_size, None)
    plan = plan_monte_carlo("cycloid", "mujoco", size, 0, sensitivity=False, t_end=t_end)
    configs = [c for c in plan.configs() if c["design"] == "A"]
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_sweep(MISMATCH_SWEEP, configs, tmp, workers=1, progress=False)
        case_s = (time.perf_counter() - start) / len(configs)
    per_case = statistics.median(slopes["grouped"])
    return {"coordinator_s_per_case": per_case,
            "coordinator_s_per_case_alone": statistics.median(slopes["alone"]),
            "coordinator_cases": [small, large], "coordinator_rounds": len(slopes["grouped"]),
            "coordinator_case_s": case_s, "coordinator_monte_carlo_cases": len(configs),
            "coordinator_workers_bound": case_s / per_case}
