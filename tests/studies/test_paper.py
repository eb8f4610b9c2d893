"""The automatic mu and the data of the paper's figures, on small versions of each figure.

The optimiser is checked where the answer is known in closed form (a circle: mu = 1/2 for
every link shorter than the diameter), the figure data for shape, finiteness and range, and
the claims table for the rule that a failed run can never count as agreement.
"""

from __future__ import annotations

import copy
import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.optimize import brentq

from ttwr_mj.cli import main
from ttwr_mj.core.curves import Circle
from ttwr_mj.core.errors import ParameterError, PathError
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.trajectory import BASE_COLUMNS, Trajectory
from ttwr_mj.sim import engines
from ttwr_mj.sim.config import preset
from ttwr_mj.studies import optimal
from ttwr_mj.studies.optimal import check_settle, circle_mu, optimal_mu, scan_errors
from ttwr_mj.studies.paper import claims, figures, measures, plots, report
from ttwr_mj.studies.paper.figures import FIG7_LINK, FIG7_MU, grid_robots


def circle_run(radius: float, link: float):
    """Two laps at 1 m/s; the first lap (the transient from phi(0) = 0) is not scored."""
    sc = replace(preset("circle"), path=Circle(radius=radius, laps=2.0),
                 robot=RobotParams(link_length=link), speed_scale=2.0)
    return sc, 2.0 * math.pi * radius


# -- the circle: closed form and optimiser -------------------------------------------------


@pytest.mark.parametrize("link", [0.3, 1.0, 1.9])  # 1.9 m > R: the paper's a < R is not needed
def test_mu_one_half_puts_the_trailer_on_the_tractors_circle_for_any_link_below_2r(
        link: float) -> None:
    radius = math.sqrt(2.0)
    assert circle_mu(radius, link) == 0.5
    # The isosceles triangle centre-Q-P: 2 sin(phi/2) = a/R and R0 = R.
    phi, r0 = SlipFreeModel(RobotParams(link_length=link, mu=0.5)).circle_steady_state(radius)
    assert 2.0 * math.sin(phi / 2.0) == pytest.approx(link / radius, rel=1e-12)
    assert r0 == pytest.approx(radius, rel=1e-12)

    if link < radius:  # (for a > R small mu have no steady state at all)
        # And 1/2 is the only mu in (-2, 0.9) with R0 = R.
        def gap(mu: float) -> float:
            return SlipFreeModel(RobotParams(link_length=link, mu=mu)).circle_steady_state(
                radius)[1] - radius

        assert brentq(gap, -2.0, 0.9, xtol=1e-13) == pytest.approx(0.5, abs=1e-9)


def test_circle_mu_needs_a_chord_no_longer_than_the_diameter() -> None:
    with pytest.raises(ParameterError, match=r"link = 3.0 m must be in \(0, 2R\)"):
        circle_mu(1.5, 3.0)


@pytest.mark.parametrize("radius, link", [
    (1.0, 1.6),  # a > R: the paper's condition a < R fails, the exact one a < 2R holds
    pytest.param(math.sqrt(2.0), 1.0, marks=pytest.mark.slow),  # Fig. 9
])
def test_the_optimiser_finds_the_closed_form_mu_on_a_circle(radius: float, link: float) -> None:
    sc, lap = circle_run(radius, link)
    opt = optimal_mu(sc, "rms", scan=[0.0, 0.3, 0.6, 0.9], settle=lap)
    assert opt.mu == pytest.approx(circle_mu(radius, link), abs=2e-3)
    assert opt.error < 2e-3  # the trailer is on the circle to about a millimetre
    assert opt.error < min(opt.scan_error)


