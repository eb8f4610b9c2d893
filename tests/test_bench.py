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
