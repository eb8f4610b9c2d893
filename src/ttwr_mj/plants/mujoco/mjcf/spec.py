"""The model's composition: load the scene, write each piece of the robot from its
parameters (the tractor, then each trailer of the topology with its hitch, then every wheel),
the ground, the drives, the home pose and the sensors; compile.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco

from ttwr_mj.core.errors import ModelError, ParameterError
from ttwr_mj.core.params import Ground, MotorParams, MujocoSettings, RobotParams
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.contacts import add_contact_sensors, add_spin_sensors
from ttwr_mj.plants.mujoco.index import ModelIndex
from ttwr_mj.plants.mujoco.mjcf.elements import (
    MJ_CONES,
    MJ_INTEGRATORS,
    SpecElements,
    find_model_file,
    qpos_address,
    qpos_size,
)
from ttwr_mj.plants.mujoco.mjcf.ground import add_patches, set_floor
from ttwr_mj.plants.mujoco.mjcf.hitch import (
    LINK_RADIUS,
    MAX_LINK_LENGTH,
    MIN_LINK_LENGTH,
    set_hitch,
)
from ttwr_mj.plants.mujoco.mjcf.tractor import (
    set_casters,
    set_drives,
    set_tractor,
    tractor_com_yaw_inertia,
)
from ttwr_mj.plants.mujoco.mjcf.trailer import set_trailer
from ttwr_mj.plants.mujoco.mjcf.wheels import set_wheel


def check_robot(robot: RobotParams) -> RobotParams:
    """Return ``robot`` if it can be built in the MuJoCo scene, whose compiler asks every
    body's principal inertias to satisfy A + B >= C.

    The chassis boxes, casters and the link's roll satisfy it for any positive parameters;
    the link rod needs a > :data:`MIN_LINK_LENGTH`, and each wheel (spin inertia I_w about
    its axle, I_wd about the other two axes) I_w <= 2 I_wd, as every rigid disc does. The
    trailer must start on the floor: a <= :data:`MAX_LINK_LENGTH`.

    Raises
    ------
    ParameterError
        Naming the parameter, its value and the range the model needs.
    """
    if not robot.link_length > MIN_LINK_LENGTH:
        raise ParameterError(
            f"is out of range for the MuJoCo plant: must be > {MIN_LINK_LENGTH:.4g} m (sqrt(3) "
            f"x the link rod's radius {LINK_RADIUS:g} m, for its inertias to satisfy A + B >= "
            "C)", owner="RobotParams", field="link_length", value=robot.link_length,
            valid=f"> {MIN_LINK_LENGTH:.4g}")
    if robot.link_length > MAX_LINK_LENGTH:
        raise ParameterError(
            f"is out of range for the MuJoCo plant: must be <= {MAX_LINK_LENGTH:g} m (the "
            "half-size of the scene's floor, where the trailer starts)", owner="RobotParams",
            field="link_length", value=robot.link_length, valid=f"<= {MAX_LINK_LENGTH:g}")
    if robot.wheel_spin_inertia > 2.0 * robot.wheel_yaw_inertia:
        raise ParameterError(
            "is out of range for the MuJoCo plant: must be <= 2 x wheel_yaw_inertia = "
            f"{2.0 * robot.wheel_yaw_inertia!r} kg m^2 (a wheel's inertias satisfy A + B >= C)",
            owner="RobotParams", field="wheel_spin_inertia", value=robot.wheel_spin_inertia,
            valid=f"<= 2 x wheel_yaw_inertia = {2.0 * robot.wheel_yaw_inertia!r}")
    return robot


def _check_inputs(robot: Any, settings: Any, motor: Any, ground: Any) -> None:
    if not isinstance(robot, RobotParams):
        raise ParameterError(f"robot = {robot!r} must be a RobotParams")
    if not isinstance(settings, MujocoSettings):
        raise ParameterError(f"settings = {settings!r} must be a MujocoSettings")
    if motor is not None and not isinstance(motor, MotorParams):
        raise ParameterError(f"motor = {motor!r} must be a MotorParams or None (ideal)")
    if not isinstance(ground, Ground):
        raise ParameterError(f"ground = {ground!r} must be a Ground")
    check_robot(robot)
    tractor_com_yaw_inertia(robot, settings)  # a COM offset the yaw inertia allows


def build_spec(
    robot: RobotParams,
    settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen, never mutated)
    scene: str | Path = names.DEFAULT_MODEL,
    motor: MotorParams | None = None,
    ground: Ground = Ground(),  # noqa: B008 (frozen, never mutated)
) -> mujoco.MjSpec:
    """Load ``scene`` and write every parameter into its named elements (not compiled); the
    contact sensors of the contact columns and the driven wheels' spin-rate sensors are
    appended after the model's own sensors
    (:func:`ttwr_mj.plants.mujoco.contacts.add_contact_sensors`, ``add_spin_sensors``).

    The robot is composed from its topology (:attr:`RobotParams.topology`): the tractor and
    its casters (:mod:`~ttwr_mj.plants.mujoco.mjcf.tractor`), then each trailer with its
    hitch (:mod:`~ttwr_mj.plants.mujoco.mjcf.hitch`, :mod:`~ttwr_mj.plants.mujoco.mjcf.trailer`),
    then every wheel (:mod:`~ttwr_mj.plants.mujoco.mjcf.wheels`) on the ground
    (:mod:`~ttwr_mj.plants.mujoco.mjcf.ground`). ``motor`` makes the actuators DC-motor drives
    (:func:`set_drives`; None: ideal torque sources); ``ground`` gives the floor's friction
    and adds its patches (:func:`add_patches`).

    Raises
    ------
    ModelError
        Unknown file, a missing element (named with the file), or inconsistent priorities.
    ParameterError
        Arguments of the wrong type, a tractor yaw inertia below M_f e^2
        (:func:`tractor_com_yaw_inertia`), or a robot the MuJoCo compiler rejects
        (:func:`check_robot`).
    """
    _check_inputs(robot, settings, motor, ground)
    friction, patches = ground.friction, ground.patches
    topology = robot.topology
    path = find_model_file(scene)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:  # XML syntax or a missing include
        raise ModelError(f"cannot load {path}: {exc}") from exc
    el = SpecElements(spec, path)
    el.check_all(topology)

    # -- options
    opt = spec.option
    opt.timestep = settings.timestep
    opt.integrator = MJ_INTEGRATORS[settings.integrator]
    opt.cone = MJ_CONES[settings.cone]
    opt.impratio = settings.impratio
    opt.iterations = settings.solver_iterations
    opt.tolerance = settings.solver_tolerance

    # -- the robot, piece by piece, and the ground its wheels touch
    set_tractor(el, robot, settings)
    casters = set_casters(el, robot, settings)
    for k, trailer in enumerate(topology.trailers):
        set_hitch(el, k, trailer, settings)
        set_trailer(el, k, trailer)
    floor = set_floor(el, settings, friction)
    for wheel in topology.wheels():
        set_wheel(el, wheel, topology, settings, floor, friction)
    for geom in casters:
        if geom.priority <= floor.priority or geom.condim != 1:
            raise ModelError(f"geom {geom.name!r} in {path} must be condim 1 with priority "
                             "above the floor's (a frictionless caster)")
    add_patches(spec, floor, patches, settings)
    set_drives(spec, el, motor)

    # -- home keyframe: straight pose at rest, P at (0, 0, r)
    key = el.key(names.HOME_KEY)
    qpos = [0.0] * qpos_size(spec)
    adr = qpos_address(spec, names.ROOT_JOINT)
    qpos[adr:adr + 7] = [0.0, 0.0, topology.tractor.wheel.radius, 1.0, 0.0, 0.0, 0.0]
    key.qpos = qpos
    key.ctrl = [0.0] * len(spec.actuators)

    # -- contact sensors of the contact columns and the drives' spin rates (after the
    #    model's own sensors)
    add_contact_sensors(spec, settings.wheel_shape, bool(patches))
    add_spin_sensors(spec)
    return spec


def build_model(
    robot: RobotParams,
    settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen, never mutated)
    scene: str | Path = names.DEFAULT_MODEL,
    motor: MotorParams | None = None,
    ground: Ground = Ground(),  # noqa: B008 (frozen, never mutated)
) -> mujoco.MjModel:
    """Compile the TTWR model of ``robot`` with ``settings``, the drives of ``motor`` (None:
    ideal torque sources) and the ``ground`` (see :func:`build_spec`).

    Returns
    -------
    mujoco.MjModel
        The compiled model; never modified afterwards.
    """
    spec = build_spec(robot, settings, scene, motor, ground)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ModelError(f"cannot compile {find_model_file(scene)}: {exc}") from exc
    root = ModelIndex(model).joint(names.ROOT_JOINT)
    if model.jnt_type[root] != mujoco.mjtJoint.mjJNT_FREE or \
            model.jnt_qposadr[root] != qpos_address(spec, names.ROOT_JOINT):
        raise ModelError(f"joint {names.ROOT_JOINT!r} must be the tractor's free joint")
    return model
