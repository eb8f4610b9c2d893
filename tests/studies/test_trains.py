"""The optimal gear per hitch of a train (studies.optimal: TrainErrors, optimal_gears) and the
trains study (studies.trains.gears): the per-trailer error, the circle's exact answer, the
one-trailer case through the new path, bad input, and the study's verdicts and figure."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

import ttwr_mj.cli.optimal_mu
from ttwr_mj.cli import main
from ttwr_mj.core.curves import Circle
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import cross_track
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_scenario
from ttwr_mj.studies.optimal import (
    OptimalMu,
    TrainErrors,
    check_objective,
    combine,
    optimal_gears,
    trailer_error,
    trailer_error_at,
    with_gears,
    with_mu,
)
from ttwr_mj.studies.trains.gears import offsets, offsets_figure, verdicts


@pytest.fixture(scope="module")
def pair() -> tuple:
    """The cycloid's robot pulling two copies of its trailer, mu = 1/2 and 0 (one run)."""
    sc = with_gears(replace(preset("cycloid"), actuator="ideal"), [0.5, 0.0])
    return sc, run_scenario(sc)


def test_the_error_of_each_trailer_is_the_rms_of_its_own_axle_midpoint(pair) -> None:
    """Trailer 0's error is trailer_error's (the default), trailer 1's that of columns x1, y1:
    both against the RMS of cross_track computed here from the columns themselves."""
    sc, traj = pair
    assert traj.status == "ok"
    for k in (0, 1):
        xy = np.column_stack([traj[f"x{k}"], traj[f"y{k}"]])
        rms = float(np.sqrt(np.mean(cross_track(sc.path, xy) ** 2)))
        assert trailer_error(sc.path, traj, trailer=k) == rms
    assert trailer_error(sc.path, traj) == trailer_error(sc.path, traj, trailer=0)
    with pytest.raises(ParameterError, match=r"trailer_error\.trailer = 2 is out of range: "
                                             r"must be in \[0, 1\]"):
        trailer_error(sc.path, traj, trailer=2)


def test_one_trailer_through_the_train_path_is_the_one_trailer_error_bit_for_bit() -> None:
    """N = 1: with_gears is with_mu (the same scenario), and TrainErrors gives exactly
    trailer_error_at's number (the run the one-trailer optimum scores)."""
    sc = preset("cycloid")
    assert with_gears(sc, [0.3]) == with_mu(sc, 0.3)
    assert TrainErrors(sc)([0.3]) == (trailer_error_at(sc, 0.3),)


def test_the_command_at_one_trailer_is_the_one_trailer_search(monkeypatch, capsys) -> None:
    """--trailers 1 prints exactly what the command printed before it existed: the same
    code path (optimal_mu, then the paper's value), never the train's search."""
    found = OptimalMu(mu=0.49, error=1e-3, metric="rms", settle=0.0, scan_mu=(-8.0, 0.0, 0.9),
                      scan_error=(1.0, 0.1, 1.0), evaluations=7)
    monkeypatch.setattr(ttwr_mj.cli.optimal_mu, "optimal_mu", lambda *a, **k: found)
    monkeypatch.setattr(ttwr_mj.cli.optimal_mu, "trailer_error_at", lambda *a, **k: 2e-3)
    monkeypatch.setattr(ttwr_mj.cli.optimal_mu, "train_report", None)  # never reached
    printed = []
    for extra in ([], ["--trailers", "1"], ["--trailers", "1", "--objective", "max"]):
        assert main(["optimal-mu", "--scenario", "polynomial", *extra]) == 0
        printed.append(capsys.readouterr().out)
    assert "mu_opt = 0.49\n" in printed[0]
    assert printed[1] == printed[0] == printed[2]


@pytest.mark.parametrize("argv, message", [
    (["--trailers", "0"], "--trailers 0: optimal_gears.trailers = 0 is out of range: must be "
                          "an integer >= 1"),
    (["--trailers", "-3"], "--trailers -3: optimal_gears.trailers = -3 is out of range"),
    (["--objective", "foo"], "argument --objective: invalid choice: 'foo' (choose from 'sum', "
                             "'max')"),
    (["--trailers", "2", "--xatol", "0"], "--xatol 0.0 is out of range: must be > 0"),
])
def test_bad_train_options_name_the_value_and_the_range(argv, message, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["optimal-mu", *argv])
    assert exit_.value.code == 2
    assert message in capsys.readouterr().err


