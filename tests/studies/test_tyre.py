"""The tyre study (``ttwr-mj tyre``, :mod:`ttwr_mj.studies.tyre`): the slope fit against
synthetic power laws, the tables' rows, a tiny run end to end (the cycloid's first 0.3 s) and
bad input at the command line."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.cli import main
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import deviation
from ttwr_mj.core.trajectory import BASE_COLUMNS, Trajectory
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_scenario
from ttwr_mj.studies.tyre import (
    PUBLISHED,
    check_stiffer,
    cornering,
    fit_slope,
    ladder_rungs,
    with_tyres,
)
from ttwr_mj.studies.tyre.report import (
    cornering_rows,
    deviation_rows,
    onset_rows,
    slope_rows,
)

C = np.array([650.0, 1950.0, 6500.0, 19500.0])


def test_the_fit_returns_the_slope_of_an_exact_power_law() -> None:
    fit = fit_slope(C, 3e-3 * (C / 650.0) ** -1.0)
    # an exact power law: the slope to rounding, the interval of zero width (its residuals
    # are rounding, ~1e-16 of log values of order 10)
    assert fit["slope"] == pytest.approx(-1.0, abs=1e-12)
    assert fit["high"] - fit["low"] < 1e-9 and fit["points"] == 4


def test_the_interval_holds_the_true_slope_at_its_confidence() -> None:
    """500 noisy power laws of slope -0.8 (log-normal noise of 5 %): the 95 % interval holds
    the true slope in 95 % of them; 500 draws give a binomial standard deviation of
    1 %, so 0.95 +- 0.03 is three of them."""
    rng = np.random.default_rng(7)
    held = []
    for _ in range(500):
        dev = 1e-2 * C ** -0.8 * np.exp(rng.normal(0.0, 0.05, C.size))
        fit = fit_slope(C, dev)
        held.append(fit["low"] <= -0.8 <= fit["high"])
    assert abs(np.mean(held) - 0.95) < 0.03


@pytest.mark.parametrize("dev", [[1e-3, 5e-4], [1e-3, 0.0, 1e-4]])
def test_the_fit_needs_three_positive_points(dev: list[float]) -> None:
    with pytest.raises(ParameterError, match="three or more of each"):
        fit_slope(C[:len(dev)], dev)


def test_the_ladder_scales_both_stiffnesses_of_the_stiff_end() -> None:
    rungs = ladder_rungs([3.0, 10.0])
    assert list(rungs) == ["stiff", "stiff-x3", "stiff-x10"]
    stiff = PUBLISHED["stiff"]
    assert rungs["stiff-x10"] == {k: 10.0 * v for k, v in stiff.items()}
    assert check_stiffer([10.0, 3.0]) == [3.0, 10.0]


def test_the_tables_rows_carry_the_records_in_their_units() -> None:
    row = {"scenario": "circle", "rung": "defaults", "cornering_stiffness": 400.0,
           "longitudinal_stiffness": 600.0, "tractor_max_m": 6.3e-3, "trailer_max_m": 6.1e-3,
           "max_lateral_slip_mps": 1.1e-3, "max_longitudinal_slip_mps": 0.9e-3,
           "max_friction_use": 0.1, "status": "ok"}
    assert deviation_rows([row]) == [["circle", "defaults", 400.0, 600.0,
                                      pytest.approx(6.3), pytest.approx(6.1),
                                      pytest.approx(1.1), pytest.approx(0.9), 0.1, "ok"]]
    fit = {"scenario": "circle", "points": 4, "slope": -1.01, "low": -1.05, "high": -0.97,
           "trailer_slope": -0.99, "trailer_low": -1.02, "trailer_high": -0.96}
    assert slope_rows([fit]) == [["circle", 4, -1.01, "[-1.05, -0.97]", -0.99,
                                  "[-1.02, -0.96]"]]
    onset = {"scenario": "circle", "onset": 0.0590, "low": 0.0585, "high": 0.0595,
             "coulomb_estimate": 0.0615, "wheel": "tractor_right", "tolerance": 0.093}
    (o,) = onset_rows([onset])
    assert o[:5] == ["circle", 0.0590, "[0.0585, 0.0595]", 0.0615, "tractor_right"]
    assert o[5] == pytest.approx(100 * (0.0590 / 0.0615 - 1)) and o[6] == pytest.approx(9.3)
    turn = {"lateral_slip_mps": -1.1e-3, "lateral_slip_formula_mps": -1.0e-3,
            "slip_angle_rad": -2.2e-3, "slip_angle_formula_rad": -2.0e-3,
            "trailer_radius_m": 1.417, "trailer_radius_formula_m": 1.416}
    rows = cornering_rows(turn)
    assert rows[0][0].startswith("trailer's lateral slip")
    assert rows[0][1:] == [pytest.approx(-1.1), pytest.approx(-1.0), pytest.approx(0.1)]
    assert rows[2][1:3] == [1.417, 1.416]


ARGS = ["tyre", "--scenario", "cycloid", "--t-end", "0.3", "--ladder-t-end", "0.3",
        "--stiffer", "3,10", "--points", "3", "--rounds", "1"]


def test_a_tiny_study_writes_its_files_with_what_validate_measures(tmp_path) -> None:
    out = tmp_path / "tyre"
    assert main([*ARGS, "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"summary.json", "summary.md",
                                               "convergence.png"}
    summary = json.loads((out / "summary.json").read_text())
    assert summary["provenance"]["command"].startswith("ttwr-mj tyre")
    assert [r["rung"] for r in summary["deviation"]] == list(PUBLISHED)
    assert [r["rung"] for r in summary["ladder"]] == ["stiff", "stiff-x3", "stiff-x10"]
    (fit,) = summary["slopes"]
    assert fit["low"] <= fit["slope"] <= fit["high"] and summary["cornering"] is None
    # the batch's defaults rung against the scalar runs validate makes: the vectorised
    # controller interpolates its curvature table in another order (rounding, ~1e-12 m
    # measured on 0.05 mm)
    sc = replace(preset("cycloid"), t_end=0.3)
    scalar = deviation(run_scenario(sc, "analytic"),
                       run_scenario(with_tyres(sc, PUBLISHED["defaults"]), "tyre"))
    defaults = summary["deviation"][1]
    assert defaults["tractor_max_m"] == pytest.approx(scalar["tractor_max_m"], rel=1e-6)
    assert "| cycloid | defaults | 400 | 600 |" in (out / "summary.md").read_text()


@pytest.mark.parametrize("value", ["0.5,3", "3", "3,2000", "three"])
def test_a_bad_ladder_names_the_option_and_its_range(value: str, tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["tyre", "--stiffer", value, "--out", str(tmp_path / "t")])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert "--stiffer" in err
    if value != "three":
        assert "each in (1, 1000]" in err
    assert not (tmp_path / "t").exists()


def steady_circle(radius_q: float, lat_slip: float) -> Trajectory:
    """Two laps of a steady turn on the circle preset's circle: P on it at 0.5 m/s, Q on a
    circle of radius ``radius_q`` about its centre, the trailer wheels' lateral slip
    ``lat_slip`` [m/s]."""
    path = preset("circle").path
    (cx, cy), r, v = path.center, path.radius, 0.5
    angle = np.linspace(0.0, 4.0 * np.pi, 2001)
    n = angle.size
    data = {c: np.zeros(n) for c in BASE_COLUMNS}
    data.update(t=angle * r / v, x=cx + r * np.cos(angle), y=cy + r * np.sin(angle),
                x0=cx + radius_q * np.cos(angle - 0.5), y0=cy + radius_q * np.sin(angle - 0.5),
                v=np.full(n, v), omega=np.full(n, v / r), s=angle * r)
    data.update({f"lat_slip_trailer_{side}": np.full(n, lat_slip) for side in ("right", "left")})
    return Trajectory(data)


def test_the_cornering_check_is_the_linear_tyre_formula() -> None:
    """On the preset circle (R = sqrt 2 m, v0 = 0.5 m/s, omega = v0 / R, m_R = 6 + 2 x 2 kg,
    d = 0.2 m, a = 1 m, C_alpha = 400 N/rad) the formula of docs/tyre.md gives
    u = -m_R v0 omega (v0^2 - omega^2 d^2 / 4) / (2 C_alpha v0), evaluated here by hand."""
    sc = preset("circle")
    r = 2.0 ** 0.5
    omega = 0.5 / r
    u = -10.0 * 0.5 * omega * (0.25 - omega ** 2 * 0.01) / (2.0 * 400.0 * 0.5)
    turn = cornering(sc, steady_circle(r, 0.0), steady_circle(r + 3e-3, -1.2e-3))
    assert turn["v0_mps"] == pytest.approx(0.5, rel=1e-9)
    assert turn["lateral_slip_formula_mps"] == pytest.approx(u, rel=1e-9)
    assert u == pytest.approx(-1.0993e-3, rel=1e-4)  # docs/tyre.md's -1.10 mm/s
    assert turn["lateral_slip_mps"] == pytest.approx(-1.2e-3, rel=1e-12)
    assert turn["slip_angle_rad"] == pytest.approx(np.arctan(-1.2e-3 / 0.5), rel=1e-9)
    assert turn["trailer_radius_m"] == pytest.approx(r + 3e-3, rel=1e-9)
    assert turn["trailer_radius_formula_m"] == pytest.approx(r + 1.0 * abs(np.arctan(u / 0.5)),
                                                             rel=1e-9)
    with pytest.raises(ParameterError, match="is not on a circle"):
        cornering(preset("cycloid"), steady_circle(r, 0.0), steady_circle(r, 0.0))


@pytest.mark.parametrize(("option", "value", "valid"), [("--points", "1", ">= 2"),
                                                         ("--rounds", "0", ">= 1")])
def test_a_bad_onset_grid_is_refused_before_any_run(option: str, value: str, valid: str,
                                                    tmp_path, capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        main(["tyre", option, value, "--out", str(tmp_path / "t")])
    assert exit_.value.code == 2
    assert f"{option}) = {value} is out of range: must be an integer {valid}" in \
        capsys.readouterr().err
