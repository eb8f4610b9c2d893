"""Stories of the MJCF model (models/ttwr.xml, models/scene.xml) and its builder (mjcf.py).

Each test is a claim about the compiled model that the README relies on: it compiles and
runs warning-free, every named element exists, the masses and inertias are those of Table 2,
the contact friction is exactly the setting, the gear equality realises beta = mu phi, the
resting loads are the analytic split, and bad input fails early with a named error.
"""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
from dataclasses import replace
from pathlib import Path

import mujoco
import numpy as np
import pytest

from ttwr_mj import mjcf, names
from ttwr_mj.errors import ModelError, ParameterError
from ttwr_mj.mujoco_plant import MujocoPlant
from ttwr_mj.params import MujocoSettings, RobotParams

SCENES = sorted(names.MODELS_DIR.glob("scene*.xml"))
OBJ = mujoco.mjtObj


def _warnings(data: mujoco.MjData) -> dict[str, int]:
    return {mujoco.mjtWarning(i).name: int(n) for i, n in enumerate(data.warning.number) if n}


# ------------------------------------------------------------------------------ compiling
@pytest.mark.parametrize("scene", SCENES, ids=lambda p: p.name)
def test_every_scene_compiles_and_simulates_one_second_without_warnings(scene: Path):
    # Both the static file and the parameter build of it, driven gently for 1 s.
    for model in (mujoco.MjModel.from_xml_path(str(scene)), mjcf.build_model(RobotParams(),
                                                                             scene=scene)):
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, model.key(names.HOME_KEY).id)
        data.ctrl[:] = (0.3, 0.2)
        mujoco.mj_step(model, data, nstep=round(1.0 / model.opt.timestep))
        assert _warnings(data) == {}
        assert data.time == pytest.approx(1.0)
        assert data.qvel[0] > 0.05  # it really drove


def test_the_robot_file_alone_compiles_but_the_builder_needs_the_floor():
    model = mujoco.MjModel.from_xml_path(str(names.ROBOT_XML))
    assert model.nu == 2
    with pytest.raises(ModelError, match=r"geom 'floor' not found in .*ttwr\.xml"):
        mjcf.build_model(RobotParams(), scene=names.ROBOT_XML)


def test_every_element_named_in_names_exists():
    model = mjcf.build_model(RobotParams())
    for kind, group in ((OBJ.mjOBJ_BODY, names.BODIES), (OBJ.mjOBJ_JOINT, names.JOINTS),
                        (OBJ.mjOBJ_GEOM, names.GEOMS), (OBJ.mjOBJ_SITE, names.SITES),
                        (OBJ.mjOBJ_EQUALITY, names.EQUALITIES),
                        (OBJ.mjOBJ_ACTUATOR, names.MOTORS), (OBJ.mjOBJ_SENSOR, names.SENSORS),
                        (OBJ.mjOBJ_CAMERA, names.CAMERAS), (OBJ.mjOBJ_KEY, names.KEYS)):
        for name in group:
            assert mujoco.mj_name2id(model, kind, name) >= 0, f"{kind.name} {name!r} missing"
    assert model.nsensordata == 2 * (3 + 4 + 3 + 3)  # pos, quat, linvel, angvel at P and Q
    assert int(model.cam_mode[model.camera(names.TRACK_CAMERA).id]) in (
        int(mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM), int(mujoco.mjtCamLight.mjCAMLIGHT_TRACK))
    assert model.vis.global_.offwidth == 1920 and model.vis.global_.offheight == 1080


def test_the_static_xml_is_the_build_of_the_default_parameters():
    built = mjcf.build_model(RobotParams())
    static = mujoco.MjModel.from_xml_path(str(names.SCENE_XML))
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos", "geom_size",
                  "geom_pos", "geom_friction", "geom_solref", "geom_solimp", "eq_data",
                  "eq_solref", "key_qpos", "jnt_axis"):
        np.testing.assert_allclose(getattr(built, field), getattr(static, field), atol=5e-9,
                                   err_msg=field)


