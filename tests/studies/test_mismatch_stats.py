"""Stories of the Monte Carlo's statistics that hold: an index whose interval is wide or whose
estimate is no share of a variance is flagged unresolved and ranks nothing; the design is
nested, so the indices of a smaller base sample come from the first rows of a larger one;
the failure probability is a curve against the path tolerance, read off the runs' recorded
peak offsets, with Wilson bands; the one-at-a-time runs spread one parameter and keep the
rest nominal.

No run is made but one short slip-free one: the records are synthetic where the numbers do
not need a plant.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.studies.mismatch.cases import (
    WIDEST_TOLERANCE,
    plan_monte_carlo,
    run_mismatch_cases,
    status_at,
    unit_design,
)
from ttwr_mj.studies.mismatch.report import UNRESOLVED, summary_markdown
from ttwr_mj.studies.mismatch.spreads import PARAMETERS
from ttwr_mj.studies.mismatch.stats import (
    OAT_COUNT,
    TOLERANCES,
    bootstrap_rows,
    failure_curve,
    index_convergence,
    rank_for_oat,
    resolved,
    sobol_indices,
    summarize,
    verdicts,
)

Z = 1.959963984540054  # the 97.5 % point of the normal distribution


def _wilson(k: int, n: int) -> list[float]:
    """The Wilson score interval in closed form (Wilson 1927)."""
    p = k / n
    centre = (p + Z * Z / (2 * n)) / (1 + Z * Z / n)
    half = Z / (1 + Z * Z / n) * math.sqrt(p * (1 - p) / n + Z * Z / (4 * n * n))
    return [max(0.0, centre - half), min(1.0, centre + half)]


def _record(config: dict, status: str, peak: float | None, tolerant: str | None,
            metric: float | None = None) -> dict:
    return {"config": config, "status": status, "message": "", "key": "k",
            "metrics": {"peak_offset_m": peak, "status_tolerant": tolerant,
                        "tractor_cross_track_max_m": metric},
            "versions": {"ttwr_mj": "test", "mujoco": "test"}}


# ---------------------------------------------------------------------------- unresolved
@pytest.mark.parametrize(("estimate", "ci", "expected"), [
    (0.5, [0.42, 0.6], True),
    (0.5, [0.4, 0.6], True),  # exactly 0.2 wide: resolved
    (0.5, [0.39, 0.61], False),  # 0.22 wide
    (1.43, [1.4, 1.46], False),  # narrow, but no share of a variance (issue 28's case)
    (1.05, [1.0, 1.1], True),
    (-0.06, [-0.07, -0.05], False),
    (None, None, None),  # no index: nothing to flag
])
def test_an_index_is_resolved_only_narrow_and_inside_the_unit_range(estimate, ci,
                                                                    expected) -> None:
    assert resolved(estimate, ci) is expected


def test_synthetic_indices_are_flagged_where_their_intervals_are_wide() -> None:
    # f = x1 + 0.1 x2 on 8 rows: the intervals of x1's indices are wide (measured 0.3 to
    # 0.9), on 1024 rows narrow (the bootstrap width falls as 1/sqrt(N): 8 to 1024 is 11x)
    flags = []
    for n in (8, 1024):
        a, b, ab = unit_design(2, n, seed=3)
        f_a, f_b, f_ab = (m[..., 0] + 0.1 * m[..., 1] for m in (a, b, ab))
        out = sobol_indices(f_a, f_b, f_ab, bootstrap_rows(3, n))
        for entry in out:
            for key in ("first_order", "total_order"):
                lo, hi = entry[f"{key}_ci"]
                assert entry[f"{key}_resolved"] is (hi - lo <= 0.2
                                                    and -0.05 <= entry[key] <= 1.05)
        flags.append(out[0]["total_order_resolved"])
    assert flags == [False, True]


# ---------------------------------------------------------------------------- nested design
def test_the_smaller_base_samples_cases_are_a_prefix_of_the_larger_ones() -> None:
    for small, large in ((16, 64), (20, 64), (32, 100)):  # powers of two or not
        a, b, ab = unit_design(5, small, seed=2)
        a2, b2, ab2 = unit_design(5, large, seed=2)
        np.testing.assert_array_equal(a, a2[:small])
        np.testing.assert_array_equal(b, b2[:small])
        np.testing.assert_array_equal(ab, ab2[:, :small])
    # the configurations (the cases' identities) of N = 4 are among those of N = 8: resume
    # skips them, and the index convergence reads them off the larger run
    small = plan_monte_carlo("cycloid", "analytic", 4, 7).configs()
    large = plan_monte_carlo("cycloid", "analytic", 8, 7).configs()
    assert all(c in large for c in small)


def test_the_index_convergence_of_a_rung_is_the_analysis_at_that_base_sample() -> None:
    # a linear output of link_length and mu: the rung N = 16 of a run of 32 equals the
    # analysis of a run of 16 with the same seed, and the largest rung the run's own
    large = plan_monte_carlo("cycloid", "analytic", 32, 4, convergence=[8, 16, 32])
    small = plan_monte_carlo("cycloid", "analytic", 16, 4)

    def records(plan) -> list[dict]:
        return [_record(c, "ok", 0.0, "ok", c["values"]["link_length"]
                        + 2.0 * c["values"]["mu"]) for c in plan.configs()]

    summary = summarize(large, records(large))
    conv = summary["index_convergence"]
    assert conv["rungs"] == [8, 16, 32]
    assert conv["by_rung"][-1]["indices"] == summary["sensitivity"]["indices"]
    assert conv["by_rung"][1]["indices"] == summarize(small, records(small))["sensitivity"][
        "indices"]
    assert index_convergence(large, records(large), [16]) ["by_rung"][0]["indices"] == \
        conv["by_rung"][1]["indices"]
    # resolved_from: the smallest rung from which no reported index is unresolved
    unresolved = [r["unresolved"] for r in conv["by_rung"]]
    since = conv["resolved_from"]
    if since is not None:
        assert all(u == 0 for r, u in zip(conv["rungs"], unresolved, strict=True) if r >= since)
    assert unresolved[-1] != 0 or since is not None
    with pytest.raises(ParameterError, match=r"--convergence 64 is out of range: must be an "
                                             r"integer in \[2, 32\]"):
        plan_monte_carlo("cycloid", "analytic", 32, 4, convergence=[64])


# ---------------------------------------------------------------------------- failure curve
def test_a_lost_run_finishes_at_a_tolerance_wider_than_its_peak_offset() -> None:
    assert status_at(0.1, "lost", 0.15, "slipped") == "lost"
    assert status_at(0.15, "lost", 0.15, "slipped") == "slipped"  # "more than": not lost
    assert status_at(0.2, "lost", 0.15, "incomplete") == "incomplete"
    assert status_at(0.05, "ok", 0.06, "ok") == "lost"  # a finished run is lost at 0.05
    assert status_at(0.5, "diverged", None, "diverged") == "diverged"  # stopped: kept
    assert status_at(0.5, "lost", 0.7, "lost") == "lost"
    with pytest.raises(ParameterError, match=r"tolerance 0.6 is out of range: must be in "
                                             r"\(0, 0.5\] m"):
        status_at(0.6, "ok", 0.0, "ok")


def test_the_failure_curve_has_wilson_bands_and_meets_the_statuses_at_their_tolerance() -> None:
    # 20 runs: 8 lost with peaks 0.111, 0.131, ..., 0.251, 2 diverged, 10 finished with peaks
    # 0.041, ..., 0.086 (one stalled, as the widest tolerance judges it)
    recs = [_record({}, "lost", 0.111 + 0.02 * k, "stalled" if k == 0 else "ok")
            for k in range(8)]
    recs += [_record({}, "diverged", None, "diverged")] * 2
    recs += [_record({}, "ok", 0.041 + 0.005 * k, "ok") for k in range(10)]
    curve = failure_curve(recs)
    assert curve["tolerance_m"] == list(TOLERANCES)
    assert TOLERANCES[0] == 0.05 and TOLERANCES[-1] == WIDEST_TOLERANCE == 0.5
    by = dict(zip(curve["tolerance_m"], curve["failed"], strict=True))
    assert by[0.1] == 10  # the statuses' own count: 8 lost and 2 diverged
    assert by[0.05] == 10 + 8  # the finished runs with peaks above 0.05 m (0.051 to 0.086)
    assert by[0.15] == 2 + 1 + 6  # 0.111 and 0.131 within it, the first stalled, 6 still off
    assert by[0.5] == 3  # the diverged and the stalled run
    assert all(x >= y for x, y in zip(curve["failed"][:-1], curve["failed"][1:], strict=True))
    for k, ci in zip(curve["failed"], curve["ci"], strict=True):
        assert ci == pytest.approx(_wilson(k, 20), abs=1e-12)


# ---------------------------------------------------------------------------- one at a time
def test_one_at_a_time_runs_spread_one_parameter_and_keep_the_rest_nominal() -> None:
    plan = plan_monte_carlo("cycloid", "analytic", 8, 1, oat=("mu", "link_length"))
    configs = plan.configs()
    nominal = configs[0]["values"]
    rows_a = {c["row"]: c["values"] for c in configs if c["design"] == "A"}
    oat = [c for c in configs if c["design"] == "OAT"]
    assert len(configs) == plan.runs == 1 + 8 * (len(plan.parameters) + 2 + 2)
    assert [c["parameter"] for c in oat] == ["mu"] * 8 + ["link_length"] * 8
    for c in oat:
        p = c["parameter"]
        assert c["values"][p] == rows_a[c["row"]][p]  # the value the Monte Carlo drew
        assert {k: v for k, v in c["values"].items() if k != p} == \
            {k: v for k, v in nominal.items() if k != p}
    with pytest.raises(ParameterError, match="--oat 'friction': must name each parameter"):
        plan_monte_carlo("cycloid", "analytic", 8, 1, oat=("friction",))
    with pytest.raises(ParameterError, match="--oat 'mu': must name each parameter once"):
        plan_monte_carlo("cycloid", "analytic", 8, 1, oat=("mu", "mu"))


def test_the_indices_rank_the_one_at_a_time_parameters_and_the_report_flags_the_rest() -> None:
    # a failure indicator decided by mu alone (runs fail where mu > 0) and a metric of
    # link_length, four parameters sampled: mu's total index of `failed` is 1, resolved at
    # N = 512 (its bootstrap interval is 0.25 wide at 256, 0.18 at 512, measured: a step
    # needs more rows than a smooth output) and mu is spread alone first
    keep = {"mu", "link_length", "track", "wheel_mass"}
    plan = plan_monte_carlo("cycloid", "analytic", 512, 2, spreads={
        name: 0.0 for name, par in PARAMETERS.items() if par.owner == "robot" and name not in keep})
    recs = []
    for c in plan.configs():
        lost = c["values"]["mu"] > 0.0
        recs.append(_record(c, "lost" if lost else "ok", 0.2 if lost else 0.01,
                            "ok", None if lost else c["values"]["link_length"]))
    summary = summarize(plan, recs)
    # the others have no effect on `failed` (their estimates are 0): only mu is spread alone
    assert rank_for_oat(summary) == ["mu"]
    sens = summary["sensitivity"]["indices"]
    entry = sens["mu"]["failed"]
    # the top OAT_COUNT by estimate, and any that ties with the last
    for name, value in (("wheel_mass", 0.3), ("track", 0.2), ("link_length", 0.2)):
        sens[name]["failed"] = {**entry, "total_order": value, "total_order_resolved": False}
    assert OAT_COUNT == 3 and rank_for_oat(summary) == ["mu", "wheel_mass", "track",
                                                        "link_length"]
    entry = summary["sensitivity"]["indices"]["mu"]["failed"]
    assert entry["total_order_resolved"] and entry["total_order"] == pytest.approx(1.0,
                                                                                   abs=0.1)
    assert summary["verdicts"]["mu"]["verdict"] == "breaks"
    # every index the summary calls unresolved is marked so in summary.md
    text = summary_markdown(summary, "test")
    loose = summary["sensitivity"]["unresolved"]
    assert text.count(UNRESOLVED) >= loose
    assert f"{loose} of the {summary['sensitivity']['reported']} reported indices" in text


def test_every_run_records_its_peak_offset_and_its_status_at_the_widest_tolerance() -> None:
    plan = plan_monte_carlo("cycloid", "analytic", 2, 0, sensitivity=False, t_end=1.0)
    for outcome in run_mismatch_cases(plan.configs()):
        m = outcome.metrics
        # a finished run: its peak offset is its largest cross-track error (the same
        # distance to the same path), and it stays finished at a wider tolerance
        assert m["peak_offset_m"] == pytest.approx(m["tractor_cross_track_max_m"], rel=1e-9)
        assert m["status_tolerant"] == str(outcome.status)


def _index(value: float, ci: tuple[float, float]) -> dict:
    return {"total_order": value, "total_order_ci": list(ci),
            "total_order_resolved": resolved(value, ci)}


def test_a_parameter_whose_failure_index_is_unresolved_gets_no_verdict_of_tolerance() -> None:
    # the MuJoCo cycloid at 256 base samples: the forward offset's total index of failed is
    # 0.82 [0.66, 1.01], too wide to resolve, while it alone fails 57 % of its runs: it must
    # not read "tolerated"; an unresolved index of a cross-track error spread under 1 cm
    # could change no verdict, and one of a wider error could
    summary = {
        "metrics": {"tractor_cross_track_max_m": {"q05": 0.010, "q95": 0.091},
                    "trailer_cross_track_max_m": {"q05": 0.0083, "q95": 0.0106}},
        "sensitivity": {"indices": {
            "tractor_com_x": {"failed": _index(0.82, (0.66, 1.01)),
                              "tractor_cross_track_max_m": _index(0.0, (0.0, 0.0)),
                              "trailer_cross_track_max_m": _index(0.0, (0.0, 0.0))},
            "link_length": {"failed": _index(0.0, (0.0, 0.0)),
                            "tractor_cross_track_max_m": _index(0.0, (0.0, 0.01)),
                            "trailer_cross_track_max_m": _index(0.5, (0.2, 0.8))},
            "track": {"failed": _index(0.0, (0.0, 0.0)),
                      "tractor_cross_track_max_m": _index(0.3, (0.0, 0.7)),
                      "trailer_cross_track_max_m": _index(0.0, (0.0, 0.0))},
            "mu": {"failed": _index(0.6, (0.5, 0.65)),
                   "tractor_cross_track_max_m": _index(0.3, (0.0, 0.7)),
                   "trailer_cross_track_max_m": _index(0.0, (0.0, 0.0))}}}}
    out = verdicts(summary)
    assert out["tractor_com_x"]["verdict"] == "unresolved"
    assert out["tractor_com_x"]["unresolved"] == ["failed"]
    assert out["link_length"]["verdict"] == "tolerated"  # its trailer error spans 2.3 mm
    assert out["track"]["verdict"] == "unresolved"  # the tractor's error spans 8 cm
    assert out["mu"]["verdict"] == "breaks"  # a resolved driver of failed decides
