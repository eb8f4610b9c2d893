"""Stories of the model-mismatch Monte Carlo: the same seed gives the same summary, a zero
spread gives the nominal run in every case, the median's interval narrows as 1/sqrt(N), the
Sobol' indices give a parameter with no effect nothing and match scipy's and the analytic
ones, failures are counted with a Wilson interval and never described as tracking, and bad
input is refused before any work.

The runs are short slip-free ones where the numbers do not need MuJoCo.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import sobol_indices as scipy_sobol_indices

from ttwr_mj.cli import main
from ttwr_mj.studies.mismatch.cases import (
    finished,
    plan_monte_carlo,
    run_mismatch_cases,
    unit_design,
)
from ttwr_mj.studies.mismatch.spreads import read_spread_file, resolve_spreads
from ttwr_mj.studies.mismatch.stats import (
    bootstrap_rows,
    failure_probability,
    metric_table,
    sobol_indices,
    summarize,
)


def _records(plan, outcomes) -> list[dict]:
    """Case records as the sweep runner writes them, from outcomes run in-process."""
    return [{"config": c, "status": str(o.status), "message": o.message,
             "metrics": dict(o.metrics), "key": f"k{i}",
             "versions": {"ttwr_mj": "test", "mujoco": "test"}}
            for i, (c, o) in enumerate(zip(plan.configs(), outcomes, strict=True))]


def _monte_carlo(out: Path, *args: str) -> dict:
    code = main(["monte-carlo", "--engine", "analytic", "--t-end", "1", "--workers", "1",
                 "--out", str(out), *args])
    assert code == 0
    return json.loads((out / "summary.json").read_text())


# ---------------------------------------------------------------------------- the command
@pytest.mark.slow
def test_the_same_seed_gives_an_identical_summary(tmp_path: Path) -> None:
    first = _monte_carlo(tmp_path / "a", "--cases", "4", "--seed", "3")
    again = _monte_carlo(tmp_path / "b", "--cases", "4", "--seed", "3")
    assert (tmp_path / "a" / "cases.csv").read_bytes() == \
        (tmp_path / "b" / "cases.csv").read_bytes()
    # the provenance names the run (its date, its folder), not its outcome
    assert first.pop("provenance")["command"] != again.pop("provenance")["command"]
    assert first == again
    # what the summary holds: the tables, and N (d + 2) + 1 runs in cases.csv, and N
    # for each parameter spread alone (three by default, ranked by the indices)
    d = len(first["parameters"])
    assert len(first["one_at_a_time"]) == 3
    assert first["cases"] == 4 and first["runs"] == 4 * (d + 2) + 1 + 4 * 3
    table = first["metrics"]["tractor_cross_track_max_m"]
    assert {"mean", "q05", "q50", "q95", "mean_ci", "q50_ci", "q95_ci"} <= set(table)
    assert table["q05"] <= table["q50"] <= table["q95"]
    assert set(first["failure_probability"]) >= {"value", "ci"}
    assert set(first["sensitivity"]["indices"]) == set(first["parameters"])
    lines = (tmp_path / "a" / "cases.csv").read_text().splitlines()
    assert len(lines) == 1 + first["runs"]
    for name in ("summary.md", "histograms.png", "tornado.png", "failure.png"):
        assert (tmp_path / "a" / name).stat().st_size > 0
    # another seed draws other robots
    other = plan_monte_carlo("cycloid", "analytic", 4, 4).configs()
    assert other[1]["values"] != plan_monte_carlo("cycloid", "analytic", 4, 3).configs()[1][
        "values"]


def test_a_reference_of_the_same_cases_is_compared_run_by_run(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    # the reference: the same 6 cases with two statuses changed by hand, one finished run
    # now lost and one lost (or finished) run the other way round, and one peak offset
    # doubled: the summary counts exactly those
    import csv

    first = _monte_carlo(tmp_path / "a", "--cases", "6", "--no-sensitivity")
    with open(tmp_path / "a" / "cases.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    a = [r for r in rows if r["design"] == "A"]
    a[0]["status"], a[0]["finished"] = ("lost", "False") if a[0]["finished"] == "True" \
        else ("ok", "True")
    a[1]["status"] = "incomplete" if a[1]["status"] != "incomplete" else "ok"
    a[2]["peak_offset_m"] = str(2.0 * float(a[2]["peak_offset_m"]))
    (tmp_path / "ref").mkdir()
    with open(tmp_path / "ref" / "cases.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)
    ref = _monte_carlo(tmp_path / "b", "--cases", "6", "--no-sensitivity", "--reference",
                       str(tmp_path / "ref"))["reference"]
    assert "reference" not in first  # only where one is named
    assert (ref["runs"], ref["status_agree"]) == (6, 4)
    flipped = a[0]["finished"] == "False"  # the finished run the reference calls lost
    assert (ref["failed_there_only"], ref["failed_here_only"]) == ((1, 0) if flipped
                                                                    else (0, 1))
    assert ref["failed_agree"] == 5  # the second run's status differs, not its finished
    assert ref["peak_offset_rel_diff_max"] == pytest.approx(0.5, rel=1e-12)
    # a reference of other cases (another seed) is refused before any run
    with pytest.raises(SystemExit):
        main(["monte-carlo", "--engine", "analytic", "--t-end", "1", "--cases", "6",
              "--seed", "5", "--no-sensitivity", "--reference", str(tmp_path / "ref"),
              "--out", str(tmp_path / "c")])
    assert "not the same cases" in capsys.readouterr().err
    assert not (tmp_path / "c").exists()


@pytest.mark.parametrize(("args", "match"), [
    (["--cases", "0"], "--cases 0 is out of range: must be an integer >= 2"),
    (["--cases", "1"], "--cases 1 is out of range"),
    (["--spread-scale", "bad"], "--spread-scale: invalid float value: 'bad'"),
    (["--spread-scale", "-1"], "--spread-scale -1.0 is out of range: must be a finite number "
                               ">= 0"),
    (["--spread-scale", "nan"], "--spread-scale nan is out of range"),
    (["--spread-scale", "6"], "the spread 0.2 of wheel_mass at --spread-scale 6 reaches "
                              "wheel_mass = -0.4"),
    (["--seed", "-2"], "--seed -2 is out of range"),
    (["--scenario", "spiral"], "scenario = 'spiral' is not one of cycloid"),
    (["--t-end", "0"], "t_end = 0.0 is out of range"),
    (["--spread", "missing.toml"], "--spread 'missing.toml': no such spread file"),
])
def test_bad_options_are_refused_before_any_work(args: list, match: str, tmp_path: Path,
                                                 capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "mc"
    with pytest.raises(SystemExit) as stop:
        main(["monte-carlo", "--engine", "analytic", *args, "--out", str(out)])
    assert stop.value.code == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize(("text", "engine", "match"), [
    ("tractor_mass = -0.1\n", "analytic",
     "tractor_mass = -0.1 is out of range: a spread must be >= 0"),
    ("tractor_mas = 0.1\n", "analytic",
     "tractor_mas: unknown parameter; did you mean 'tractor_mass'?"),
    ("friction = [1.0, 0.3]\n", "mujoco", "the interval needs low < high"),
    ("friction = 'wet'\n", "mujoco", "must be a finite number"),
    ("friction = [0.3, 1.0]\n", "analytic", "the analytic engine has no such parameter"),
    ("mu = 1.5\n", "analytic", "reaches mu = 1.5: RobotParams.mu = 1.5 is out of range"),
    ("tractor_com_x = 0.06\ntractor_com_y = 0.06\n", "mujoco",
     "tractor_yaw_inertia"),  # a COM this far off P leaves no yaw inertia about it
    ("friction = 0.0\nmu = 0\nlink_length = 0\nwheel_mass = 0\ntractor_mass = 0\n"
     "trailer_mass = 0\nwheel_inertia = 0\ntractor_yaw_inertia = 0\ntrailer_yaw_inertia = 0\n"
     "wheel_radius = 0\ntrack = 0\ntractor_com_x = 0\ntractor_com_y = 0\n", "mujoco",
     "every spread is 0"),
    ("[spread\n", "analytic", "TOML syntax error"),
])
def test_a_bad_spread_file_is_refused_naming_the_key(text: str, engine: str, match: str,
                                                     tmp_path: Path,
                                                     capsys: pytest.CaptureFixture) -> None:
    file = tmp_path / "spread.toml"
    file.write_text(text)
    out = tmp_path / "mc"
    with pytest.raises(SystemExit) as stop:
        main(["monte-carlo", "--engine", engine, "--spread", str(file), "--out", str(out)])
    assert stop.value.code == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


# ---------------------------------------------------------------------------- spreads, design
def test_a_spread_file_replaces_defaults_and_the_scale_stretches_about_the_nominal(
        tmp_path: Path) -> None:
    file = tmp_path / "spread.toml"
    file.write_text("tractor_mass = 0.5\nlink_length = [0.15, 0.3]\nmu = 0\n")
    plan = plan_monte_carlo("cycloid", "analytic", 2, 0, spreads=read_spread_file(file),
                            spread_scale=0.5)
    spreads = {s.name: s for s in plan.spreads}
    assert "mu" not in spreads  # a spread of 0 keeps the nominal value
    assert (spreads["tractor_mass"].low, spreads["tractor_mass"].high) == (4.5, 7.5)
    # [0.15, 0.3] about the nominal 0.2, halved
    assert spreads["link_length"].low == pytest.approx(0.175)
    assert spreads["link_length"].high == pytest.approx(0.25)
    assert spreads["track"].high == pytest.approx(0.2 * (1 + 0.5 * 0.02))  # a default, halved
    # every case's value lies in its interval; the wheel's two inertias scale together
    for config in plan.configs():
        for s in plan.spreads:
            assert s.low <= config["values"][s.name] <= s.high
    defaults = resolve_spreads(plan.nominal, "mujoco")
    assert {s.name for s in defaults} >= {"friction", "tractor_com_x", "tractor_com_y"}
    friction = next(s for s in defaults if s.name == "friction")
    assert (friction.low, friction.high) == (0.3, 1.0)


def test_a_larger_n_extends_a_smaller_one_with_the_same_seed() -> None:
    small = plan_monte_carlo("cycloid", "analytic", 4, 7).configs()
    large = plan_monte_carlo("cycloid", "analytic", 8, 7).configs()
    assert small[:5] == large[:5]  # the nominal run and A's first rows: resume reuses them
    a, b, ab = unit_design(3, 8, 7)
    assert ab.shape == (3, 8, 3)
    for i in range(3):  # AB_i is A with column i of B
        np.testing.assert_array_equal(np.delete(ab[i], i, axis=1), np.delete(a, i, axis=1))
        np.testing.assert_array_equal(ab[i][:, i], b[:, i])


# ---------------------------------------------------------------------------- statistics
def test_a_zero_spread_gives_every_case_the_nominal_run() -> None:
    plan = plan_monte_carlo("cycloid", "analytic", 4, 0, spread_scale=0.0, t_end=1.0)
    outcomes = run_mismatch_cases(plan.configs())
    assert all(o.metrics == outcomes[0].metrics for o in outcomes)  # exactly
    summary = summarize(plan, _records(plan, outcomes))
    for name, table in summary["metrics"].items():
        nominal = summary["nominal"][name]
        assert table["q05"] == table["q50"] == table["q95"] == nominal
        assert table["mean"] == pytest.approx(nominal, rel=1e-15)
        assert table["q50_ci"] == [nominal, nominal]
    assert summary["failure_probability"]["value"] == 0.0
    for by_output in summary["sensitivity"]["indices"].values():  # nothing varies
        assert all(e["first_order"] is None for e in by_output.values())
    assert all(v["verdict"] == "tolerated" for v in summary["verdicts"].values())


def test_a_zero_spread_on_mujoco_gives_every_case_the_nominal_run() -> None:
    plan = plan_monte_carlo("cycloid", "mujoco", 2, 0, spread_scale=0.0, sensitivity=False,
                            t_end=0.5)
    outcomes = run_mismatch_cases(plan.configs())
    assert [o.status for o in outcomes] == ["incomplete"] * 3  # stopped by t_end, on the path
    assert all(o.metrics == outcomes[0].metrics for o in outcomes)


@pytest.mark.slow
def test_the_median_interval_narrows_as_one_over_sqrt_n() -> None:
    # 64 cases are the first 64 of 256 with the same seed (the design's prefix), so one run
    # of 256 gives both. The width of a bootstrap interval of a median is noisy: the
    # geometric mean of its ratio over the five metrics was 1.61 to 2.61 for seeds 0-5
    # (theory: sqrt(256 / 64) = 2); over three seeds it is 1.86 (seeds 0-2) and 2.05 (3-5).
    # 1/N would give 4, no narrowing 1.
    ratios = []
    for seed in (0, 1, 2):
        plan = plan_monte_carlo("cycloid", "analytic", 256, seed, sensitivity=False,
                                t_end=1.0)
        outcomes = run_mismatch_cases(plan.configs()[1:])
        for name in plan.metrics:
            values = np.array([o.metrics[name] for o in outcomes])
            widths = []
            for n in (64, 256):
                ci = metric_table(values[:n], bootstrap_rows(seed, n))["q50_ci"]
                widths.append(ci[1] - ci[0])
            ratios.append(widths[0] / widths[1])
    ratio = math.exp(np.mean(np.log(ratios)))
    assert 1.5 < ratio < 2.7, ratio  # measured 1.86


def test_failed_runs_count_as_failures_and_are_left_out_of_the_metrics() -> None:
    values = np.array([1.0, 2.0, np.nan, 4.0, np.nan])  # two runs that stopped early
    table = metric_table(values, bootstrap_rows(0, 5))
    assert table["n"] == 3
    assert table["mean"] == pytest.approx(7.0 / 3.0)
    assert table["q50"] == 2.0 and table["q05"] == pytest.approx(1.1)
    assert finished("ok") and not finished("diverged") and not finished("error")


@pytest.mark.parametrize(("failed", "cases"), [(0, 10), (3, 64), (64, 64), (1, 1000)])
def test_the_failure_probability_has_the_wilson_interval(failed: int, cases: int) -> None:
    z = 1.959963984540054  # the 97.5 % point of the normal distribution
    p = failed / cases
    centre = (p + z * z / (2 * cases)) / (1 + z * z / cases)
    half = z / (1 + z * z / cases) * math.sqrt(p * (1 - p) / cases + z * z / (4 * cases**2))
    out = failure_probability(failed, cases)
    assert out["value"] == p
    assert out["ci"] == pytest.approx([max(0.0, centre - half), min(1.0, centre + half)],
                                      abs=1e-12)


# ---------------------------------------------------------------------------- sensitivity
def _ishigami(x: np.ndarray) -> np.ndarray:
    """Ishigami's function of (x1, x2, x3) in [-pi, pi]^3; x4 (the last column) is a dummy."""
    return np.sin(x[..., 0]) + 7.0 * np.sin(x[..., 1]) ** 2 \
        + 0.1 * x[..., 2] ** 4 * np.sin(x[..., 0])