# ------------------------------------------------------------------------------ inertia
@pytest.mark.parametrize("robot", [
    RobotParams(),
    RobotParams(wheel_mass=1.5, tractor_mass=7.0, trailer_mass=4.0, wheel_spin_inertia=0.012,
                wheel_yaw_inertia=0.007, tractor_yaw_inertia=0.03, trailer_yaw_inertia=0.025,
                link_length=1.0, wheel_radius=0.12, track=0.3),
], ids=["table2", "other"])
def test_masses_and_inertias_are_those_of_table_2(robot: RobotParams):
    model = mjcf.build_model(robot)

    def body(name: str):
        b = model.body(name)
        np.testing.assert_allclose(b.iquat, [1, 0, 0, 0], atol=1e-12)  # principal axes = frame
        return float(b.mass[0]), b.ipos, b.inertia

    for wheel in names.WHEELS:
        mass, ipos, inertia = body(names.WHEEL_BODIES[wheel])
        assert mass == pytest.approx(robot.wheel_mass, rel=1e-12)
        np.testing.assert_allclose(ipos, 0.0, atol=1e-15)
        # I_w about the axle (body y), I_wd about the vertical (Table 1)
        np.testing.assert_allclose(inertia, [robot.wheel_yaw_inertia, robot.wheel_spin_inertia,
                                             robot.wheel_yaw_inertia], rtol=1e-12)
        side = -1.0 if wheel.endswith("right") else 1.0
        np.testing.assert_allclose(model.body(names.WHEEL_BODIES[wheel]).pos,
                                   [0.0, side * robot.track / 2, 0.0], atol=1e-15)
    mass, ipos, inertia = body(names.TRACTOR_BODY)
    assert mass == pytest.approx(robot.tractor_mass, rel=1e-12)
    e = float(ipos[0])
    assert e == pytest.approx(mjcf.COM_AHEAD) and ipos[1] == ipos[2] == 0.0
    # yaw inertia about the vertical through P (parallel axes): I_fd (Table 2)
    assert inertia[2] + mass * e**2 == pytest.approx(robot.tractor_yaw_inertia, rel=1e-12)
    mass, ipos, inertia = body(names.TRAILER_BODY)
    assert mass == pytest.approx(robot.trailer_mass, rel=1e-12)
    np.testing.assert_allclose(ipos, 0.0, atol=1e-15)  # COM at Q
    assert inertia[2] == pytest.approx(robot.trailer_yaw_inertia, rel=1e-12)
    np.testing.assert_allclose(model.body(names.TRAILER_BODY).pos,
                               [-robot.link_length, 0.0, 0.0], atol=1e-15)
    assert model.body(names.TRACTOR_BODY).pos[2] == pytest.approx(robot.wheel_radius)
    assert model.body(names.LINK_BODY).mass[0] == pytest.approx(mjcf.LINK_MASS)
    total = robot.tractor_mass + robot.trailer_mass + 4 * robot.wheel_mass + mjcf.LINK_MASS
    assert mujoco.mj_getTotalmass(model) == pytest.approx(total, rel=1e-12)


# ------------------------------------------------------------------------------ contacts
def _settled(model: mujoco.MjModel) -> mujoco.MjData:
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key(names.HOME_KEY).id)
    mujoco.mj_step(model, data, nstep=100)
    mujoco.mj_forward(model, data)
    return data


