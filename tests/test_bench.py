"""The benchmarks measure the work they say they measure: the grid benchmark runs the grid it
names (and extrapolates the loop only when asked). What they time is not checked here: speed
is measured by the benchmarks themselves, on a quiet machine."""

from __future__ import annotations

import math

from ttwr_mj import bench


def test_the_grid_benchmark_times_the_grid_it_names_and_says_when_it_extrapolates() -> None:
    out = bench.grid(quick=True, loop_cases=2)
    assert out["grid_shape"] == [5, 9]  # quick: 5 link lengths x 9 mu
    assert out["grid_cases"] == 45
    assert (out["grid_loop_cases"], out["grid_loop_extrapolated"]) == (2, True)
    assert out["grid_run_s"] == 5.0
    for key in ("grid_vectorised_s", "grid_loop_s", "grid_speedup"):
        assert math.isfinite(out[key]) and out[key] > 0.0, key