def test_bad_objective_and_start_raise_naming_them() -> None:
    with pytest.raises(ParameterError, match=r"optimal_gears\.objective = 'foo' is out of "
                                             r"range: must be one of sum, max"):
        check_objective("foo")
    with pytest.raises(ParameterError, match=r"optimal_gears\.start = \(0\.5, 0\.95\) is out "
                                             r"of range: must be at least one mu, each in "
                                             r"\[-8, 0\.9\]"):
        optimal_gears(TrainErrors(preset("cycloid")), (0.5, 0.95))
    assert combine([1.0, 3.0], "sum") == 4.0 and combine([1.0, 3.0], "max") == 3.0
    assert combine([1.0, math.inf], "sum") == math.inf


def test_the_optimum_of_a_chain_on_a_circle_is_one_half_on_every_hitch() -> None:
    """docs/model.md section 10: every mu_k = 1/2 (and a_k < 2R) puts every trailer on the
    tractor's circle, so the steady error is least there. A short, coarse circle (1.5 laps
    at twice the speed, 10 ms control period: about half a second a run) scored after its
    first lap; the search starts off 1/2 on both hitches.

    Tolerance: the search stops when its simplex lies within xatol of the best vertex on every
    hitch; an error with one minimum has it within that simplex's reach, xatol (+ spread,
    which is <= xatol when converged) of the result; the second xatol allows for the steady
    state's residue after one lap (the runs' error at 1/2 is 4.6 mm, not 0: the coarse
    control period moves the tractor), which may shift the minimum by less than that."""
    base = preset("circle")
    radius = base.path.radius
    sc = replace(base, path=Circle(radius, laps=1.5), t_end=40.0, speed_scale=2.0,
                 control_period=0.01, record_period=0.01)
    xatol = 0.02
    errors = TrainErrors(sc, "rms", settle=2.0 * math.pi * radius)
    opt = optimal_gears(errors, (0.37, 0.61), "sum", xatol=xatol, step=0.1)
    assert opt.converged and opt.spread <= xatol
    assert np.all(np.abs(np.array(opt.mu) - 0.5) <= 2.0 * xatol), opt
    assert opt.error <= combine(errors((0.37, 0.61)), "sum")
    assert opt.evaluations == errors.runs  # every vector the search asked was a new run


def record(mu, spread=0.005, xatol=0.02, error=1.0, half=2.0):
    return {"mu": mu, "spread": spread, "xatol": xatol, "error": error,
            "error_at": {"half": half}, "errors": [error] * len(mu)}


def test_verdicts_call_a_hitch_half_within_the_search_band_and_offsets_pick_the_last() -> None:
    gears = [{"scenario": "circle", "trailers": 2, "at": {},
              "objectives": {"sum": record([0.51, 0.3]), "max": {"mu": None}}}]
    v = verdicts(gears)
    assert v[0]["half_optimal"] == [True, False]  # 0.01 <= 0.025 < 0.2
    assert v[0]["band"] == pytest.approx(0.025)
    assert v[0]["gain_over_half"] == 0.5
    assert v[1]["half_optimal"] is None
    results = {"one_trailer": {"circle": {"error": 0.1}},
               "fixed": {("circle", 1): {"zero": [0.3], "half": [0.1],
                                         "tractor": {"zero": 1e-3, "half": 2e-3}},
                         ("circle", 2): {"zero": [0.3, 0.4], "half": [0.1, 0.2],
                                         "tractor": {"zero": 1e-3, "half": 2e-3}}},
               "gears": gears}
    rows = offsets(results)
    assert [(r["trailers"], r["mu_0"], r["mu_half"], r["optimum"]) for r in rows] == \
        [(1, 0.3, 0.1, 0.1), (2, 0.4, 0.2, 1.0)]
    fig = offsets_figure(rows)
    assert len(fig.axes) == 1 and len(fig.axes[0].lines) == 3


def test_the_trains_command_refuses_a_bad_worker_count_before_any_run(capsys, tmp_path) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["trains", "--workers", "0", "--out", str(tmp_path / "trains")])
    assert exit_.value.code == 2
    assert "--workers = 0 must be an integer >= 1" in capsys.readouterr().err
    assert not (tmp_path / "trains").exists()
