"""Stories of the friction sweep: batched MuJoCo physics equal to the plant run alone, the
Newton-Euler forces of the Coulomb estimate closing on the slip-free dynamics and matching a
steady circle's closed form, the breakdown criterion, and the LIST syntax.
"""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from ttwr_mj import mujoco_batch
from ttwr_mj.errors import ModelError, ParameterError
from ttwr_mj.friction import (
    SLIP_FACTOR,
    axle_forces,
    benchmark,
    case_rows,
    coulomb_estimate,
    friction_configs,
    onsets,
    parse_grid,
    scenario_of,
)
from ttwr_mj.mjcf import static_loads
from ttwr_mj.model import SlipFreeModel
from ttwr_mj.mujoco_batch import BatchMujocoPlant, run_batch
from ttwr_mj.scenario import preset
from ttwr_mj.simulate import run_scenario
from ttwr_mj.trajectory import BASE_COLUMNS, Trajectory


def test_a_batched_case_gives_the_trajectory_of_the_same_case_run_alone() -> None:
    # One batch of three frictions: the lowest breaks down early and is frozen while the
    # others go on. Each case must be the MujocoPlant run of the same scenario.
    base = replace(preset("cycloid"), t_end=0.8)
    scenarios = [replace(base, mujoco=replace(base.mujoco, friction=f)) for f in (1.0, 0.6, 0.05)]
    batched = run_batch(scenarios)
    alone = [run_scenario(sc, "mujoco") for sc in scenarios]
    assert {str(tr.status) for tr in alone} >= {"ok", "diverged"}  # the story needs both
    for b, a in zip(batched, alone, strict=True):
        assert (b.status, b.message) == (a.status, a.message)
        assert b.columns == a.columns
        assert len(b) == len(a)
        # every column, to rounding (the batch's controller interpolates with np.interp; its
        # contact columns come from contact sensors, the plant's from data.contact)
        for col in a.columns:
            np.testing.assert_allclose(b[col], a[col], rtol=1e-9, atol=1e-9, err_msg=col)
    assert batched[0].meta["plant"]["batch"]["size"] == 3


