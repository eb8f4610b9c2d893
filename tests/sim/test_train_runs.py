"""Trains on the engines: ``[[trailers]]`` in scenario files, the scenario's topology and
record, the engines that run trains and refuse them, and a train under the paper's
controller on both plants: at mu = 1/2 every trailer rides the tractor's circle
(docs/model.md, section 10), and the MuJoCo train's observation is its recorded row."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.chain import circle_radii
from ttwr_mj.core.contract import observation_type
from ttwr_mj.core.errors import ConfigError, ParameterError
from ttwr_mj.sim.config import load_scenario, preset
from ttwr_mj.sim.engines import make_plant
from ttwr_mj.sim.run import run_batch, run_scenario

HEAD = """schema = 2
[robot]
mu = 0.5
link_length = 0.3
[path]
kind = "circle"
radius = 1.0
[speed]
kind = "ramp_cruise"
speed = 0.3
"""


def _write(tmp_path, text: str):
    file = tmp_path / "train.toml"
    file.write_text(HEAD + text, encoding="utf-8")
    return file


def test_trailers_tables_default_to_the_robots_trailer(tmp_path) -> None:
    sc = load_scenario(_write(tmp_path, "[[trailers]]\n[[trailers]]\ngear_ratio = 0.8\n"
                                        "link_length = 0.4\nwheel_radius = 0.12\n"))
    first = sc.robot.topology.trailers[0]
    assert sc.trailers[0] == first
    assert sc.trailers[1] == replace(first, mu=1.0 - 0.8, link_length=0.4,
                                     wheel=replace(first.wheel, radius=0.12))
    assert len(sc.topology.trailers) == 3
    assert sc.describe()["trailers"][1]["link_length"] == 0.4


@pytest.mark.parametrize(("text", "match"), [
    ("[[trailers]]\n[[trailers]]\nmu = 1.5\n",
     r"\[\[trailers\]\]\[1\] \(trailer 2\).*trailers\[2\]\.mu = 1\.5 .*< 1"),
    ("[[trailers]]\nmu = 0.5\ngear_ratio = 0.5\n", "give mu or gear_ratio"),
    ("[[trailers]]\nlink_lenght = 0.5\n", "did you mean 'link_length'"),
    ("[[trailers]]\nmass = -1.0\n", r"trailers\[1\]\.mass = -1\.0"),
    ("trailers = 3\n", "expected an array of tables"),
])
def test_a_bad_trailer_is_refused_naming_its_index(tmp_path, text, match) -> None:
    # a bare key must come before the first table (TOML): the last case leads the file
    file = tmp_path / "bad.toml"
    file.write_text(HEAD + text if text.startswith("[[") else text + HEAD, encoding="utf-8")
    with pytest.raises(ConfigError, match=match):
        load_scenario(file)


def test_a_one_trailer_scenario_records_no_trailers() -> None:
    sc = preset("circle")
    assert sc.trailers == () and "trailers" not in sc.describe()
    assert sc.topology == sc.robot.topology


def test_an_engine_without_trains_refuses_one_naming_those_that_run_them() -> None:
    sc = preset("circle")
    train = replace(sc, trailers=(sc.robot.topology.trailers[0],))
    with pytest.raises(ParameterError, match=r"tyre engine runs one trailer \(1 more given; "
                                             r"engines with trains: analytic, mujoco\)"):
        make_plant(train, "tyre")
    with pytest.raises(ParameterError, match="is not a Trailer"):
        replace(sc, trailers=(sc.robot,))


def _train(n: int, t_end: float):
    """The circle preset (R = sqrt 2, a = 1, mu = 1/2) with n trailers in all."""
    sc = preset("circle")
    return replace(sc, trailers=(sc.robot.topology.trailers[0],) * (n - 1), t_end=t_end)


def _radii(traj, n: int, radius: float, window: slice) -> tuple[np.ndarray, float]:
    """Each trailer's largest distance from R about the path's centre over ``window``, and
    the tractor's."""
    cx, cy = 0.0, radius  # the left-turning circle from the origin, heading +x
    dist = [np.abs(np.hypot(traj[f"x{k}"][window] - cx, traj[f"y{k}"][window] - cy) - radius)
            for k in range(n)]
    tractor = np.abs(np.hypot(traj["x"][window] - cx, traj["y"][window] - cy) - radius)
    return np.array([d.max() for d in dist]), float(tractor.max())


