"""The engine registry: a toy plant registered here, and nowhere in the package, runs through
the runner, a batch, the scenario files and the Monte Carlo, and the studies follow its
capabilities (no contact metrics, no MuJoCo-only spreads, no batched plant: case by case),
not its name. A toy with contacts but no patches refuses a ground with patches."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from ttwr_mj.core.errors import ConfigError, ParameterError
from ttwr_mj.plants.analytic import AnalyticPlant
from ttwr_mj.sim import engines
from ttwr_mj.sim.config import SCENARIO_DIR, load_scenario, preset, scenario_file
from ttwr_mj.sim.engines import Capabilities, Engine
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.mismatch.cases import (
    CONTACT_METRICS,
    TRACKING_METRICS,
    plan_monte_carlo,
    run_mismatch_cases,
    sweep_of,
)
from ttwr_mj.studies.mismatch.stats import summarize

TOY = "toy"
TOY_CAPABILITIES = Capabilities(contacts=False, patches=False, batched=False, slip_free=True)


@dataclass(frozen=True)
class ToySettings:
    """The toy's one setting: a factor on the torques it is given (1: the analytic plant)."""

    torque_scale: float = 1.0


class ToyPlant(AnalyticPlant):
    """A kinematic plant of its own: the slip-free plant with its torques scaled."""

    def __init__(self, scenario: Scenario) -> None:
        super().__init__(scenario.robot, control_period=scenario.control_period,
                         motor=scenario.drive)
        self.scale = scenario.settings_for(TOY).torque_scale

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> Any:
        return super().advance(self.scale * torque_right, self.scale * torque_left,
                               record_next)

    def meta(self) -> dict[str, Any]:
        return {**super().meta(), "plant": TOY, "torque_scale": self.scale}


@pytest.fixture
def toy() -> Iterator[Engine]:
    engine = engines.register(Engine(TOY, TOY_CAPABILITIES, make=ToyPlant,
                                     settings_type=ToySettings))
    yield engine
    engines.unregister(TOY)


def test_the_toy_runs_as_the_analytic_plant_does_and_is_named_in_its_record(toy) -> None:
    sc = replace(preset("cycloid"), t_end=2.0)
    mine, theirs = run_scenario(sc, TOY), run_scenario(sc, "analytic")
    for column in ("x", "y", "phi", "T_r", "T_l"):
        np.testing.assert_array_equal(mine[column], theirs[column])
    assert mine.meta["engine"] == TOY and mine.meta["plant"]["plant"] == TOY
    assert mine.meta["scenario"][TOY] == {"torque_scale": 1.0}  # no contacts: no friction
    assert TOY in engines.names() and engines.get(TOY).capabilities == TOY_CAPABILITIES


def test_its_settings_are_keyed_by_its_name_and_act(toy) -> None:
    sc = replace(preset("cycloid"), t_end=1.0)
    weak = sc.with_settings(TOY, torque_scale=0.5)
    assert weak.settings_for(TOY) == ToySettings(0.5) and sc.settings_for(TOY) == ToySettings()
    assert not np.array_equal(run_scenario(weak, TOY)["v"], run_scenario(sc, TOY)["v"])
    with pytest.raises(ParameterError, match=r"settings\['toy'\] = 1.0 is not the toy "
                                             r"engine's settings \(ToySettings\)"):
        replace(sc, settings={TOY: 1.0})


def test_a_scenario_file_has_a_section_of_its_settings(toy, tmp_path: Path) -> None:
    file = tmp_path / "mine.toml"
    file.write_text((SCENARIO_DIR / "circle.toml").read_text() + "\n[toy]\ntorque_scale = 2.0\n")
    assert load_scenario(file).settings_for(TOY) == ToySettings(2.0)
    file.write_text((SCENARIO_DIR / "circle.toml").read_text() + "\n[toy]\ntorque = 2.0\n")
    with pytest.raises(ConfigError, match=r"\[toy\]\.torque: unknown key; did you mean "
                                          r"'torque_scale'\?"):
        load_scenario(file)


def test_a_batch_on_an_engine_without_a_batched_plant_runs_case_by_case(toy) -> None:
    sc = replace(preset("cycloid"), t_end=1.0)
    cases = [sc, replace(sc, robot=replace(sc.robot, mu=0.2), phi0=0.1)]
    batch = run_batch(cases, TOY, controller_robot=sc.robot, offsets=[[0.01, 0, 0, 0]] * 2)
    for traj, case in zip(batch, cases, strict=True):
        assert traj.meta["engine"] == TOY and traj.meta["start_offset"] == [0.01, 0, 0, 0]
        assert traj.meta["controller_robot"] == sc.robot.to_dict()
        assert traj.meta["scenario"]["robot"] == case.robot.to_dict()
    analytic = run_batch(cases, "analytic", controller_robot=sc.robot,
                         offsets=[[0.01, 0, 0, 0]] * 2)
    for mine, theirs in zip(batch, analytic, strict=True):  # the vectorised controller
        np.testing.assert_allclose(mine["x"], theirs["x"], rtol=0, atol=1e-12)
    with pytest.raises(ParameterError, match="engine = 'toy' has no batched plant"):
        engines.make_batch(cases, TOY)


