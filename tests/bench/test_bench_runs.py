"""The benchmarks measure the work they say they measure: the grid benchmark runs the grid it
names (and extrapolates the loop only when asked), the Monte Carlo benchmark the cases it
counts, the batch benchmark's ceiling the open-loop replay of the very motion it closes the
loop on. What they time is not checked here: speed is measured by the benchmarks themselves,
on a quiet machine."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr_mj.bench import (
    batch,
    batch_size,
    coordinator,
    ensemble,
    grid,
    monte_carlo,
    report,
    tyre,
    validate,
)


def test_the_grid_benchmark_times_the_grid_it_names_and_says_when_it_extrapolates() -> None:
    out = grid.measure(quick=True, loop_cases=2)
    assert out["grid_shape"] == [5, 9]  # quick: 5 link lengths x 9 mu
    assert out["grid_cases"] == 45
    assert (out["grid_loop_cases"], out["grid_loop_extrapolated"]) == (2, True)
    assert out["grid_run_s"] == 5.0
    for key in ("grid_vectorised_s", "grid_loop_s", "grid_speedup"):
        assert math.isfinite(out[key]) and out[key] > 0.0, key


def test_the_tyre_benchmark_runs_both_batches_it_compares(monkeypatch) -> None:
    # Each rate is control periods over the cases that ran: the batches are the sizes named
    # and the runs as long as the quick cut (1 s at the preset's 1 ms period: 1000 each).
    runs = []

    def batch_steps(scenario, engine, cases, quick):
        runs.append((engine, cases, quick))
        return report.batch_steps(scenario, engine, 2, quick)

    monkeypatch.setattr(tyre, "batch_steps", batch_steps)
    out = tyre.measure(quick=True)
    assert runs == [("tyre", tyre.BATCH, True), ("analytic", tyre.BATCH, True)]
    assert out["tyre_vs_analytic_batch_ratio"] == pytest.approx(
        out["tyre_batch_steps_per_s"] / out["tyre_analytic_batch_steps_per_s"], rel=1e-12)
    assert out["tyre_batch_steps_per_s"] > 0.0


def test_the_monte_carlo_benchmark_times_the_command_beside_raw_stepping_of_its_cases() -> None:
    out = monte_carlo.measure(quick=True)
    assert out["monte_carlo_cases"] == 4 * out["monte_carlo_workers"]
    assert out["monte_carlo_rounds"] == 1  # quick: one round, its ratio that of its rates
    assert out["monte_carlo_ratio"] == pytest.approx(
        out["monte_carlo_cases_per_min"] / out["monte_carlo_raw_cases_per_min"], rel=1e-12)
    assert out["monte_carlo_ratio"] > 0.0
    assert 0 <= out["monte_carlo_failed"] <= out["monte_carlo_cases"]


def test_a_sweep_benchmark_pairs_each_sweep_with_raw_stepping_and_takes_the_medians(
        monkeypatch) -> None:
    # Scripted clocks: the sweeps take 10, 14 and 11 s, the raw steppings 8, 7 and 9 s; each
    # round's ratio is its own raw over its own sweep, the rates the medians' (11 s, 8 s)
    clock = iter([0.0, 10.0, 100.0, 114.0, 200.0, 211.0])
    monkeypatch.setattr(batch.time, "perf_counter", lambda: next(clock))
    swept = []

    def run_sweep(sweep, configs, out, *, workers, progress):
        swept.append((sweep.name, len(configs), workers))
        return f"records of sweep {len(swept)}"

    monkeypatch.setattr(batch, "run_sweep", run_sweep)

    class Timer:
        steps = 1000
        raws = iter([8.0, 7.0, 9.0])

        def raw(self, slots):
            assert slots == 2 * batch.FRICTION_SWEEP.batch_size  # the workers' slots
            return next(self.raws)

    out, first = batch.sweep_against_raw("probe", batch.FRICTION_SWEEP, [{}] * 6, Timer(),
                                         workers=2, rounds=3)
    assert swept == [("friction", 6, 2)] * 3 and first == "records of sweep 1"
    np.testing.assert_allclose(out["probe_ratio_rounds"], [0.8, 0.5, 9.0 / 11.0], rtol=1e-15)
    assert out["probe_ratio"] == pytest.approx(0.8, rel=1e-15)
    assert out["probe_cases_per_min"] == pytest.approx(60.0 * 6 / 11.0, rel=1e-15)
    assert out["probe_raw_cases_per_min"] == pytest.approx(60.0 * 6 / 8.0, rel=1e-15)
    assert out["probe_raw_steps_per_s"] == pytest.approx(1000 / 8.0, rel=1e-15)
    assert out["probe_rounds"] == 3


def test_the_coordinator_benchmark_runs_the_sweeps_it_divides(monkeypatch) -> None:
    calls = []

    def counted(sweep, configs, out, **kwargs):
        calls.append((sweep.name, sweep.group is None, len(configs), kwargs["workers"]))
        return coordinator_run_sweep(sweep, configs, out, **kwargs)

    coordinator_run_sweep = coordinator.run_sweep
    monkeypatch.setattr(coordinator, "run_sweep", counted)
    out = coordinator.measure(quick=True)
    # an untimed start of the pool; the no-work sweep at 16 then 64 cases, in calls of 128
    # then one a call; then the Monte Carlo's 4 cases, all on one worker
    assert calls == [("coordinator", True, 2, 1),
                     ("coordinator", False, 16, 1), ("coordinator", False, 64, 1),
                     ("coordinator", True, 16, 1), ("coordinator", True, 64, 1),
                     ("monte-carlo", False, 4, 1)]
    assert out["coordinator_cases"] == [16, 64] and out["coordinator_monte_carlo_cases"] == 4
    assert out["coordinator_workers_bound"] == pytest.approx(
        out["coordinator_case_s"] / out["coordinator_s_per_case"], rel=1e-12)
    assert coordinator.no_work([{"x": 2}])[0].metrics == {"x": 2}


def test_the_batch_benchmarks_ceiling_replays_the_motion_of_its_closed_loop() -> None:
    # The ceiling is only a ceiling of the same work: the open-loop replay of the closed
    # loop's torques must step the same physics, ending in the same state to rounding.
    timer = batch.BatchTimer.cycloid([1.0, 0.8], t_end=0.3, nthread=1)
    timer.closed()
    closed = timer.plant.batch.bind("qpos").copy()
    assert timer.steps == 2 * 150 * 2  # cases x control periods x substeps
    assert timer.calls == 150  # its Batch.step calls, timed: a part of its wall time
    assert 0.0 < timer.physics_s
    assert "step" not in vars(timer.plant.batch)  # the batch's own step again
    timer.raw()
    np.testing.assert_array_equal(timer.plant.batch.bind("qpos"), closed)
    timer.raw(slots=1)  # the cases one after the other, as a refilled slot steps them
    np.testing.assert_array_equal(timer.plant.batch.bind("qpos"), closed)
    timer.replayed()  # the runner with the torques replayed: the same motion bit for bit
    np.testing.assert_array_equal(timer.plant.batch.bind("qpos"), closed)


@pytest.mark.slow
def test_the_batch_benchmark_reports_every_configuration_it_timed() -> None:
    out = batch.measure(quick=True)
    assert (out["batch_size"], out["batch_rounds"], out["sweep_cases"],
            out["sweep_repeats"]) == (4, 1, 8, 1)
    for key in ("batch_raw_processes_steps_per_s", "batch_raw_threads_steps_per_s",
                "batch_closed_loop_steps_per_s", "batch_closed_loop_threads_steps_per_s",
                "batch_replayed_loop_steps_per_s", "sweep_cases_per_min_1_worker",
                "sweep_cases_per_min_all_cores"):
        assert np.isfinite(out[key]) and out[key] > 0.0, key
    assert np.isfinite(out["batch_controller_share"])
    assert out["batch_python_us_per_period"] > 0.0 and out["batch_physics_us_per_period"] > 0.0
    # the physics alone is faster than the whole closed loop
    assert out["batch_physics_ratio"] > out["batch_ratio"]
    assert len(out["batch_ratio_rounds"]) == len(out["batch_controller_share_rounds"]) == 1
    assert out["batch_ratio"] == out["batch_ratio_rounds"][0]  # the median of one round
    assert out["sweep_speedup"] == pytest.approx(  # one repeat: the ratio of the two rates
        out["sweep_cases_per_min_all_cores"] / out["sweep_cases_per_min_1_worker"], rel=1e-12)


def test_the_batch_timer_starts_each_case_from_its_offset() -> None:
    # an ensemble's members differ only by their start: the ceiling must step each from its own
    sc = batch.BatchTimer.cycloid([1.0], t_end=0.1, nthread=1).scenario
    shift = [[0.0, 0.0, 0.0, 0.0], [0.0, 0.02, 0.0, 0.05]]
    timer = batch.BatchTimer([sc, sc], nthread=1, offsets=shift)
    timer.plant.reset(*timer.start.T)
    obs = timer.plant.measure()
    # settling moves P by less than 1 mm (the wheels sink into their soft contact)
    assert obs.y[1] - obs.y[0] == pytest.approx(0.02, abs=1e-3)
    assert obs.phi[1] - obs.phi[0] == pytest.approx(0.05, abs=1e-3)


@pytest.mark.slow
def test_the_ensemble_and_validate_benchmarks_time_what_they_count() -> None:
    out = ensemble.measure(quick=True)
    assert out["ensemble_cases"] == 4 * out["ensemble_workers"]
    assert out["ensemble_rounds"] == 1
    assert out["ensemble_ratio"] == pytest.approx(
        out["ensemble_cases_per_min"] / out["ensemble_raw_cases_per_min"], rel=1e-12)
    out = validate.measure(quick=True)
    assert out["validate_runs"] == 2  # quick: the circle on both engines
    assert out["validate_speedup"] == pytest.approx(
        out["validate_one_by_one_s"] / out["validate_s"], rel=1e-12)
    assert 0.0 < out["validate_start_s"] < out["validate_one_by_one_s"]
    assert out["validate_worker_ready_s"] > 0.0  # a worker is ready some time after the start
    assert out["validate_speedup_bound"] == pytest.approx(validate.speedup_bound(
        out["validate_one_by_one_s"], out["validate_start_s"], out["validate_worker_ready_s"],
        min(out["validate_workers"], out["validate_runs"])), rel=1e-12)


def test_the_validate_bound_is_amdahls_with_the_workers_start() -> None:
    # nothing serial, nothing to start: every worker counts; all serial: none does, and a
    # worker ready as late as the work ends is not worth starting
    assert validate.speedup_bound(6.0, 0.0, 0.0, 3) == pytest.approx(3.0, rel=1e-12)
    assert validate.speedup_bound(6.0, 6.0, 1.0, 3) == pytest.approx(1.0, rel=1e-12)
    assert validate.speedup_bound(2.0, 0.0, 2.0, 2) == pytest.approx(1.0, rel=1e-12)
    # 1 s own start, the other 4 s shared by 2 with a worker ready 2 s after the command
    # started: this process works from 1 s, the worker from 2 s, both until 3.5 s
    assert validate.speedup_bound(5.0, 1.0, 2.0, 2) == pytest.approx(5.0 / 3.5, rel=1e-12)
    # a worker ready before the command's own start is over takes work only from then
    assert validate.speedup_bound(5.0, 1.0, 0.5, 2) == pytest.approx(5.0 / 3.0, rel=1e-12)


@pytest.mark.slow
def test_the_batch_size_default_is_the_smallest_size_as_fast_as_the_fastest() -> None:
    out = batch_size.measure(quick=True)
    rate, ratio = out["batch_size_closed_steps_per_s"], out["batch_size_ratio"]
    assert list(rate) == list(ratio) == [str(n) for n in out["batch_size_sizes"]]
    assert out["batch_size_rounds"] == 1
    for n in rate:  # one round: the ratio is that of the size's two rates
        assert ratio[n] > 0.0
        assert ratio[n] == pytest.approx(rate[n] / out["batch_size_raw_steps_per_s"][n],
                                         rel=1e-12)
    best = max(rate.values())
    fast = [int(n) for n, r in rate.items() if r >= (1.0 - batch_size.FLAT) * best]
    assert out["batch_size_default"] == min(fast)
    # on every core too: each size's figures, and the default chosen there the same way
    cores = out["batch_size_cores_closed_steps_per_s"]
    assert list(cores) == list(out["batch_size_cores_ratio"]) == ["32", "64"]
    for n in cores:  # one round: the ratio is that of the size's two rates
        assert cores[n] == pytest.approx(
            out["batch_size_cores_ratio"][n] * out["batch_size_cores_raw_steps_per_s"][n],
            rel=1e-12)
    best = max(cores.values())
    assert out["batch_size_cores_default"] == min(
        int(n) for n, r in cores.items() if r >= (1.0 - batch_size.FLAT) * best)


def test_a_batchs_memory_is_measured_per_case_in_a_fresh_process() -> None:
    # the memory a case adds is the same at 32 and at 128 cases (0.81 and 0.88 MB measured:
    # 8 % apart, allowed 25 %) and positive: the batch's plants, models and data per case,
    # not the memory a batch freed before it, which a batch built in the same process reuses
    # (results/versions/bench-whole-a33de58.json, measured so, holds -0.08 MB a case at 32)
    small, large = (batch_size._memory_mb_per_case(n) for n in (32, 128))
    assert small > 0.0 and 0.8 <= small / large <= 1.25
