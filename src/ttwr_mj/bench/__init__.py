"""Every benchmark of the package (``ttwr-mj bench``), one module each, and what they share
(:mod:`ttwr_mj.bench.report`: timing, the machine, the record ``bench.json``).

Each benchmark is a function ``measure(quick) -> dict`` of named measurements that times what
a user runs, through the package's public API (the runners, the plants, the batched runs, the
sweep runner, the video writer), beside raw MuJoCo stepping of the same motion where a ratio
needs a ceiling. Ratios are formed from numbers measured in the same call, on the same machine,
one after the other. ``quick`` gives a smoke-sized measurement in seconds; the default repeats
more. The bench is a consumer of the package beside the command line: nothing else imports it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from ttwr_mj.bench import (
    analytic,
    batch,
    batch_size,
    chain,
    closed_loop,
    coordinator,
    ensemble,
    grid,
    monte_carlo,
    render,
    tyre,
    validate,
)

__all__ = ["registry"]


def registry() -> dict[str, Callable[[bool], dict[str, Any]]]:
    """Every benchmark by name (the names of ``ttwr-mj bench --only``)."""
    return {"analytic": analytic.measure, "mujoco": closed_loop.measure, "grid": grid.measure,
            "batch": batch.measure, "batch-size": batch_size.measure,
            "monte-carlo": monte_carlo.measure, "ensemble": ensemble.measure,
            "validate": validate.measure, "tyre": tyre.measure, "render": render.measure,
            "chain": chain.measure, "coordinator": coordinator.measure}