def test_the_monte_carlo_follows_its_capabilities(toy) -> None:
    # no contacts: the tracking metrics only, and no friction or MuJoCo setting to sample
    plan = plan_monte_carlo("cycloid", TOY, 2, 0, sensitivity=False, t_end=1.0)
    assert plan.metrics == TRACKING_METRICS and not set(CONTACT_METRICS) & set(plan.metrics)
    assert not {"friction", "tractor_com_x", "tractor_com_y"} & set(plan.parameters)
    with pytest.raises(ParameterError, match=r"spread of 'friction': the toy engine has no "
                                             r"such parameter \(only plants with contacts"):
        plan_monte_carlo("cycloid", TOY, 2, 0, spreads={"friction": (0.3, 1.0)})
    with pytest.raises(ParameterError, match=r"spread of 'tractor_com_x': the toy engine has "
                                             r"no such parameter \(only the mujoco settings"):
        plan_monte_carlo("cycloid", TOY, 2, 0, spreads={"tractor_com_x": 0.01})
    # the case function the sweep calls, in process (its workers import the package anew)
    sweep = sweep_of(TOY)
    assert sweep.run is run_mismatch_cases and sweep.batch_size >= 1
    outcomes = sweep.run(plan.configs())
    records = [{"config": c, "status": str(o.status), "message": o.message,
                "metrics": dict(o.metrics), "key": f"k{i}", "versions": {}}
               for i, (c, o) in enumerate(zip(plan.configs(), outcomes, strict=True))]
    summary = summarize(plan, records)
    assert set(summary["metrics"]) == set(TRACKING_METRICS)
    assert all(set(o.metrics) == {"t_end_s", "s_end_m", "peak_offset_m", "status_tolerant",
                                  *TRACKING_METRICS} for o in outcomes)


def test_a_plant_with_contacts_but_no_patches_refuses_a_ground_with_patches(toy) -> None:
    flat = engines.register(Engine(
        "flat", Capabilities(contacts=True, patches=False, batched=False, slip_free=False),
        make=ToyPlant))
    try:
        ice = replace(load_scenario(scenario_file("ice-patch")), t_end=0.5)
        with pytest.raises(ParameterError, match=r"Scenario\('ice-patch'\)\.ground\.patches: "
                                                 r"the flat engine has no ground patches \(1 "
                                                 r"given; engines with patches: mujoco, tyre\)"):
            run_scenario(ice, flat.name)
        bare = replace(ice, ground=replace(ice.ground, patches=()))
        assert engines.check_scenario(bare, flat.name) is bare
        # the slip-free plants ignore the ground, patches and all
        assert run_scenario(ice, TOY).status == run_scenario(ice, "analytic").status
    finally:
        engines.unregister(flat.name)


def test_unknown_names_and_bad_engines_are_refused_with_the_registered_names() -> None:
    with pytest.raises(ParameterError, match=r"engine = 'pacejka' is not one of analytic, "
                                             r"mujoco, tyre$"):
        run_scenario(preset("cycloid"), "pacejka")
    with pytest.raises(ParameterError, match="engine = 'mujoco' is registered already"):
        engines.register(engines.MUJOCO)
    with pytest.raises(ParameterError, match=r"capabilities\.batched = True but make_batch "
                                             "is None"):
        Engine("x", Capabilities(contacts=False, patches=False, batched=True, slip_free=True),
               make=ToyPlant)
    with pytest.raises(ParameterError, match=r"per_case: 'mass' is not a field of its "
                                             r"settings \(fields: torque_scale\)"):
        Engine("x", TOY_CAPABILITIES, make=ToyPlant, settings_type=ToySettings,
               per_case=("mass",))



def test_outside_the_registry_no_code_compares_an_engines_name() -> None:
    """Studies, commands and environments ask an engine's capabilities (issue 25): no
    ``== "mujoco"``, ``!= "analytic"``, ``"tyre" in ...`` or ``in ("mujoco", ...)`` outside
    ``sim/engines.py``, for any registered name."""
    import re
    from pathlib import Path

    import ttwr_mj
    from ttwr_mj.sim.engines import names

    alternatives = "|".join(names())
    quoted = rf"""["'](?:{alternatives})["']"""
    compare = re.compile(rf"(?:[=!]=\s*{quoted}|{quoted}\s*(?:[=!]=|not\s+in\b|in\b)"
                         rf"|\bin\s*[(\[{{]\s*{quoted})")
    loop = re.compile(r"\bfor\s+\w+\s+in\s*[(\[]")  # iterating over names is not comparing
    src = Path(ttwr_mj.__file__).resolve().parent
    found = [f"{path.relative_to(src)}:{n}: {line.strip()}"
             for path in sorted(src.rglob("*.py")) if path != src / "sim" / "engines.py"
             for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
             if compare.search(line) and not loop.search(line)]
    assert found == []
