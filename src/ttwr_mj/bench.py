"""Benchmarks behind ``scripts/bench.py``: each returns a dict of named measurements.

Ratios are formed from numbers measured in the same call, on the same machine, one after the
other. ``quick`` gives a smoke-sized measurement in seconds; the default repeats more.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

from .scenario import preset
from .simulate import run_scenario


def timed(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Median wall time [s] of ``repeat`` calls of fn, and the last result."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def analytic(quick: bool) -> dict[str, float]:
    """One analytic cycloid run (20 s simulated at 1 ms control): wall time and steps/s."""
    sc = preset("cycloid")
    seconds, traj = timed(lambda: run_scenario(sc, "analytic"), 1 if quick else 5)
    steps = traj["t"][-1] / sc.control_period
    return {"analytic_cycloid_run_s": seconds, "analytic_steps_per_s": steps / seconds}


def machine() -> dict[str, Any]:
    """Where the numbers were measured."""
    return {"cpu_count": os.cpu_count(), "machine": platform.machine(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version()}


def registry() -> dict[str, Callable[[bool], dict[str, float]]]:
    """Every benchmark by name (modules imported lazily)."""
    return {"analytic": analytic}