def test_on_the_slip_free_plant_a_train_at_one_half_rides_the_tractors_circle() -> None:
    # The third lap of the circle preset with three trailers at mu = 1/2 (a = 1 < 2R): by
    # section 10 every trailer's steady circle is the tractor's. The tractor's own radius
    # error e passes down the chain with dR_k/dR_{k-1} = R_{k-1}/R_k = 1 on the common
    # circle: |R_k - R| ~ e, the errors pass on and do not add (measured: e for every
    # trailer to 1e-8 relative); what is left of the start's transient (the hitch rate's
    # decay v/(a (1 - mu)) = 1 /s, e^-28 by t = 28 s) is below 1e-12 m. Bound 2 e.
    sc = _train(3, 42.0)
    traj = run_scenario(sc, "analytic")
    assert traj.status == "incomplete" and len(traj) > 4000  # ran the whole 42 s
    assert observation_type(3)._fields[6:8] == ("phi_1", "beta_1")
    radius = sc.path.radius
    got, tractor = _radii(traj, 3, radius, slice(2800, None))
    # the controller's torque map is the train's (ChainModel): measured 0.6 um (3.6 mm with
    # the one-trailer map, the further trailers' masses then a disturbance); bound 3 um
    assert 0.0 < tractor < 3e-6
    assert (got <= 2.0 * tractor).all(), (got, tractor)
    _, expected = circle_radii(sc.topology, radius)
    np.testing.assert_allclose(expected, radius, rtol=1e-12)
    assert traj["beta_2"][-1] == pytest.approx(0.5 * traj["phi_2"][-1], rel=1e-14)


def test_a_mujoco_train_observes_its_recorded_row_and_rides_the_circle() -> None:
    sc = _train(2, 24.0)
    plant = make_plant(sc, "mujoco")
    traj = run_scenario(sc, "mujoco", plant=plant)
    assert traj.status == "incomplete", traj.message
    obs = plant.measure()
    row = {c: traj[c][-1] for c in traj.columns}
    for name in ("x1", "y1", "theta1", "phi_1", "beta_1", "x0", "theta0", "phi"):
        assert getattr(obs, name) == row[name], name  # the same reading, bit for bit
    assert row["gear_residual_1"] < 1e-3 and "lat_slip_trailer_1_left" in row
    # the second lap: each axle creeps outward at the slip floor's angle delta
    # (tests/plants/mujoco/test_mjcf_chain.py: at most a_j delta per trailer ahead, summed),
    # on top of the tractor's error e passed down the chain as on the slip-free plant
    # (bound (k + 1) e + sum a_j delta; measured 0.28 and 0.49 mm against 0.87 and 1.5)
    radius = sc.path.radius
    got, tractor = _radii(traj, 2, radius, slice(1400, None))
    from ttwr_mj.plants.mujoco.mjcf import build_model, slip_floor

    v = 0.5  # the preset's cruise speed [m/s]
    delta = slip_floor(build_model(sc.topology, sc.mujoco), v, v / radius) / v
    bound = tractor * np.arange(2, 4) + np.cumsum([1.0, 1.0]) * delta
    assert (got <= bound).all(), (got, bound, tractor)


def test_a_batch_of_trains_runs_case_by_case_as_alone() -> None:
    sc = _train(2, 1.0)
    cases = [sc, replace(sc, phi0=0.1)]
    batch = run_batch(cases, "analytic")
    for case, got in zip(cases, batch, strict=True):
        alone = run_scenario(case, "analytic")
        assert got.columns == alone.columns
        for column in alone.columns:
            np.testing.assert_array_equal(got[column], alone[column])
    assert not math.isclose(batch[0]["phi"][-1], batch[1]["phi"][-1])


def test_the_paper_controller_pulls_a_train_with_its_torque_map_until_the_drives_bind() -> None:
    # On the cycloid, the train's torque map (ChainModel.torques, every hitch angle read from
    # the observation) keeps three trailers' tractor on the path with ideal actuators; with
    # the drives, the map asks for more than their torque limit on the way and the
    # tractor is lost: a regime of the drives, not of the controller's model.
    sc = preset("cycloid")
    train = replace(sc, robot=replace(sc.robot, mu=0.5),
                    trailers=(replace(sc.robot.topology.trailers[0], mu=0.5),) * 2)
    ideal = run_scenario(replace(train, actuator="ideal"), "analytic")
    assert ideal.status == "ok", ideal.message
    driven = run_scenario(train, "analytic")
    limit = train.motor.torque_limit
    assert driven.status == "lost", driven.message
    assert np.abs(ideal["T_r"]).max() > limit  # the map's demand exceeds the drives'
    assert np.abs(driven["T_r_applied"]).max() == pytest.approx(limit, rel=1e-9)