def test_the_optimiser_answers_with_the_error_it_was_asked_for() -> None:
    sc, _ = circle_run(1.0, 0.5)
    with pytest.raises(PathError, match=r"metric 'jr' \(Eq. 38\) needs a path that is a graph"):
        scan_errors(sc, [0.0, 0.5], "jr")
    with pytest.raises(ParameterError, match=r"metric = 'max' is not one of rms, jr"):
        scan_errors(sc, [0.0, 0.5], "max")
    with pytest.raises(ParameterError, match=r"at least 3 increasing values of mu, all < 1"):
        optimal_mu(sc, scan=[0.0, 0.5, 1.0])


def test_a_failed_run_scores_infinitely_badly() -> None:
    sc = replace(preset("circle"), path=Circle(radius=0.4, laps=2.0))  # singular for a = 1
    errors = scan_errors(sc, [0.5], "rms")
    assert errors.tolist() == [math.inf]


@pytest.mark.parametrize("settle", [math.nan, -1.0, math.inf, 26.66, 100.0])
def test_a_settle_point_off_the_path_is_refused_before_any_run(
        settle: float, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(optimal, "scan_errors", None)  # a run would fail the test
    sc = preset("circle")  # 26.657 m long
    with pytest.raises(ParameterError, match=rf"optimal_mu.settle = {settle!r} is out of "
                                             r"range: must be in \[0, 26.6573\) m"):
        optimal_mu(sc, settle=settle)
    assert check_settle(sc, 26.0) == 26.0


def test_a_run_that_ends_before_the_settle_point_scores_infinitely_badly() -> None:
    sc = replace(preset("circle"), t_end=1.0)  # 0.2 m of the 26.7 m path
    assert scan_errors(sc, [0.5], "rms", settle=20.0).tolist() == [math.inf]


@pytest.mark.parametrize(("mu", "edge"), [(-8.0, True), (-7.999, True), (0.0, False),
                                          (0.4975, False), (0.9, True)])
def test_an_optimum_at_either_end_of_the_scan_is_flagged(mu: float, edge: bool) -> None:
    """The refined mu decides, not the coarse scan's best point: ``optimal-mu --scenario
    circle --link 1 --scan 5`` has its best scan point at 0.9 and refines to 0.4975, inside."""
    opt = optimal.OptimalMu(mu=mu, error=0.01, metric="rms", settle=0.0,
                            scan_mu=(-8.0, -5.775, -3.55, -1.325, 0.9),
                            scan_error=(1.0, 1.0, 1.0, 0.6, 0.5), evaluations=3)
    assert opt.at_edge is edge


def test_the_optimiser_reports_its_progress_batch_by_batch(
        monkeypatch: pytest.MonkeyPatch) -> None:
    sc = replace(preset("circle"), t_end=1.0)
    done: list[int] = []
    errors = scan_errors(sc, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5], progress=done.append)
    assert done == [6]  # one batch: the slip-free engine's batch_size is 1024
    monkeypatch.setitem(engines._REGISTRY, "analytic",
                        replace(engines.get("analytic"), batch_size=4))  # batches of 4 and 2
    done.clear()
    assert scan_errors(sc, [0.0, 0.1, 0.2, 0.3, 0.4, 0.5], progress=done.append
                       ).tolist() == errors.tolist()  # the same runs, whatever the batch
    assert done == [4, 2]


