"""The benchmarks measure the work they say they measure: the grid benchmark runs the grid it
names (and extrapolates the loop only when asked), the Monte Carlo benchmark the cases it
counts. What they time is not checked here: speed
is measured by the benchmarks themselves, on a quiet machine."""

from __future__ import annotations

import math

import pytest

from ttwr_mj import bench


def test_the_grid_benchmark_times_the_grid_it_names_and_says_when_it_extrapolates() -> None:
    out = bench.grid(quick=True, loop_cases=2)
    assert out["grid_shape"] == [5, 9]  # quick: 5 link lengths x 9 mu
    assert out["grid_cases"] == 45
    assert (out["grid_loop_cases"], out["grid_loop_extrapolated"]) == (2, True)
    assert out["grid_run_s"] == 5.0
    for key in ("grid_vectorised_s", "grid_loop_s", "grid_speedup"):
        assert math.isfinite(out[key]) and out[key] > 0.0, key


def test_the_monte_carlo_benchmark_times_the_command_beside_raw_stepping_of_its_cases() -> None:
    out = bench.monte_carlo(quick=True)
    assert out["monte_carlo_cases"] == 4 * out["monte_carlo_workers"]
    assert out["monte_carlo_ratio"] == pytest.approx(
        out["monte_carlo_cases_per_min"] / out["monte_carlo_raw_cases_per_min"], rel=1e-12)
    assert out["monte_carlo_ratio"] > 0.0
    assert 0 <= out["monte_carlo_failed"] <= out["monte_carlo_cases"]
