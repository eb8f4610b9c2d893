"""Stories of the friction study: the breakdown criterion and its onset bracket, a case
rebuilt from its configuration, the LIST syntax of the command line, a sweep of a
scenario file, and a sweep of the ground patches' friction with the regime past the onset."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
from matplotlib.colors import to_rgb

from ttwr_mj.cli import main
from ttwr_mj.cli.args import parse_grid
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import MotorParams
from ttwr_mj.sim.config import SCENARIO_DIR
from ttwr_mj.studies.friction.cases import friction_configs, group_of, scenario_of
from ttwr_mj.studies.friction.onset import ONSET_SLIP_FACTOR, case_rows, onsets
from ttwr_mj.studies.friction.plots import heatmap_figure, slip_figure


def _record(friction: float, slip: float, *, status: str = "ok", deviation: float = 0.1,
            speed_scale: float = 1.0) -> dict:
    return {
        "key": f"{speed_scale}-{friction}", "status": status, "message": "",
        "config": {"scenario": "circle", "speed_scale": speed_scale, "friction": friction,
                   "patch_friction": None, "swept": "friction", "mu": 0.5, "link": 1.0,
                   "t_end": 60.0, "actuator": "motor"},
        "metrics": {"max_lateral_slip_mps": slip, "tractor_deviation_max_m": deviation,
                    "trailer_deviation_max_m": deviation, "floor_predicted_mps": 1e-4,
                    "mu_required": 0.04, "mu_required_lateral": 0.02,
                    "mu_required_wheel": "tractor_right", "mu_required_t_s": 1.0,
                    "mu_required_floor": 0.04, "mu_required_patches": None,
                    "peak_speed_mps": 0.5},
    }


def test_the_onset_is_bracketed_by_the_largest_breakdown_and_the_next_friction_up() -> None:
    records = [  # floor 1e-4 m/s: the smallest slip of the ok cases
        _record(0.01, 3e-2, status="diverged"),
        _record(0.02, ONSET_SLIP_FACTOR * 1.1e-4),  # just above the criterion
        _record(0.05, ONSET_SLIP_FACTOR * 0.9e-4),  # just below
        _record(0.1, 1.0e-4), _record(1.0, 1.05e-4),
        # speed 2: slip-free slip, but the path is 3 cm off its high-friction value at 0.1
        _record(0.05, 1e-4, speed_scale=2.0), _record(0.1, 1e-4, deviation=0.13, speed_scale=2.0),
        _record(1.0, 1e-4, speed_scale=2.0),
    ]
    rows = case_rows(records)
    assert [r["slip_free"] for r in rows] == [False, False, True, True, True, True, False, True]
    first, second = onsets(rows)
    assert first["bracket"] == [0.02, 0.05]
    assert first["measured"] == pytest.approx(math.sqrt(0.02 * 0.05))
    assert first["ratio"] == pytest.approx(math.sqrt(0.02 * 0.05) / 0.04)
    assert second["bracket"] == [0.1, 1.0]  # the largest breakdown sets it, not the first


def test_an_onset_outside_the_swept_range_is_open_ended() -> None:
    clean = case_rows([_record(0.1, 1e-4), _record(1.0, 1e-4)])
    assert onsets(clean)[0]["bracket"] == [None, 0.1]
    assert onsets(clean)[0]["measured"] is None
    # every case slips 20 x the documented floor: the plateau was never reached
    slipping = case_rows([_record(0.1, 3e-3), _record(1.0, 2e-3)])
    assert not any(r["slip_free"] for r in slipping)
    assert onsets(slipping)[0]["bracket"] == [1.0, None]


def test_a_case_configuration_names_its_full_setup_and_is_rebuilt_from_it() -> None:
    (config,) = friction_configs(["polynomial"], [0.2], [2.0], mu=0.3, t_end=5.0)
    assert {k: config[k] for k in ("scenario", "friction", "speed_scale", "mu", "t_end")} == \
        {"scenario": "polynomial", "friction": 0.2, "speed_scale": 2.0, "mu": 0.3, "t_end": 5.0}
    assert config["setup"]["mujoco"]["friction"] == 0.2
    sc = scenario_of(config)
    assert (sc.ground.friction, sc.speed_scale, sc.robot.mu, sc.duration) == (0.2, 2.0, 0.3, 2.5)
    config["setup"]["controller"]["lam"] = 99.0  # as if the preset changed since planning
    with pytest.raises(ParameterError, match="preset differs from the one the sweep was"):
        scenario_of(config)


@pytest.mark.parametrize(("text", "log", "expected"), [
    ("0.1,0.5,1", True, [0.1, 0.5, 1.0]),
    ("0.01:1:3", True, [0.01, 0.1, 1.0]),
    ("1:3:5", False, [1.0, 1.5, 2.0, 2.5, 3.0]),
    ("2", False, [2.0]),
])
def test_a_list_is_values_or_a_range_log_spaced_for_friction(text: str, log: bool,
                                                              expected: list) -> None:
    assert parse_grid(text, "--x", log=log) == pytest.approx(expected)


@pytest.mark.parametrize(("text", "match"), [
    ("", "--x is empty"),
    ("0.1,a", "is not a LIST"),
    ("0:1:3", "log-spaced range needs START and STOP > 0"),
    ("0.1:1", "a range is START:STOP:N"),
    ("0.1:1:0", r"N = '0' must be an integer in \[1, 1e\+06\]"),
])
def test_a_bad_list_is_rejected_naming_the_option(text: str, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        parse_grid(text, "--x", log=True)


def test_a_sweep_can_take_a_scenario_file(tmp_path: Path) -> None:
    file = tmp_path / "wide.toml"
    file.write_text('name = "wide"\n[robot]\ntrack = 0.3\n[path]\nkind = "circle"\n'
                    'radius = 2.0\n[speed]\nkind = "ramp_cruise"\n')
    configs = friction_configs([str(file)], [0.1, 1.0], [1.0])
    assert [c["scenario"] for c in configs] == ["wide", "wide"]
    sc = scenario_of(configs[1])
    assert (sc.name, sc.robot.track, sc.ground.friction) == ("wide", 0.3, 1.0)


def test_a_patch_friction_sweep_varies_the_patches_and_keeps_the_floor() -> None:
    ice = str(SCENARIO_DIR / "ice-patch.toml")
    configs = friction_configs([ice], None, [1.0], patch_frictions=[0.02, 0.5])
    assert [(c["swept"], c["friction"], c["patch_friction"]) for c in configs] == \
        [("patch_friction", 1.0, 0.02), ("patch_friction", 1.0, 0.5)]
    assert group_of(configs[0]) == group_of(configs[1])  # one batch, one onset group
    assert scenario_of(configs[0]).ground.patches[0].friction == 0.02
    with pytest.raises(ParameterError, match="scenario 'circle' has no ground patches"):
        friction_configs(["circle"], None, [1.0], patch_frictions=[0.1])
    with pytest.raises(ParameterError, match=r"GroundPatch\.friction = 0\.0 is out of range"):
        friction_configs([ice], None, [1.0], patch_frictions=[0.0])


@pytest.mark.slow
def test_a_patch_sweep_reports_the_regime_past_the_onset(tmp_path: Path) -> None:
    out = tmp_path / "patch"
    code = main(["sweep", "--config", str(SCENARIO_DIR / "ice-patch.toml"),
                 "--patch-friction", "0.02,1", "--speed-scale", "1", "--workers", "1",
                 "--members", "4", "--out", str(out)])
    assert code == 0
    with (out / "cases.csv").open() as fh:
        rows = list(csv.DictReader(fh))
    grid = [r for r in rows if r["stage"] == "grid"]
    assert [float(r["patch_friction"]) for r in grid] == [0.02, 1.0]
    ice, dry = grid
    # past the onset on ice: it skids and finishes, loses the path, or stops short of the goal
    # (stalled: the skid cost progress the odometry counted)
    assert ice["status"] in ("slipped", "lost", "stalled") and dry["status"] == "ok"
    # past the onset an ensemble, below it one run
    assert (int(ice["ensemble_runs"]), int(dry["ensemble_runs"])) == (4, 1)
    ensembles = json.loads((out / "ensembles.json").read_text())["cases"]
    assert [e["config"]["patch_friction"] for e in ensembles] == [0.02]
    assert sum(v["count"] for v in ensembles[0]["statuses"].values()) == 4
    # on ice the wheels slide on the patch: time, distance and energy of the slip
    assert float(ice["slip_time_s"]) > 0.1 and float(dry["slip_time_s"]) == 0.0
    # measured 12.8 J against 0.024 J (the dry patch's creep, |F_t| |u| bounds it from above)
    assert float(ice["slip_energy_j"]) > 20 * float(dry["slip_energy_j"])
    # measured 10.8 cm against 0.62 mm
    assert float(ice["tractor_off_path_max_m"]) > 10 * float(dry["tractor_off_path_max_m"])
    assert float(ice["spin_max_rps"]) <= 1.01 * MotorParams().no_load_speed
    onset = json.loads((out / "onset.json").read_text())["onsets"]
    assert [o["swept"] for o in onset] == ["patch_friction"]
    # the grid's bracket [0.02, 1] narrowed by the refinement to at most 2 % in friction
    lo, hi = onset[0]["bracket"]
    assert 0.02 <= lo < hi <= 1.0 and hi / lo - 1.0 <= 0.02 * (1 + 1e-9)
    assert 0.0 < onset[0]["predicted"] < 0.5  # the demand on the patch, not at the start
    # and it lies just below the Coulomb estimate for the wheels on the patch, as the bare
    # floor's onsets do (0.95 to 0.99 of theirs, results/friction/onset.json: the estimate
    # neglects the load transfer); the full sweep (regenerate step ice-patch) measured 0.975
    # on model 0.4.1. On model 0.4.0's box mats the wheels slipped at the patch's 60 um edge
    # up to a patch friction of about 0.55, and the criterion put the onset there
    # (models/README.md step 17)
    assert 0.9 < (lo * hi) ** 0.5 / onset[0]["predicted"] <= 1.0
    assert onset[0]["limit"] == "friction"
    assert (out / "regime_ice-patch.png").stat().st_size > 1000


def test_a_case_that_failed_at_once_is_not_drawn_as_the_least_slip() -> None:
    """A run stopped within milliseconds has almost no slip: drawn on the curve it would read
    as the best case. It is left out of the curves and crossed along the top instead."""
    records = [_record(0.01, 1e-9, status="diverged"), _record(0.1, 3e-3),
               _record(1.0, 2e-4)]
    rows = case_rows(records)
    found = onsets(rows)
    fig = slip_figure(rows, found, "circle")
    slip_axes = fig.axes[0]
    curve = next(line for line in slip_axes.lines if line.get_label() == "speed x1")
    assert list(curve.get_xdata()) == [0.1, 1.0]
    assert min(curve.get_ydata()) == 2e-4
    crosses = [line for line in slip_axes.lines if line.get_marker() == "x"]
    assert [list(c.get_xdata()) for c in crosses] == [[0.01]]
    assert crosses[0].get_ydata()[0] > 0.5  # in axes coordinates: along the top
    assert "x along the top = stopped early" in slip_axes.get_title()


def test_the_heat_maps_measured_onset_and_coulomb_estimate_look_different() -> None:
    rows = case_rows([_record(0.01, 1e-1), _record(0.1, 3e-3), _record(1.0, 2e-4)])
    fig = heatmap_figure(rows, onsets(rows), ["circle"])
    lines = {line.get_label(): line for line in fig.axes[0].lines}
    measured, predicted = lines["measured onset"], lines["Coulomb estimate"]
    assert measured.get_marker() != predicted.get_marker()
    assert measured.get_linestyle() != predicted.get_linestyle()
    assert to_rgb(measured.get_color()) != to_rgb(predicted.get_color())


def test_a_sweep_whose_every_case_stopped_early_still_has_its_slip_figure(tmp_path: Path) -> None:
    rows = case_rows([_record(0.01, 1e-9, status="diverged"),
                      _record(0.1, 2e-9, status="diverged")])
    fig = slip_figure(rows, onsets(rows), "circle")
    fig.savefig(tmp_path / "slip.png")  # a log axis without data would raise here
    assert "no case ran its course" in [t.get_text() for t in fig.axes[0].texts]


def test_the_summary_counts_the_cases_by_how_they_ended_not_by_their_numbers():
    """Two cases lost 1.2 m and 10.3 m off are two of one kind; a slip is another."""
    from ttwr_mj.studies.friction.report import _observations

    def row(status, message, speed_scale=1.0):
        return {"slip_free": False, "status": status, "message": message,
                "speed_scale": speed_scale, "max_longitudinal_slip_mps": 1.0,
                "verdict": status, "ensemble_runs": 1, "p_lost": float("nan")}

    rows = [row("lost", "the tractor left the path: 1.2 m off at t = 2.1 s"),
            row("lost", "the tractor left the path: 10.3 m off at t = 4 s"),
            row("slipped", "wheels slipped for 0.1 s (up to 0.788 m/s, criterion 0.01 m/s)")]
    text = "\n".join(_observations({"onsets": []}, rows))
    assert ("3 of 3 cases left the slip-free regime: 2 lost (the tractor left the path); "
            "1 slipped (wheels slipped).") in text


def test_onset_json_counts_how_the_cases_ended_at_each_speed_scale():
    from ttwr_mj.studies.friction.onset import status_table

    # a case past the onset counts under its ensemble's verdict, not its member 0's status
    rows = [{"speed_scale": 1.0, "status": "ok", "slip_free": True, "verdict": "ok",
             "ensemble_runs": 1},
            {"speed_scale": 1.0, "status": "slipped", "slip_free": False, "verdict": "lost",
             "ensemble_runs": 44},
            {"speed_scale": 1.0, "status": "lost", "slip_free": False, "verdict": "mixed",
             "ensemble_runs": 44},
            {"speed_scale": 1.0, "status": "lost", "slip_free": False, "verdict": "lost",
             "ensemble_runs": 1, "stage": "refine"},  # the onset's refinement: not counted
            {"speed_scale": 2.0, "status": "diverged", "slip_free": False,
             "verdict": "diverged", "ensemble_runs": 1}]
    one, two = status_table(rows)
    assert (one["speed_scale"], one["cases"], one["slip_free"]) == (1.0, 3, 1)
    assert (one["ok"], one["lost"], one["slipped"], one["mixed"], one["ensembles"]) == (
        1, 1, 0, 1, 2)
    assert (two["cases"], two["diverged"], two["ok"]) == (1, 1, 0)


def test_the_refinement_narrows_a_bracket_to_2_percent_in_passes_of_at_most_15_runs() -> None:
    from ttwr_mj.studies.friction.onset import REFINE_POINTS, refinement

    def twin_rolled(rec: dict) -> dict:
        rec["metrics"]["twin_status"] = "ok"
        return rec

    records = [twin_rolled(_record(f, s)) for f, s in
               ((0.02, 1e-2), (0.05, 1e-2), (0.1, 1e-4), (1.0, 1e-4))]
    [(row, values)] = refinement(case_rows(records))
    assert row["friction"] == 0.02  # a row of the group (its first)
    # the bracket [0.05, 0.1]: (0.1 / 0.05)^(1 / (n + 1)) <= 1.02 needs n = 35; a pass takes 15
    assert len(values) == REFINE_POINTS
    assert 0.05 < min(values) and max(values) < 0.1 and values == sorted(values)
    ratios = np.array(values[1:]) / np.array(values[:-1])
    np.testing.assert_allclose(ratios, 2.0 ** (1 / 16), rtol=1e-5)
    # a narrow bracket gets just the runs it needs; a closed one, and a group whose slip-free
    # twin fails (the motors' limit), none
    narrow = [twin_rolled(_record(f, s)) for f, s in ((0.05, 1e-2), (0.052, 1e-4))]
    [(_, few)] = refinement(case_rows(narrow))
    assert len(few) == 1
    done = [twin_rolled(_record(f, s)) for f, s in ((0.05, 1e-2), (0.0505, 1e-4))]
    assert refinement(case_rows(done)) == []
    assert refinement(case_rows([_record(f, s) for f, s in ((0.05, 1e-2), (0.1, 1e-4))])) == []


def test_a_patch_the_runs_never_reach_is_said_so_not_read_as_a_demand_at_t_0() -> None:
    # issue 29 row 7: a 2 s run of the ice patch never reaches the patch: the demand on it is
    # unknown (NaN), and the table says why instead of "reached at t = 0.00 s"
    from ttwr_mj.studies.friction.report import onset_table

    entry = {"scenario": "ice-patch", "speed_scale": 1.0, "peak_speed_mps": 0.5,
             "bracket": [None, 0.01], "measured": None, "predicted": math.nan,
             "predicted_lateral": math.nan, "predicted_wheel": "tractor_left",
             "predicted_t_s": 0.0, "ratio": None, "limit": "friction"}
    table = onset_table({"onsets": [entry]})
    assert "never: the runs end before any wheel is on the swept ground" in table
    assert "t = 0.00 s" not in table


def test_a_run_cut_short_while_it_rolled_counts_as_slip_free() -> None:
    # issue 29 row 7: the README's `sweep --t-end 8` on the circle ends every case
    # `incomplete`; slip is judged on what was run, so friction 1 (slip at the floor) is
    # slip-free and 0.05 (slipping) is not, and the onset lies between them
    def cut(friction: float, slip: float) -> dict:
        rec = _record(friction, slip, status="incomplete")
        rec["metrics"]["twin_status"] = "incomplete"
        return rec

    rows = case_rows([cut(0.05, 0.11), cut(1.0, 1.7e-4)])
    assert [r["slip_free"] for r in rows] == [False, True]
    [onset] = onsets(rows)
    assert onset["bracket"] == [0.05, 1.0] and onset["limit"] == "friction"


def test_a_sweep_of_a_train_builds_n_copies_of_the_trailer_and_its_own_groups(
        tmp_path: Path) -> None:
    configs = friction_configs(["circle"], [0.1, 1.0], [1.0], mu=0.4, trailers=3)
    sc = scenario_of(configs[0])
    own = sc.robot.topology.trailers[0]
    assert own.mu == 0.4 and sc.trailers == (own, own)  # --mu sets every trailer
    assert len(sc.topology.trailers) == 3 and len(configs[0]["setup"]["trailers"]) == 2
    assert configs[0]["trailers"] == 3
    assert group_of(configs[0]) == group_of(configs[1])  # one batch, one onset
    one = friction_configs(["circle"], [0.1], [1.0], mu=0.4)
    # a sweep without --trailers keeps today's configurations (their keys and groups)
    assert "trailers" not in one[0] and group_of(one[0]) != group_of(configs[0])
    assert group_of(one[0])[-1] == "friction"
    with pytest.raises(ParameterError, match=r"^sweep\.trailers = 0 .*an integer >= 1"):
        friction_configs(["circle"], [0.1], [1.0], trailers=0)
    file = tmp_path / "train.toml"
    file.write_text('name = "train"\n[path]\nkind = "circle"\nradius = 2.0\n'
                    '[speed]\nkind = "ramp_cruise"\n[[trailers]]\nlink_length = 0.5\n')
    assert len(scenario_of(friction_configs([str(file)], [0.1], [1.0])[0]).trailers) == 1
    with pytest.raises(ParameterError, match=r"sweep\.trailers = 2 .*own \[\[trailers\]\]"):
        friction_configs([str(file)], [0.1], [1.0], trailers=2)
