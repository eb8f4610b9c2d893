"""The tyre plant as the engine ``tyre``: it runs a scenario through the runner and a batch
(batched equals scalar case by case), its settings come from a ``[tyre]`` section of a
scenario file (bad values named with their range), the regime judge reads its slip columns
as MuJoCo's, ``ttwr-mj simulate --engine tyre`` writes a trajectory, and registering it
leaves the records of every other scenario (and the default validation) as they were."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ttwr_mj.cli import main
from ttwr_mj.core.errors import ConfigError, ParameterError
from ttwr_mj.core.params import WHEELS
from ttwr_mj.core.regime import CRITERIA, slip_speeds
from ttwr_mj.core.trajectory import Status, Trajectory
from ttwr_mj.plants.tyre.params import TyreParams
from ttwr_mj.sim import engines
from ttwr_mj.sim.config import SCENARIO_DIR, load_scenario, preset
from ttwr_mj.sim.engines import TYRE
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.studies.mismatch.cases import CONTACT_METRICS, plan_monte_carlo
from ttwr_mj.studies.validation import (
    default_engines,
    scenario_figures,
    summary_markdown,
    validate_scenario,
)


def short(name: str = "polynomial", t_end: float = 1.0):
    return replace(preset(name), t_end=t_end)


def test_it_is_registered_with_contacts_patches_and_a_batch() -> None:
    assert "tyre" in engines.names() and engines.get("tyre") is TYRE
    caps = TYRE.capabilities
    assert caps.contacts and caps.patches and caps.batched and not caps.slip_free
    assert TYRE.settings_type is TyreParams and "law" not in TYRE.per_case


def test_a_run_has_the_contact_columns_and_its_settings_in_its_record() -> None:
    sc = short()
    traj = run_scenario(sc, "tyre")
    assert traj.status == Status.INCOMPLETE  # 1 s of the path
    mujoco_like = [f"{q}_{w}" for q in ("lat_slip", "long_slip", "load", "friction_use",
                                        "slip_power") for w in WHEELS]
    assert set(mujoco_like) <= set(traj.columns)
    assert traj.meta["engine"] == "tyre" and traj.meta["plant"]["tyre"] == TyreParams().to_dict()
    assert "tyre" not in traj.meta["scenario"]  # defaults: the record of every scenario stays
    stiff = sc.with_settings("tyre", cornering_stiffness=650.0)
    record = run_scenario(stiff, "tyre", t_end=0.1).meta["scenario"]["tyre"]
    assert record["friction"] == 1.0 and record["cornering_stiffness"] == 650.0
    assert sorted(run_scenario(sc, "analytic", t_end=0.1).meta["scenario"]) == sorted(
        traj.meta["scenario"])


def test_the_regime_judge_reads_its_slip_columns() -> None:
    sc = short("cycloid", 2.0)
    slippery = replace(sc, ground=replace(sc.ground, friction=0.1))
    traj = run_scenario(slippery, "tyre")
    speeds = slip_speeds(traj)
    assert speeds is not None and speeds.max() > CRITERIA.slip_speed
    assert traj.meta["regime"]["slip_speed_max_mps"] == pytest.approx(float(speeds.max()))
    assert traj.status in (Status.SLIPPED, Status.LOST, Status.INCOMPLETE)


def test_a_batch_equals_the_scalar_runs_case_by_case() -> None:
    sc = short(t_end=0.6)
    cases = [sc,
             replace(sc, robot=replace(sc.robot, mu=0.3), phi0=0.05,
                     ground=replace(sc.ground, friction=0.4)),
             sc.with_settings("tyre", cornering_stiffness=650.0, longitudinal_stiffness=250.0,
                              relaxation_length=0.02)]
    batch = run_batch(cases, "tyre")
    for case, mine in zip(cases, batch, strict=True):
        alone = run_scenario(case, "tyre")
        assert mine.status == alone.status and mine.columns == alone.columns
        for column in ("x", "y", "phi", "T_r", "lat_slip_trailer_left", "friction_use_"
                                                                         "tractor_right"):
            np.testing.assert_allclose(mine[column], alone[column], rtol=0, atol=1e-9)
    with pytest.raises(ParameterError, match=r"differs from 'polynomial' in more than .* "
                                             r"\(longitudinal_stiffness, .*gravity on tyre\)"):
        run_batch([sc, sc.with_settings("tyre", law="coulomb")], "tyre")


def write_with_tyre(tmp_path: Path, section: str) -> Path:
    file = tmp_path / "mine.toml"
    file.write_text((SCENARIO_DIR / "circle.toml").read_text() + f"\n[tyre]\n{section}\n")
    return file


def test_a_scenario_file_with_a_tyre_section_loads(tmp_path: Path) -> None:
    sc = load_scenario(write_with_tyre(tmp_path, "cornering_stiffness = 650.0\n"
                                                 "relaxation_length = 0.02\nlaw = 'brush'"))
    assert sc.settings_for("tyre") == TyreParams(cornering_stiffness=650.0,
                                                 relaxation_length=0.02)
    assert load_scenario(SCENARIO_DIR / "circle.toml").settings_for("tyre") == TyreParams()


@pytest.mark.parametrize(("section", "message"), [
    ("cornering_stiffness = -400.0", r"\[tyre\]: TyreParams\.cornering_stiffness = -400\.0 is "
                                     r"out of range: must be in \(0\.0, 1000000000\.0\]"),
    ("relaxation_length = 0.0", r"\[tyre\]: TyreParams\.relaxation_length = 0\.0 is out of "
                                r"range: must be in \(0\.0, 1\.0\]"),
    ("longitudinal_stiffness = nan", r"\[tyre\]: TyreParams\.longitudinal_stiffness = nan "
                                     r"must be a finite number"),
    ("law = 'pacejka'", r"\[tyre\]: TyreParams\.law = 'pacejka' is not one of brush, coulomb"),
    ("damping_ratio = 'high'", r"\[tyre\]\.damping_ratio: expected a number, got 'high'"),
    ("stiffness = 1.0", r"\[tyre\]\.stiffness: unknown key; did you mean"),
])
def test_bad_tyre_values_are_refused_naming_the_key_the_value_and_the_range(
        tmp_path: Path, section: str, message: str) -> None:
    with pytest.raises(ConfigError, match=message):
        load_scenario(write_with_tyre(tmp_path, section))


def test_a_caster_load_the_tractor_cannot_carry_is_refused_before_the_run(
        tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    file = write_with_tyre(tmp_path, "caster_load = 500.0")
    with pytest.raises(SystemExit):
        main(["simulate", "--config", str(file), "--engine", "tyre", "--out",
              str(tmp_path / "out")])
    assert "TyreParams.caster_load = 500.0 is out of range for this robot" in \
        capsys.readouterr().err


def test_simulate_on_the_tyre_engine_writes_a_trajectory(tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["simulate", "--engine", "tyre", "--scenario", "circle", "--t-end", "0.3",
                 "--friction", "0.5", "--out", str(out)]) == 0
    traj = Trajectory.load(out)
    assert traj.meta["engine"] == "tyre" and traj.meta["plant"]["friction"] == 0.5
    assert "lat_slip_trailer_right" in traj.columns and len(traj) > 10
    assert json.loads((out / "summary.json").read_text())["engine"] == "tyre"


def test_the_monte_carlo_on_it_spreads_friction_and_reports_the_contact_metrics() -> None:
    plan = plan_monte_carlo("cycloid", "tyre", 2, 0, sensitivity=False, t_end=1.0)
    assert "friction" in plan.parameters and "tractor_com_x" not in plan.parameters
    assert set(CONTACT_METRICS) <= set(plan.metrics)


def test_validate_still_runs_the_slip_free_plant_and_mujoco_by_default() -> None:
    assert default_engines() == ["analytic", "mujoco"]


def test_a_validation_against_the_tyre_plant_gives_its_deviation_on_its_row() -> None:
    sc = short("circle", 0.5)
    entry, runs = validate_scenario(sc, ["analytic", "tyre"])
    assert set(entry["deviation"]) == {"tractor_max_m", "trailer_max_m"}
    assert entry["max_gear_residual_rad"] is None  # the tyre plant's gear is exact
    assert set(scenario_figures(sc, runs)) == {"circle_paths.png", "circle_slip.png"}
    text = summary_markdown({"circle": entry})
    assert "between the analytic and the tyre paths" in text
    rows = [line for line in text.splitlines() if line.startswith("| circle | ")]
    value = f"{entry['deviation']['tractor_max_m']:.4g}"
    assert value in rows[1] and rows[1].startswith("| circle | tyre | ")  # the table's
    assert value not in rows[0]  # not on the analytic row


def test_the_ground_patches_reach_it() -> None:
    ice = replace(load_scenario(SCENARIO_DIR / "ice-patch.toml"), t_end=0.2)
    traj = run_scenario(ice, "tyre")
    assert [p["friction"] for p in traj.meta["plant"]["patches"]] == [
        p.friction for p in ice.ground.patches]
