"""The main job on every core (``ttwr-mj bench --only validate``): ``ttwr-mj validate``'s runs
on one worker process per core against the same runs made one by one."""

from __future__ import annotations

import os
import tempfile
import time
from dataclasses import replace
from typing import Any

import numpy as np

from ttwr_mj.sim.config import PRESETS, preset
from ttwr_mj.studies.validation import default_engines, validate


def _seconds(scenarios: list, engines: list[str], workers: int) -> float:
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        validate(scenarios, engines, tmp, progress=False, workers=workers)
        return time.perf_counter() - start


def measure(quick: bool) -> dict[str, Any]:
    """``ttwr-mj validate`` as the command runs it (:func:`ttwr_mj.studies.validation.validate`:
    the three presets on the default engines, figures and files included, the worker pool's
    start too), timed on one worker per core (``validate_s``) and one by one in this process
    (``validate_one_by_one_s``), in interleaved rounds (1 with ``quick``, else 3), medians;
    ``validate_speedup`` = one by one / all cores. ``quick`` runs 2 s of each preset instead
    of its whole duration."""
    cores = os.cpu_count() or 1
    scenarios = [preset(name) for name in PRESETS]
    if quick:
        scenarios = [replace(sc, t_end=2.0) for sc in scenarios]
    engines = default_engines()
    rounds = 1 if quick else 3
    pooled, alone = [], []
    for _ in range(rounds):
        pooled.append(_seconds(scenarios, engines, cores))
        alone.append(_seconds(scenarios, engines, 1))
    seconds, one_by_one = float(np.median(pooled)), float(np.median(alone))
    return {"validate_runs": len(scenarios) * len(engines), "validate_workers": cores,
            "validate_rounds": rounds, "validate_s": seconds,
            "validate_one_by_one_s": one_by_one, "validate_speedup": one_by_one / seconds}