def test_a_wheel_touching_at_more_points_than_its_sensor_holds_is_an_error(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # A cylinder wheel stands on two rim points. With sensors of one slot the second contact
    # would be dropped from the loads and slips without a word: decoding must refuse.
    sc = preset("cycloid")
    settings = replace(sc.mujoco, wheel_shape="cylinder")
    plant = BatchMujocoPlant([sc.robot], [settings])
    assert plant.decode(plant.sample()).shape == (1, len(plant.columns))
    monkeypatch.setitem(mujoco_batch.CONTACT_SLOTS, "cylinder", 1)
    narrow = BatchMujocoPlant([sc.robot], [settings])
    with pytest.raises(ModelError, match="more than the 1 contact point"):
        narrow.decode(narrow.sample())


def test_a_reset_batch_forgets_the_warnings_of_its_last_run() -> None:
    sc = preset("cycloid")
    plant = BatchMujocoPlant([sc.robot] * 2, [sc.mujoco] * 2)
    plant.batch.warning[0, 0, 1] = 3  # as if case 0 had warned in an earlier run
    plant.reset(*sc.path.start_pose(), 0.0)
    torque = np.full(2, 0.1)
    plant.advance(torque, torque, np.ones(2, dtype=bool))
    assert not plant.failed().any()
    plant.batch.warning[1, 0, 1] = 1  # a warning in this run fails its case, and only it
    plant.advance(torque, torque, np.ones(2, dtype=bool))
    assert plant.failed().tolist() == [False, True]
    assert plant.failure(1)[1].startswith("MuJoCo warning at t = ")


def test_the_batch_benchmark_times_the_sweeps_configuration_against_the_faster_ceiling(
) -> None:
    out = benchmark(quick=True)
    assert out["batch_sims"] == out["batch_workers"] * out["batch_size"]
    assert out["batch_raw_steps_per_s"] == max(out["batch_raw_processes_steps_per_s"],
                                               out["batch_raw_threads_steps_per_s"])
    assert out["batch_ratio"] == pytest.approx(
        out["batch_closed_loop_steps_per_s"] / out["batch_raw_steps_per_s"], rel=1e-12)
    assert 0.0 < out["batch_ratio"] < 1.5
    assert out["sweep_cases_per_min_1_worker"] > 0.0


@pytest.mark.parametrize("name", ["cycloid", "polynomial", "circle"])
def test_the_newton_euler_forces_close_the_slip_free_dynamics(name: str) -> None:
    # The tractor's equations along its heading and about P are not used to find the axle
    # forces: on a slip-free run they must hold by themselves (mu = 0 pin, mu = 0.6 and 0.5
    # gears with a link force off the link axis).
    sc = replace(preset(name), t_end=4.0)
    twin = run_scenario(replace(sc, record_period=sc.control_period), "analytic")
    forces = axle_forces(sc.robot, twin)
    scale = np.abs(forces["long_tractor_right"]).max()
    assert scale > 1.0  # the run drives: the check is not of zeros
    assert np.abs(forces["residual_long_n"]).max() < 1e-6 * scale
    assert np.abs(forces["residual_yaw_nm"]).max() < 1e-6 * scale
    if sc.robot.mu != 0.0:  # a gear: the link force has a component off the link axis
        beta = sc.robot.mu * twin["phi"]
        across = forces["hitch_n"] * np.cos(beta) - forces["hitch_t"] * np.sin(beta)
        assert np.abs(across).max() > 1e-3


def test_the_coulomb_estimate_of_a_steady_circle_is_v_squared_over_r_per_body() -> None:
    # P on a circle of radius R at speed V, the trailer settled: no hitch force, each axle
    # carries its body's centripetal force m' v^2 / R, the driven wheels no traction.
    robot = preset("circle").robot
    model = SlipFreeModel(robot)
    radius, speed = math.sqrt(2.0), 0.8
    phi, r0 = model.circle_steady_state(radius)
    omega = speed / radius
    t_r, t_l = model.torques(phi, speed, omega, 0.0, 0.0)
    n = 5
    data = {c: np.zeros(n) for c in BASE_COLUMNS}
    data.update(t=np.linspace(0.0, 1.0, n), phi=np.full(n, phi), v=np.full(n, speed),
                omega=np.full(n, omega), T_r=np.full(n, t_r), T_l=np.full(n, t_l))
    steady = Trajectory(data)
    forces = axle_forces(robot, steady)
    m_tractor = robot.tractor_mass + 2.0 * robot.wheel_mass
    m_trailer = robot.trailer_mass + 2.0 * robot.wheel_mass
    np.testing.assert_allclose(forces["tractor_lateral"], m_tractor * speed**2 / radius,
                               rtol=1e-9)
    # the trailer turns at omega too, on its own circle R0: v0 = omega R0
    np.testing.assert_allclose(forces["trailer_lateral"], m_trailer * omega**2 * r0, rtol=1e-7)
    np.testing.assert_allclose(forces["hitch_t"], 0.0, atol=1e-9)
    np.testing.assert_allclose(forces["long_tractor_right"], 0.0, atol=1e-9)
    loads = static_loads(robot)
    expected = max(m_tractor * speed**2 / radius / 2.0 / loads["tractor_right"],
                   m_trailer * omega**2 * r0 / 2.0 / loads["trailer_right"])
    estimate = coulomb_estimate(robot, steady)
    assert estimate.mu_required == pytest.approx(expected, rel=1e-7)
    assert estimate.mu_lateral == pytest.approx(expected, rel=1e-7)
    assert estimate.peak_speed_mps == speed


def _record(friction: float, slip: float, *, status: str = "ok", deviation: float = 0.1,
            speed_scale: float = 1.0) -> dict:
    return {
        "key": f"{speed_scale}-{friction}", "status": status, "message": "",
        "config": {"scenario": "circle", "speed_scale": speed_scale, "friction": friction,
                   "mu": 0.5, "link": 1.0, "t_end": 60.0},
        "metrics": {"max_lateral_slip_mps": slip, "tractor_deviation_max_m": deviation,
                    "trailer_deviation_max_m": deviation, "floor_predicted_mps": 1e-4,
                    "mu_required": 0.04, "mu_required_lateral": 0.02,
                    "mu_required_wheel": "tractor_right", "mu_required_t_s": 1.0,
                    "peak_speed_mps": 0.5},
    }


def test_the_onset_is_bracketed_by_the_largest_breakdown_and_the_next_friction_up() -> None:
    records = [  # floor 1e-4 m/s: the smallest slip of the ok cases
        _record(0.01, 3e-2, status="diverged"),
        _record(0.02, SLIP_FACTOR * 1.1e-4),  # just above the criterion
        _record(0.05, SLIP_FACTOR * 0.9e-4),  # just below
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
    assert (sc.mujoco.friction, sc.speed_scale, sc.robot.mu, sc.duration) == (0.2, 2.0, 0.3, 2.5)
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
    ("0.1:1:0", "N = '0' must be an integer >= 1"),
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
    assert (sc.name, sc.robot.track, sc.mujoco.friction) == ("wide", 0.3, 1.0)
