"""The benchmarks report what they measured, with the ratios formed from their own numbers."""

from __future__ import annotations

import pytest

from ttwr_mj import bench


def test_benchmark_reports_both_times_and_their_ratio() -> None:
    out = bench.grid(quick=True, loop_cases=2)
    assert out["grid_cases"] == 45
    assert out["grid_loop_cases"] == 2
    assert out["grid_loop_extrapolated"] is True
    assert out["grid_vectorised_s"] > 0.0
    assert out["grid_speedup"] == pytest.approx(out["grid_loop_s"] / out["grid_vectorised_s"])


def test_the_monte_carlo_benchmark_times_the_command_beside_raw_stepping_of_its_cases() -> None:
    out = bench.monte_carlo(quick=True)
    assert out["monte_carlo_cases"] == 4 * out["monte_carlo_workers"]
    assert out["monte_carlo_ratio"] == pytest.approx(
        out["monte_carlo_cases_per_min"] / out["monte_carlo_raw_cases_per_min"], rel=1e-12)
    assert 0.0 < out["monte_carlo_ratio"] < 1.5
    assert 0 <= out["monte_carlo_failed"] <= out["monte_carlo_cases"]