def test_the_command_flags_an_edge_optimum_and_a_link_longer_than_the_diameter(
        monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture) -> None:
    import ttwr_mj.cli.optimal_mu as command

    at_edge = optimal.OptimalMu(mu=-8.0, error=0.47, metric="rms", settle=0.0,
                                scan_mu=(-8.0, 0.0, 0.9), scan_error=(0.47, 0.6, math.inf),
                                evaluations=3)
    monkeypatch.setattr(command, "optimal_mu", lambda *args, **kwargs: at_edge)
    monkeypatch.setattr(command, "trailer_error_at", lambda *args, **kwargs: math.inf)
    assert main(["optimal-mu", "--scenario", "circle", "--link", "3"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert out.startswith("note: a = 3 m >= 2R = 2.828 m: no mu puts the trailer on the "
                          "tractor's circle")  # before the work
    assert "mu_opt = -8 note: mu_opt is at the edge of the scan [-8, 0.9]" in out
    assert "at the paper's mu = 0.5: none (the run did not end ok)" in out
    assert out.endswith("closed form on a circle: none for a >= 2R")


def test_the_command_refuses_a_bad_settle_point_naming_the_option(
        capsys: pytest.CaptureFixture) -> None:
    with pytest.raises(SystemExit) as stop:
        main(["optimal-mu", "--scenario", "circle", "--settle", "nan"])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "error: --settle nan: optimal_mu.settle = nan is out of range" in err
    assert "Traceback" not in err


# -- helpers of the figure data ------------------------------------------------------------


def straight_trailer(x0: np.ndarray, offset: float) -> Trajectory:
    """A trailer moving along y = x / 2 + offset (heading atan(1/2))."""
    zero = np.zeros_like(x0)
    data = {c: zero.copy() for c in BASE_COLUMNS}
    data.update(x0=x0, y0=0.5 * x0 + offset, theta0=np.full_like(x0, math.atan(0.5)))
    return Trajectory(data=data)


def test_the_paper_window_extends_the_trailer_along_its_end_headings() -> None:
    # Samples only for x in [1, 2], window x in (0, 3]: on the line the extension is exact.
    x0 = np.linspace(1.0, 2.0, 11)
    assert figures.paper_window_jr(lambda x: 0.5 * x, straight_trailer(x0, 0.0), 30_000) \
        == pytest.approx(0.0, abs=1e-20)
    assert figures.paper_window_jr(lambda x: 0.5 * x, straight_trailer(x0, 0.1), 30_000) \
        == pytest.approx(30_000 * 0.01, rel=1e-9)


def test_grid_minimum_is_exact_for_a_parabola_and_ignores_failed_runs() -> None:
    mus = np.linspace(-1.0, 1.0, 9)
    errors = 3.0 * (mus - 0.37) ** 2 + 0.2
    assert figures.grid_minimum(mus, errors) == pytest.approx((0.37, 0.2), abs=1e-12)
    errors[0] = np.nan
    assert figures.grid_minimum(mus, errors) == pytest.approx((0.37, 0.2), abs=1e-12)
    assert figures.grid_minimum(mus, -mus) == (1.0, -1.0)  # at the end of the range


def test_signed_offset_is_positive_left_of_the_direction_of_travel() -> None:
    path = preset("cycloid").path
    s = np.array([1.0, 3.0, 6.0])
    heading = np.asarray(path.heading(s))
    left = np.column_stack([-np.sin(heading), np.cos(heading)])
    points = path.position(s)
    np.testing.assert_allclose(measures.signed_offset(path, points + 0.05 * left), 0.05,
                               atol=1e-9)
    np.testing.assert_allclose(measures.signed_offset(path, points - 0.05 * left), -0.05,
                               atol=1e-9)


# -- small versions of the figures --------------------------------------------------------


@pytest.fixture(scope="module")
def small_figs() -> dict:
    """Small versions of Fig. 4-7 and 9 and of the checks, analytic only."""
    return {
        "fig4": figures.tracking_figure("d2"),
        "fig5": figures.trailer_paths_figure(0.2, (0.0, 0.8, -4.0, -8.0)),
        "fig6": figures.trailer_paths_figure(0.4, (0.0, 0.8, -4.0, -5.6)),
        "fig7": figures.jr_grid_figure(mus=(-5.6, 0.0, 0.4, 0.6, 0.8), links=(0.2, 0.5),
                                     refine=()),
        "fig9": figures.circle_figure(),
        "checks": {"hitch_angle": figures.hitch_angle_check(mus=(0.0, -5.6), count=3),
                   "kinematic": figures.kinematic_check(links=(0.4,), mus=(-5.6, 0.0, 0.5))},
    }


def finite(values) -> bool:
    return bool(np.all(np.isfinite(np.asarray(values, dtype=float))))


def test_fig4_data_show_the_dynamic_target_holding_the_path_under_d2(small_figs) -> None:
    runs = small_figs["fig4"]["runs"]["analytic"]
    # d2's odometry drift 0.2 (1 - cos t) stops the dynamic run 12 cm short of the end
    assert runs["dynamic"]["status"] == "incomplete"
    for run in runs.values():
        assert run["status"] in ("ok", "incomplete")
        assert len(run["t"]) == len(run["yaw_error"]) == len(run["speed_error"])
        assert len(run["t"]) <= measures.MAX_POINTS + 1
        assert finite(run["yaw_error"]) and finite(run["speed_error"])
        assert finite(run["tractor"]["x"])
    # The speed error oscillates with the disturbance (period 2 pi s: measured 1.9 % longer,
    # the spectrum's resolution over a 20 s run; bound 6 %, 3.2x), bounded (measured
    # 0.073 m/s; bound 0.25, 3.4x), ...
    assert runs["dynamic"]["speed_error_period_s"] == pytest.approx(2 * math.pi, rel=0.06)
    assert runs["dynamic"]["speed_error_max_mps"] < 0.25
    # ... and only the static target lets the tractor leave the path (measured 2.3e-5 m
    # against 0.090 m; bound 1e-4, 4.3x).
    assert runs["dynamic"]["tractor_max_m"] < 1e-4
    assert runs["static"]["tractor_max_m"] > 3 * runs["dynamic"]["tractor_max_m"]


def test_fig5_6_data_put_each_trailer_on_its_side_of_the_cycloid(small_figs) -> None:
    short = small_figs["fig5"]["runs"]["analytic"]
    long = small_figs["fig6"]["runs"]["analytic"]
    assert set(short) == {"0", "0.8", "-4", "-8"}
    for run in [*short.values(), *long.values()]:
        assert run["status"] == "ok"
        assert finite(run["trailer"]["x"]) and finite(run["trailer"]["y"])
    # The cycloid turns right: mu = 0.8 > 1/2 puts the trailer outside (left), negative mu
    # inside (right), further the more negative (the text of Fig. 5).
    assert short["0.8"]["trailer_side_m"] > 0.0
    assert 0.0 > short["-4"]["trailer_side_m"] > short["-8"]["trailer_side_m"]
    assert long["-5.6"]["trailer_jr_m2"] > long["-4"]["trailer_jr_m2"] > long["0"]["trailer_jr_m2"]


def test_fig7_data_cover_the_grid_and_find_the_optimum_between_samples(small_figs) -> None:
    g = small_figs["fig7"]
    for key in ("jr_m2", "jr_paper_window_m2", "rms_m"):
        values = np.array(g[key], dtype=float)
        assert values.shape == (2, 5)
        assert finite(values) and np.all(values > 0.0)
        # One minimum, between the grid points 0.4 and 0.6, for each link length.
        assert all(0.4 < m < 0.6 for m in g[f"best_mu_{key}"])
    assert np.array(g["status"]).tolist() == [["ok"] * 5] * 2
    jr = np.array(g["jr_m2"])
    assert np.all(jr[1] > jr[0])  # longer link, larger error, for every mu of the grid


def test_fig9_data_match_the_closed_form_steady_state(small_figs) -> None:
    f = small_figs["fig9"]
    for mu in ("0", "0.5"):
        run = f["runs"]["analytic"][mu]
        # the last lap keeps what is left of the transient: measured 3.2e-7 m (mu = 0) and
        # 3.5e-10 m (mu = 1/2); bound 1e-6 (3.1x)
        assert run["circle"]["trailer_radius_m"] == pytest.approx(
            f["closed_form"][mu]["trailer_radius_m"], abs=1e-6)
    assert f["closed_form"]["0"]["trailer_radius_m"] == pytest.approx(1.0, abs=1e-12)
    # a = 1.8 m > R: measured 2.4e-8 m off sqrt(2); bound 1e-7 (4.1x)
    assert f["long_link"]["circle"]["trailer_radius_m"] == pytest.approx(math.sqrt(2), abs=1e-7)


def test_the_trailer_path_is_kinematics_only(small_figs) -> None:
    # J_r from integrating Eq. 10 along the exact curve (no controller, no dynamics, no speed
    # profile) equals the closed loop's for every run of Fig. 5 and 6: speed profile, masses
    # and gains do not move the trailer (they only move the tractor, which the controller
    # keeps on the curve to 2e-5 m). Measured differences: 0.06-0.55 % of J_r, 0.008 m^2 where
    # J_r is smallest (a = 0.2 m, mu = 0.8: 1.49 m^2); bound 0.5 % + 0.03 m^2 (3.2x to 5.3x).
    kin = figures.kinematic_check(links=(0.2, 0.4), mus=(-8.0, -5.6, -4.0, 0.0, 0.8))
    compared = 0
    for fig, link in (("fig5", kin["links"][0]), ("fig6", kin["links"][1])):
        for mu, jr in zip(kin["mus"], link["jr_m2"], strict=True):
            closed = small_figs[fig]["runs"]["analytic"].get(f"{mu:g}")
            if closed is not None:
                assert closed["trailer_jr_m2"] == pytest.approx(jr, rel=5e-3, abs=0.03), (fig, mu)
                compared += 1
    assert compared == 8
    assert 0.4 < small_figs["checks"]["kinematic"]["links"][0]["best_mu"] < 0.6


def test_the_hitch_angle_scan_includes_the_straight_start(small_figs) -> None:
    cases = small_figs["checks"]["hitch_angle"]["cases"]
    assert cases["0"]["phi0_rad"] == pytest.approx([-0.5, 0.0, 0.5])
    assert max(abs(p) for p in cases["-5.6"]["phi0_rad"]) * 5.6 == pytest.approx(1.2)
    for case in cases.values():
        assert case["best_jr_m2"] <= case["jr_at_zero_m2"]
        assert math.isfinite(case["jr_at_zero_m2"])
    # phi(0) = -0.5 rad at mu = 0 sends the trailer backwards first: no graph y(x), no J_r.
    assert cases["0"]["jr_m2"][0] is None


def test_claims_read_agree_disagree_or_na_and_a_failed_run_never_agrees(small_figs) -> None:
    rows = claims.claim_rows(small_figs, ["analytic"])
    by_claim = {r["claim"]: r for r in rows}
    assert by_claim["a = 0.2 m, mu = 0.8: the trailer deviates to the left"]["verdict"] \
        == "analytic: agree; mujoco: n/a; mujoco_motor: n/a"
    assert by_claim["a = 0.4 m: of the negative mu shown, -5.6 tracks best"]["verdict"] \
        .startswith("analytic: disagree")
    assert by_claim["polynomial, a = 1 m: minimum J_r at about mu = 0.6"]["analytic"] \
        == "n/a (not run)"
    # A MuJoCo column built from a run that diverged reads n/a, whatever its numbers say.
    figs = copy.deepcopy(small_figs)
    figs["fig5"]["runs"]["mujoco"] = copy.deepcopy(figs["fig5"]["runs"]["analytic"])
    figs["fig5"]["runs"]["mujoco"]["-8"]["status"] = "diverged"
    row = next(r for r in claims.claim_rows(figs, ["analytic", "mujoco"])
               if r["claim"].startswith("a = 0.2 m, mu = 0.8"))
    assert row["mujoco"] == "n/a (run failed (fig5 -8: diverged))"
    assert row["verdict"] == "analytic: agree; mujoco: n/a; mujoco_motor: n/a"
    # a physical regime is a result: a MuJoCo run that lost the path is judged
    figs["fig5"]["runs"]["mujoco"]["-8"]["status"] = "lost"
    row = next(r for r in claims.claim_rows(figs, ["analytic", "mujoco"])
               if r["claim"].startswith("a = 0.2 m, mu = 0.8"))
    assert row["verdict"] == "analytic: agree; mujoco: agree; mujoco_motor: n/a"


def test_reproduction_markdown_is_built_from_the_data(small_figs) -> None:
    meta = {"engines": ["analytic"], "mujoco": {"available": False, "reason": "test"},
            "command": "python scripts/reproduce_paper.py", "date": "today",
            "versions": {"ttwr_mj": "0.1.0"}}
    text = report.reproduction_markdown(small_figs, meta)
    assert ("| source | claim | paper | ours, analytic | ours, MuJoCo | ours, MuJoCo with "
            "motors | verdict | note |") in text
    assert "MuJoCo plant: not used (test)" in text
    j = small_figs["fig6"]["runs"]["analytic"]["-5.6"]["trailer_jr_m2"]
    assert f"J_r(-5.6) = {j:.4g}" in text
    assert "**Initial hitch angle.**" in text and "**J_r's window.**" in text


@pytest.mark.slow
def test_fig8_data_scan_mu_and_refine_the_optimum() -> None:
    f = figures.polynomial_figure(mus=(0.3, 0.5, 0.7))
    scan = f["scan"]
    assert finite(scan["jr_m2"]) and finite(scan["rms_m"])
    o = f["optimum"]
    # The independent reference: the minimum of J_r over mu of the trailer's kinematic path
    # (Eq. 10 integrated along the exact polynomial, no controller), the vertex of a parabola
    # on a 0.02 grid. Measured 0.49461 (closed loop) against 0.49492; bound 1e-3 (3.3x).
    kinematic = figures.kinematic_check(links=(1.0,), mus=np.linspace(0.40, 0.60, 11),
                                        scenario="polynomial")
    assert o["mu_opt"] == pytest.approx(kinematic["links"][0]["best_mu"], abs=1e-3)
    assert o["error_opt"] <= min(scan["jr_m2"])
    runs = f["runs"]["analytic"]
    assert runs["0"]["trailer_jr_m2"] > runs["opt"]["trailer_jr_m2"]


def test_grid_robots_run_a_major_and_cover_the_fig7_grid() -> None:
    robots = grid_robots(RobotParams(), FIG7_MU, FIG7_LINK)
    assert len(robots) == len(FIG7_MU) * len(FIG7_LINK) >= 41 * 31
    assert (robots[1].link_length, robots[1].mu) == (0.2, FIG7_MU[1])
    assert robots[len(FIG7_MU)].link_length == FIG7_LINK[1]
    for value in (0.0, 0.8, -4.0, -5.6, -8.0):  # the mu of Fig. 5 and 6 lie on the grid
        assert any(math.isclose(m, value, abs_tol=1e-12) for m in FIG7_MU)


def test_a_mujoco_curve_that_stops_early_says_why_on_the_plot() -> None:
    def run(status: str, message: str, t_end: float) -> dict:
        t = np.linspace(0.0, t_end, 5).tolist()
        return {"status": status, "message": message, "t": t, "yaw_error": t,
                "speed_error": t, "tractor": {"x": t, "y": t}}

    data = {"disturbance": "d1", "path": {"x": [0.0, 1.0], "y": [0.0, 1.0]}, "runs": {
        "analytic": {"dynamic": run("ok", "", 2.0), "static": run("ok", "", 1.4)},
        "mujoco": {"dynamic": run("ok", "", 2.0), "static": run(
            "diverged", "the robot left the ground at t = 0.784 s: height of P 0.1251 m",
            0.784)}}}
    fig = plots.draw(data=data, name="fig3")
    texts = [t.get_text() for t in fig.texts]
    assert "Stopped early: x: static (mujoco) diverged at t = 0.78 s: the robot left the " \
           "ground" in texts
    crosses = [line for ax in fig.axes for line in ax.lines if line.get_marker() == "x"]
    assert len(crosses) == 3  # the end of the stopped curve in each panel
    assert plots.stop_reason(data["runs"]["analytic"]["static"]) is None  # ended ok
