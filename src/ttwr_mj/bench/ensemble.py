"""An ensemble past the onset (``ttwr-mj bench --only ensemble``): its members through the
sweep runner as the friction study runs them, against raw batched stepping of the same
members."""

from __future__ import annotations

import os
from typing import Any

from ttwr_mj.bench.batch import SWEEP_ROUNDS, BatchTimer, sweep_against_raw
from ttwr_mj.studies.ensemble import perturbation
from ttwr_mj.studies.friction.cases import (
    FRICTION_SWEEP,
    case_identity,
    friction_configs,
    members_of,
    scenario_of,
)

#: The ground friction of the ensemble: past the cycloid's onset at speed scale 1 (0.539,
#: results/friction/onset.json), where one run is no answer and the members differ by seed.
FRICTION = 0.3


def measure(quick: bool) -> dict[str, Any]:
    """An ensemble of the cycloid at friction :data:`FRICTION` (speed scale 1):
    ``cores`` x ``FRICTION_SWEEP.batch_size`` members (4 per core and runs of 1 s with
    ``quick``), each started from the offsets of
    :func:`ttwr_mj.studies.ensemble.perturbation` of its identity and member number.

    ``ensemble_cases_per_min``: the members through the crash-safe sweep runner on one worker
    process per core (:data:`~ttwr_mj.studies.friction.cases.FRICTION_SWEEP`: each call a
    MuJoCo batch and its analytic twin, metrics and case files; timed from the start of the
    worker pool to the last case file). ``ensemble_raw_cases_per_min``, the ceiling: the same
    members as one batch on ``cores`` native threads, their closed-loop torques replayed open
    loop (``Batch.step`` only, each member for the control periods it ran), at most
    ``cores`` x ``batch_size`` stepping at once (the sweep's slots, refilled:
    :meth:`~ttwr_mj.bench.batch.BatchTimer.raw`). Both are timed in
    :data:`~ttwr_mj.bench.batch.SWEEP_ROUNDS` rounds (1 with ``quick``), each the sweep and
    then the raw stepping (:func:`~ttwr_mj.bench.batch.sweep_against_raw`): the rates are the
    medians, ``ensemble_ratio`` = ensemble / raw the median of the rounds' ratios
    (``ensemble_ratio_rounds``).
    """
    cores = os.cpu_count() or 1
    size, t_end, rounds = (4, 1.0, 1) if quick else (FRICTION_SWEEP.batch_size, None,
                                                     SWEEP_ROUNDS)
    config = friction_configs(["cycloid"], [FRICTION], [1.0], t_end=t_end)[0]
    configs = [config, *members_of(config, cores * size)]
    offsets = [perturbation(case_identity(c), c["member"]) for c in configs]
    timer = BatchTimer([scenario_of(c) for c in configs], nthread=cores, offsets=offsets)
    timer.closed()
    times, _ = sweep_against_raw("ensemble", FRICTION_SWEEP, configs, timer, cores, rounds)
    return {"ensemble_cases": len(configs), "ensemble_friction": FRICTION,
            "ensemble_workers": cores, **times}
