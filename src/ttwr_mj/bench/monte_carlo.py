"""Model-mismatch Monte Carlo throughput (``ttwr-mj bench --only monte-carlo``): the cases
through the sweep runner as ``ttwr-mj monte-carlo`` runs them, against raw batched stepping."""

from __future__ import annotations

import os
from typing import Any

from ttwr_mj.bench.batch import SWEEP_ROUNDS, BatchTimer, sweep_against_raw
from ttwr_mj.studies.mismatch.cases import MISMATCH_SWEEP, finished, plan_monte_carlo
from ttwr_mj.studies.mismatch.spreads import plant_scenario


def measure(quick: bool) -> dict[str, Any]:
    """Model-mismatch Monte Carlo throughput (``ttwr-mj monte-carlo``) beside the raw batched
    stepping rate of the same cases.

    The cases: ``cores`` x ``MISMATCH_SWEEP.batch_size`` Monte Carlo cases of the cycloid on
    MuJoCo with the default spreads (seed 0, no sensitivity design, no nominal run; 4 per core
    and runs of 1 s with ``quick``). ``monte_carlo_cases_per_min``: the cases through the
    crash-safe sweep runner on one worker process per core, as the command runs them, timed
    from the start of the worker pool to the last case file (setup, metrics and files
    included). ``monte_carlo_raw_cases_per_min``, the ceiling: the same cases as one batch on
    ``cores`` native threads, their closed-loop torques replayed open loop (``Batch.step``
    only, each case for the control periods it ran: a failed run stops early in both), at
    most ``cores`` x ``batch_size`` cases stepping at once, each starting as a slot frees (the
    slots of the sweep's workers, refilled as theirs are: :meth:`BatchTimer.raw`). Both are
    timed in :data:`~ttwr_mj.bench.batch.SWEEP_ROUNDS` rounds (1 with ``quick``), each a sweep
    and then the raw stepping (:func:`~ttwr_mj.bench.batch.sweep_against_raw`; the first
    round of a process also starts the workers' fork server): the rates are the medians,
    ``monte_carlo_ratio`` = Monte Carlo / raw the median of the rounds' ratios
    (``monte_carlo_ratio_rounds``). ``monte_carlo_failed`` counts the cases that did not
    finish physically (the spreads make some slip and stop).
    """
    cores = os.cpu_count() or 1
    size, t_end, rounds = (4, 1.0, 1) if quick else (MISMATCH_SWEEP.batch_size, None,
                                                     SWEEP_ROUNDS)
    plan = plan_monte_carlo("cycloid", "mujoco", cores * size, 0, sensitivity=False,
                            t_end=t_end)
    configs = [c for c in plan.configs() if c["design"] == "A"]
    timer = BatchTimer([plant_scenario(plan.nominal, c["values"]) for c in configs],
                       nthread=cores, controller_robot=plan.nominal.robot)
    timer.closed()
    times, result = sweep_against_raw("monte_carlo", MISMATCH_SWEEP, configs, timer, cores,
                                      rounds)
    return {"monte_carlo_cases": len(configs), "monte_carlo_workers": cores,
            "monte_carlo_failed": sum(not finished(r["status"]) for r in result.records),
            **times}