@pytest.mark.parametrize("friction", [0.3, 1.7])
def test_contact_friction_is_exactly_the_setting_and_only_intended_pairs_touch(friction):
    settings = MujocoSettings(friction=friction)
    spec = mjcf.build_spec(RobotParams(), settings)
    # A floor with much more friction changes nothing: the wheels' priority decides.
    spec.geom(names.FLOOR_GEOM).friction = [5.0, 0.1, 0.01]
    for model in (mjcf.build_model(RobotParams(), settings), spec.compile()):
        data = _settled(model)
        floor = model.geom(names.FLOOR_GEOM).id
        dims, frictions = {}, {}
        for i in range(data.ncon):
            con = data.contact[i]
            g1, g2 = int(con.geom[0]), int(con.geom[1])
            assert floor in (g1, g2), "a contact between two robot geoms"
            other = model.geom(g2 if g1 == floor else g1).name
            dims[other] = int(con.dim)
            frictions[other] = float(con.friction[0])
        # exactly the intended pairs: four wheels with sliding friction, a frictionless caster
        assert dims == {**{names.WHEEL_GEOMS[w]: 3 for w in names.WHEELS},
                        names.CASTER_GEOM: 1}
        for wheel in names.WHEELS:
            assert frictions[names.WHEEL_GEOMS[wheel]] == friction  # exactly, not max(...)


@pytest.mark.parametrize("phi", [0.0, 0.3])
def test_static_wheel_loads_match_the_analytic_split(phi):
    # The pitch and roll hinges at P make the five contacts determinate (README step 10):
    # the split holds at any hitch angle; the rear anti-tip caster is clear of the floor.
    # Tolerance: caster and wheels settle to different micrometre penetrations, pitching the
    # tractor by alpha ~ 2e-5 rad; that lengthens the caster's arm by (r - r_c) alpha, a
    # relative 1.1e-5 of its load (and of the tractor wheels' share of M_f). 2e-5 covers it.
    # The trailer is not pitched by it (its own hinge): exact to rounding.
    plant = MujocoPlant(RobotParams(mu=0.6))
    plant.reset(0.5, -0.3, 0.4, phi)
    row = dict(zip(plant.columns, plant.row(), strict=True))
    expected = mjcf.static_loads(plant.robot, gravity=-float(plant.model.opt.gravity[2]))
    for key, value in expected.items():
        rel = 1e-9 if key.startswith("trailer") else 2e-5
        assert row[f"load_{key}"] == pytest.approx(value, rel=rel), key
    assert row["load_rear_caster"] == 0.0
    weight = -plant.model.opt.gravity[2] * mujoco.mj_getTotalmass(plant.model)
    assert sum(expected.values()) == pytest.approx(weight, rel=1e-12)


# ------------------------------------------------------------------------------ gear
@pytest.mark.parametrize("mu", [0.0, 0.5, 0.6, 0.8, -4.0])
def test_gear_equality_holds_after_driving(mu):
    plant = MujocoPlant(RobotParams(mu=mu))
    joint1, _, coef = mjcf.gear_coupling(mu)
    assert abs(coef) <= 1.0 and (joint1 == names.HITCH_JOINT) == (mu > 0.5)
    eq = plant.model.equality(names.GEAR_EQUALITY)
    assert plant.model.joint(int(eq.obj1id[0])).name == joint1
    np.testing.assert_allclose(eq.data[:5], [0.0, coef, 0.0, 0.0, 0.0], rtol=1e-15)
    plant.reset(0.0, 0.0, 0.0, 0.05)
    worst = 0.0
    for i in range(1500):  # 1.5 s of a gentle open-loop left turn
        plant.advance(0.45, 0.35)
        if i % 10 == 0:
            worst = max(worst, plant.row()[plant.columns.index("gear_residual")])
    assert plant.failure() is None
    _, _, v, omega, phi = plant.measure()
    assert v > 0.2 and omega > 0.1 and abs(phi) > 0.01  # the hitch really moved
    assert worst < 1e-4  # |beta - mu phi| from the world poses of the bodies [rad]


