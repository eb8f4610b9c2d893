"""The Fig. 7 grid (``ttwr-mj bench --only grid``): the slip-free runs of the grid vectorised
against a loop of scalar runs."""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np

from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.studies.paper.figures import FIG7_LINK, FIG7_MU, grid_robots

#: The scalar runs the loop is timed on by default, spread evenly over the grid (every k-th
#: case): the whole loop of 1395 runs took 811 s of the bench's 18 min, and a run's cost
#: varies over the grid only as its mu and a do, which an even spread samples.
LOOP_CASES = 140


def measure(quick: bool = False, loop_cases: int | None = LOOP_CASES) -> dict[str, Any]:
    """Time the Fig. 7 grid (cycloid, mu x a, full closed-loop runs) vectorised and as a loop
    of scalar runs (:func:`ttwr_mj.sim.run.run_scenario`), in one process.

    ``quick`` uses a 9 x 5 grid and runs of 5 s instead of 45 x 31 and 20 s. ``loop_cases``
    times the loop on that many cases, spread evenly over the grid, and extrapolates per
    case to the grid (``grid_loop_cases`` says how many were run, ``grid_loop_extrapolated``
    whether); None runs the whole loop. Times are wall-clock seconds.
    """
    sc = preset("cycloid")
    mus, links = FIG7_MU, FIG7_LINK
    if quick:
        sc = replace(sc, t_end=5.0)
        mus, links = tuple(np.linspace(-8.0, 0.8, 9)), tuple(np.linspace(0.2, 0.8, 5))
    robots = grid_robots(sc.robot, mus, links)
    n_loop = len(robots) if loop_cases is None else max(1, min(loop_cases, len(robots)))
    start = time.perf_counter()
    run_batch([replace(sc, robot=r) for r in robots])
    vectorised = time.perf_counter() - start
    start = time.perf_counter()
    for robot in robots[::len(robots) // n_loop][:n_loop]:
        run_scenario(replace(sc, robot=robot))
    loop = (time.perf_counter() - start) * len(robots) / n_loop
    return {
        "grid_cases": len(robots),
        "grid_shape": [len(links), len(mus)],
        "grid_run_s": sc.duration,
        "grid_vectorised_s": vectorised,
        "grid_loop_s": loop,
        "grid_loop_cases": n_loop,
        "grid_loop_extrapolated": n_loop < len(robots),
        "grid_speedup": loop / vectorised,
    }