def test_a_parameter_with_no_effect_gets_a_zero_index_within_its_interval() -> None:
    n = 1024
    a, b, ab = unit_design(4, n, seed=5)
    f_a, f_b, f_ab = (_ishigami(2 * np.pi * m - np.pi) for m in (a, b, ab))
    out = sobol_indices(f_a, f_b, f_ab, bootstrap_rows(5, n))
    dummy = out[3]
    for key in ("first_order", "total_order"):
        lo, hi = dummy[f"{key}_ci"]
        assert lo <= 0.0 <= hi
        assert abs(dummy[key]) <= max(abs(lo), abs(hi))
    # the same estimator as scipy's (an independent implementation) on the same runs
    ref = scipy_sobol_indices(func={"f_A": f_a[None], "f_B": f_b[None], "f_AB": f_ab[:, None]},
                              n=n)
    np.testing.assert_allclose([e["first_order"] for e in out], ref.first_order, atol=1e-12)
    np.testing.assert_allclose([e["total_order"] for e in out], ref.total_order, atol=1e-12)
    # and the analytic indices of Ishigami's function (a = 7, b = 0.1) lie in the intervals
    first = [0.3139, 0.4424, 0.0, 0.0]
    total = [0.5576, 0.4424, 0.2437, 0.0]
    for entry, s1, st in zip(out, first, total, strict=True):
        assert entry["first_order_ci"][0] - 1e-12 <= s1 <= entry["first_order_ci"][1] + 1e-12
        assert entry["total_order_ci"][0] - 1e-12 <= st <= entry["total_order_ci"][1] + 1e-12


def test_a_metric_of_a_failed_run_leaves_its_rows_out_of_the_indices() -> None:
    n = 256
    a, b, ab = unit_design(2, n, seed=1)
    f_a, f_b, f_ab = (m[..., 0] + 0.1 * m[..., 1] for m in (a, b, ab))
    f_a[:10] = np.nan  # ten rows of A failed: their triples are dropped for every parameter
    out = sobol_indices(f_a, f_b, f_ab, bootstrap_rows(1, n))
    assert [e["rows"] for e in out] == [n - 10, n - 10]
    # a linear function: S_i = c_i^2 / sum c^2 (uniform inputs of equal variance)
    assert out[0]["first_order"] == pytest.approx(1 / 1.01, abs=0.05)
    assert out[1]["first_order"] == pytest.approx(0.01 / 1.01, abs=0.02)