# ------------------------------------------------------------------------------ bad input
def test_unknown_model_file_raises_model_error():
    with pytest.raises(ModelError, match=r"model file 'no_such_scene\.xml' not found"):
        mjcf.build_model(RobotParams(), scene="no_such_scene.xml")
    with pytest.raises(ModelError, match="not found"):
        MujocoPlant(RobotParams(), scene="/nonexistent/scene.xml")
    assert mjcf.find_model_file("scene") == names.SCENE_XML.resolve()


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"friction": 0.0}, "MujocoSettings.friction = 0.0 is out of range: must be > 0"),
    ({"friction": -1.0}, "MujocoSettings.friction = -1.0 is out of range: must be > 0"),
    ({"friction": math.nan}, "MujocoSettings.friction = nan must be a finite number"),
    ({"timestep": 0.0}, "MujocoSettings.timestep = 0.0 is out of range: must be > 0"),
    ({"timestep": -0.001}, "MujocoSettings.timestep = -0.001 is out of range: must be > 0"),
])
def test_bad_settings_are_refused_with_the_parameter_named(kwargs, message):
    with pytest.raises(ParameterError) as info:
        MujocoSettings(**kwargs)
    assert str(info.value) == message


def test_builder_refuses_arguments_of_the_wrong_type():
    with pytest.raises(ParameterError, match="must be a MujocoSettings"):
        mjcf.build_model(RobotParams(), {"friction": 1.0})
    with pytest.raises(ParameterError, match="must be a RobotParams"):
        mjcf.build_model(MujocoSettings())
    with pytest.raises(ParameterError, match="tractor_yaw_inertia"):  # I_fd <= M_f e^2
        mjcf.build_model(replace(RobotParams(), tractor_yaw_inertia=0.005))


def _copy_models_without(tmp_path: Path, tag: str, name: str) -> Path:
    """Copy scene.xml and a ttwr.xml lacking the element <tag name=name> into tmp_path."""
    shutil.copy(names.SCENE_XML, tmp_path / "scene.xml")
    tree = ET.parse(names.ROBOT_XML)
    parents = {child: parent for parent in tree.iter() for child in parent}
    victim = next(el for el in tree.iter(tag) if el.get("name") == name)
    parents[victim].remove(victim)
    tree.write(tmp_path / "ttwr.xml")
    return tmp_path / "scene.xml"


@pytest.mark.parametrize(("tag", "name", "kind"), [
    ("body", names.TRAILER_BODY, "body"),
    ("joint", names.GEAR_EQUALITY, "equality"),  # <equality><joint name="gear">
    ("geom", names.CASTER_GEOM, "geom"),
    ("key", names.HOME_KEY, "key"),
])
def test_a_model_lacking_an_element_raises_model_error_naming_it(tmp_path, tag, name, kind):
    scene = _copy_models_without(tmp_path, tag, name)
    pattern = rf"{kind} '{name}' not found in .*scene\.xml"
    with pytest.raises(ModelError, match=pattern):
        mjcf.build_model(RobotParams(), scene=scene)
    with pytest.raises(ModelError, match=pattern):  # before any simulation
        MujocoPlant(RobotParams(), scene=scene)


def test_settings_record_reports_what_was_compiled():
    settings = MujocoSettings(friction=0.7, timestep=0.0005, contact_timeconst=0.0005,
                              impratio=5.0, integrator="Euler", cone="pyramidal",
                              wheel_shape="cylinder")
    record = mjcf.settings_record(mjcf.build_model(RobotParams(mu=0.9), settings))
    assert record["timestep"] == 0.0005 and record["impratio"] == 5.0
    assert record["integrator"] == "Euler" and record["cone"] == "pyramidal"
    assert record["contact_timeconst_effective"] == 0.001  # clamped to 2 timesteps
    wheel = record["wheels"]["trailer_left"]
    assert wheel["type"] == "cylinder" and wheel["friction"][0] == 0.7
    assert wheel["solref"] == [0.0005, 1.0]
    assert record["gear"]["joint1"] == names.HITCH_JOINT
    assert record["gear"]["polycoef"][1] == pytest.approx(0.1 / 0.9)
