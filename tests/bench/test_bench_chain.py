"""The chain benchmark times the motion it names (each train from rest, straight ahead at the
same acceleration on both plants) and fits its line by least squares. What it times is not
checked here: speed is measured by the benchmarks themselves, on a quiet machine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr_mj.bench import chain


def test_the_fit_is_the_least_squares_line_with_its_intervals() -> None:
    # Worked by hand: N = 1..4, costs 1, 3, 2, 5: Sxx = 5, Sxy = 5.5, so slope 1.1 and
    # intercept 2.75 - 1.1 x 2.5 = 0; residuals -0.1, 0.8, -1.3, 0.6 (RSS 2.7, s^2 = 1.35 on
    # 2 degrees of freedom); standard errors sqrt(1.35 / 5) and sqrt(1.35 (1/4 + 2.5^2 / 5));
    # Student's t(0.975, 2) = 4.302653 (tables); largest |residual| / cost 1.3 / 2.
    out = chain.fit([1, 2, 3, 4], [1.0, 3.0, 2.0, 5.0])
    t95 = 4.302652729911275
    assert out["slope_us"] == pytest.approx(1.1, rel=1e-12)
    assert out["intercept_us"] == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(out["slope_ci95_us"], 1.1 + t95 * math.sqrt(1.35 / 5) * np.array(
        [-1.0, 1.0]), rtol=1e-9)
    np.testing.assert_allclose(out["intercept_ci95_us"], t95 * math.sqrt(1.35 * 1.5) * np.array(
        [-1.0, 1.0]), rtol=1e-9)
    assert out["max_rel_residual"] == pytest.approx(0.65, rel=1e-12)


def test_every_train_makes_the_same_straight_run_on_both_plants() -> None:
    # From rest at ACCEL for 0.5 s, P travels ACCEL t^2 / 2 straight ahead. The slip-free plant
    # integrates a constant acceleration (the torque map's, the drives not binding at 0.125
    # m/s), which RK4 does exactly: rounding only, bound 1e-12 m. MuJoCo's soft contacts creep:
    # measured 1.5e-4 m short over 0.5 m at 2 s at N = 1 and 8; bound 1e-3 m here, far below
    # the 0.03 m travelled. Every hitch stays straight (to rounding, 1e-9 rad).
    steps = 250
    runs = chain.TrainRuns(3, steps)
    runs.reset()
    analytic, mujoco = runs.plants["analytic"], runs.plants["mujoco"]
    distance = chain.ACCEL * (steps * analytic.control_period) ** 2 / 2.0
    runs.analytic()
    obs = analytic.measure()
    assert obs.x == pytest.approx(distance, abs=1e-12) and abs(obs.y) < 1e-12
    assert max(abs(obs.phi), abs(obs.phi_1), abs(obs.phi_2)) < 1e-9
    runs.mujoco()
    obs = mujoco.measure()
    assert obs.x == pytest.approx(distance, abs=1e-3) and abs(obs.y) < 1e-9
    assert max(abs(obs.phi), abs(obs.phi_1), abs(obs.phi_2)) < 1e-9


def test_the_quick_measure_gives_a_cost_per_trailer_count_and_its_line() -> None:
    out = chain.measure(quick=True)
    trailers = out["chain_trailers"]
    assert trailers == [1, 2, 4]
    for plant in ("analytic", "mujoco"):
        costs = np.array([out[f"chain_{plant}_us_per_step"][str(n)] for n in trailers])
        assert np.all(np.isfinite(costs)) and np.all(costs > 0.0), plant
        intercept, slope = out[f"chain_{plant}_intercept_us"], out[f"chain_{plant}_slope_us"]
        residuals = costs - (intercept + slope * np.array(trailers))
        # least squares: the residuals are orthogonal to 1 and to N (normal equations), to
        # rounding of sums of a few terms of the costs' size
        scale = 1e-12 * costs.sum() * max(trailers)
        assert abs(residuals.sum()) < scale and abs(residuals @ trailers) < scale, plant
        assert out[f"chain_{plant}_max_rel_residual"] == pytest.approx(
            np.max(np.abs(residuals) / costs), rel=1e-9), plant
        for key, value in (("intercept", intercept), ("slope", slope)):
            low, high = out[f"chain_{plant}_{key}_ci95_us"]
            assert low <= value <= high and high - value == pytest.approx(value - low), key
