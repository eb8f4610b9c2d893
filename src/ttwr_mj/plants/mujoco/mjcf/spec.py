"""The model's composition: load the scene, write each piece of the robot from its
parameters (the tractor, then each trailer of the topology with its hitch, then every wheel),
the ground, the drives, the home pose and the sensors; compile.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Any

import mujoco

from ttwr_mj.core.errors import ModelError, ParameterError
from ttwr_mj.core.params import Ground, MotorParams, MujocoSettings, RobotParams
from ttwr_mj.core.topology import Topology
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
    topology_of,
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
from ttwr_mj.plants.mujoco.mjcf.trailer import add_trailer, set_trailer
from ttwr_mj.plants.mujoco.mjcf.wheels import set_wheel


def check_robot(robot: RobotParams | Topology) -> RobotParams | Topology:
    """Return ``robot`` if it can be built in the MuJoCo scene, whose compiler asks every
    body's principal inertias to satisfy A + B >= C.

    The chassis boxes, casters and the link's roll satisfy it for any positive parameters;
    each link rod needs a > :data:`MIN_LINK_LENGTH`, and each wheel (spin inertia I_w about
    its axle, I_wd about the other two axes) I_w <= 2 I_wd, as every rigid disc does. Each
    trailer must start on the floor: a <= :data:`MAX_LINK_LENGTH` (a chain starts straight,
    so the sum of its links).

    Raises
    ------
    ParameterError
        Naming the parameter (for a :class:`~ttwr_mj.core.topology.Topology`, with the
        trailer's index), its value and the range the model needs.
    """
    topology = topology_of(robot)
    params = isinstance(robot, RobotParams)
    owner = "RobotParams" if params else "Topology"
    start = 0.0
    for k, trailer in enumerate(topology.trailers):
        a = trailer.link_length
        field = "link_length" if params else f"trailers[{k}].link_length"
        start += a
        if not a > MIN_LINK_LENGTH:
            raise ParameterError(
                f"is out of range for the MuJoCo plant: must be > {MIN_LINK_LENGTH:.4g} m "
                f"(sqrt(3) x the link rod's radius {LINK_RADIUS:g} m, for its inertias to "
                "satisfy A + B >= C)", owner=owner, field=field, value=a,
                valid=f"> {MIN_LINK_LENGTH:.4g}")
        if start > MAX_LINK_LENGTH:
            limit = (f"must be <= {MAX_LINK_LENGTH:g} m" if k == 0 else
                     f"the links up to this one must sum to <= {MAX_LINK_LENGTH:g} m")
            raise ParameterError(
                f"is out of range for the MuJoCo plant: {limit} (the half-size of the scene's "
                "floor, where the trailer starts)", owner=owner, field=field, value=a,
                valid=f"<= {MAX_LINK_LENGTH - (start - a):g}")
    bodies = (("tractor", topology.tractor),
              *((f"trailers[{k}]", t) for k, t in enumerate(topology.trailers)))
    for body, props in bodies:
        wheel = props.wheel
        if wheel.spin_inertia > 2.0 * wheel.yaw_inertia:
            raise ParameterError(
                "is out of range for the MuJoCo plant: must be <= 2 x wheel_yaw_inertia = "
                f"{2.0 * wheel.yaw_inertia!r} kg m^2 (a wheel's inertias satisfy A + B >= C)",
                owner=owner,
                field="wheel_spin_inertia" if params else f"{body}.wheel.spin_inertia",
                value=wheel.spin_inertia, valid=f"<= 2 x wheel_yaw_inertia = "
                f"{2.0 * wheel.yaw_inertia!r}")
    return robot


def _check_inputs(robot: Any, settings: Any, motor: Any, ground: Any) -> None:
    topology_of(robot)  # a RobotParams or a Topology
    if not isinstance(settings, MujocoSettings):
        raise ParameterError(f"settings = {settings!r} must be a MujocoSettings")
    if motor is not None and not isinstance(motor, MotorParams):
        raise ParameterError(f"motor = {motor!r} must be a MotorParams or None (ideal)")
    if not isinstance(ground, Ground):
        raise ParameterError(f"ground = {ground!r} must be a Ground")
    check_robot(robot)
    tractor_com_yaw_inertia(robot, settings)  # a COM offset the yaw inertia allows


def build_spec(
    robot: RobotParams | Topology,
    settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen, never mutated)
    scene: str | Path = names.DEFAULT_MODEL,
    motor: MotorParams | None = None,
    ground: Ground = Ground(),  # noqa: B008 (frozen, never mutated)
    textures: bool = True,
) -> mujoco.MjSpec:
    """Load ``scene`` and write every parameter into its named elements (not compiled); the
    contact sensors of the contact columns and the driven wheels' spin-rate sensors are
    appended after the model's own sensors
    (:func:`ttwr_mj.plants.mujoco.contacts.add_contact_sensors`, ``add_spin_sensors``).

    The robot is composed from its topology (``robot`` itself, or
    :attr:`RobotParams.topology`, the one-trailer case): the tractor and
    its casters (:mod:`~ttwr_mj.plants.mujoco.mjcf.tractor`), then each trailer with its
    hitch (:mod:`~ttwr_mj.plants.mujoco.mjcf.hitch`, :mod:`~ttwr_mj.plants.mujoco.mjcf.trailer`:
    the static MJCF holds trailer 0, hitched at P; trailer k >= 1 is a renamed copy of it
    hitched at Q_{k-1}, :func:`~ttwr_mj.plants.mujoco.mjcf.trailer.add_trailer`, with a
    gear equality of its own), then every wheel (:mod:`~ttwr_mj.plants.mujoco.mjcf.wheels`)
    on the ground
    (:mod:`~ttwr_mj.plants.mujoco.mjcf.ground`). ``motor`` makes the actuators DC-motor drives
    (:func:`set_drives`; None: ideal torque sources); ``ground`` gives the floor's friction
    and adds its patches (:func:`add_patches`). ``textures=False`` leaves the scene's
    textures out (:func:`drop_textures`), for a model that is never drawn.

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
    topology = topology_of(robot)
    path = find_model_file(scene)
    try:
        spec = mujoco.MjSpec.from_file(str(path))
    except ValueError as exc:  # XML syntax or a missing include
        raise ModelError(f"cannot load {path}: {exc}") from exc
    el = SpecElements(spec, path)
    el.check_all(replace(topology, trailers=topology.trailers[:1]))  # the file's: trailer 0
    for k in range(1, len(topology.trailers)):
        add_trailer(spec, path, k)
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
    set_tractor(el, topology, settings)
    casters = set_casters(el, topology, settings)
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
    add_patches(spec, floor, patches, topology.wheels(), settings)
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
    add_contact_sensors(spec, settings.wheel_shape, topology.wheels(), bool(patches))
    add_spin_sensors(spec)
    if not textures:
        drop_textures(spec)
    return spec


def drop_textures(spec: mujoco.MjSpec) -> None:
    """Delete the textures of ``spec`` and every material's reference to them.

    Compiling the scene's textures (a 512 x 3072 gradient skybox, a 300 x 300 checker) is
    about 97 % of the time a model takes to compile (26 ms of 27 on these machines); they
    are pixels only, so the physics is the same without them (the batched plants', bit for
    bit as a plant's alone: ``tests/sim/test_batch_invariance.py``).
    """
    for texture in list(spec.textures):
        spec.delete(texture)
    for material in spec.materials:
        material.textures = [""] * len(material.textures)


def build_model(
    robot: RobotParams | Topology,
    settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen, never mutated)
    scene: str | Path = names.DEFAULT_MODEL,
    motor: MotorParams | None = None,
    ground: Ground = Ground(),  # noqa: B008 (frozen, never mutated)
    textures: bool = True,
) -> mujoco.MjModel:
    """Compile the TTWR model of ``robot`` (a robot, or the topology of a chain) with
    ``settings``, the drives of ``motor`` (None: ideal torque sources), the ``ground`` and
    the scene's ``textures`` or none (see :func:`build_spec`).

    Returns
    -------
    mujoco.MjModel
        The compiled model; never modified afterwards.
    """
    spec = build_spec(robot, settings, scene, motor, ground, textures)
    try:
        model = spec.compile()
    except ValueError as exc:
        raise ModelError(f"cannot compile {find_model_file(scene)}: {exc}") from exc
    root = ModelIndex(model).joint(names.ROOT_JOINT)
    if model.jnt_type[root] != mujoco.mjtJoint.mjJNT_FREE or \
            model.jnt_qposadr[root] != qpos_address(spec, names.ROOT_JOINT):
        raise ModelError(f"joint {names.ROOT_JOINT!r} must be the tractor's free joint")
    return model
