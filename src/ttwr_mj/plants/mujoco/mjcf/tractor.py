"""The tractor's piece of the model: its body, its two spring casters and its drives."""

from __future__ import annotations

import math

import mujoco

from ttwr_mj.core.errors import ModelError, ParameterError
from ttwr_mj.core.params import MotorParams, MujocoSettings, RobotParams
from ttwr_mj.core.topology import Topology
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.mjcf.elements import SpecElements, topology_of

# ---------------------------------------------------------------- choices (README, steps 4-9)
CASTER_ARM = 0.25  # L_c [m]: the two spring casters touch the floor this far ahead of / behind P
CASTER_RADIUS = 0.025  # r_c [m], both casters
CASTER_PRELOAD = 14.0  # F0 [N]: each caster spring's force at the rest pose
CASTER_STIFFNESS = 2000.0  # k [N/m] of each caster spring
CASTER_MASS = 0.01  # m_c [kg] of each caster body (fork and ball)
CASTER_ARMATURE = 0.1  # a [kg]: inertia of each caster's stroke only (a geared rotary damper)
CASTER_DAMPING_RATIO = 0.5  # of the tractor's pitch mode on the two caster springs
BODY_HEIGHT = 0.06  # [m]: height of the box giving the chassis roll and pitch inertias


def box_inertia(mass: float, yaw_inertia: float, height: float = BODY_HEIGHT):
    """Diagonal inertia (roll, pitch, yaw) of a square box of ``height`` with yaw ``yaw_inertia``.

    The roll and pitch values are yaw/2 + mass * height^2 / 12, those of a box with equal
    sides; they satisfy the triangle inequality for any positive input.
    """
    side = yaw_inertia / 2.0 + mass * height**2 / 12.0
    return (side, side, yaw_inertia)


def caster_pitch_inertia(robot: RobotParams | Topology) -> float:
    """I' [kg m^2]: inertia of the tractor's pitch about its axle with both casters down.

    The body's pitch inertia about P (box rule) plus the two strokes' armature, 2 a L_c^2 (the
    casters stay on the floor, so their masses hardly move: m_c (r - r_c)^2 each, neglected).
    """
    tractor = topology_of(robot).tractor
    body = box_inertia(tractor.mass, tractor.yaw_inertia)[1]
    return body + 2.0 * CASTER_ARMATURE * CASTER_ARM**2


def caster_damping(robot: RobotParams | Topology) -> float:
    """Damping c [N s/m] of each caster slide: ``CASTER_DAMPING_RATIO`` of the pitch mode.

    With both casters on the floor the tractor pitches about its axle on the two springs:
    I' alpha'' + 2 c L_c^2 alpha' + 2 k L_c^2 alpha = tau (:func:`caster_pitch_inertia`), so
    the damping ratio is zeta = c L_c / sqrt(2 k I') (README, step 5).
    """
    return (CASTER_DAMPING_RATIO * math.sqrt(2.0 * CASTER_STIFFNESS * caster_pitch_inertia(robot))
            / CASTER_ARM)


def tractor_com_yaw_inertia(robot: RobotParams | Topology, settings: MujocoSettings) -> float:
    """Yaw inertia [kg m^2] of the tractor body about its centre of mass, I_fd - M_f |e|^2.

    The COM sits e = (``settings.tractor_com_x``, ``settings.tractor_com_y``) off P and the
    yaw inertia about P stays I_fd (parallel axes; README, step 6).

    Raises
    ------
    ParameterError
        When the offset is so large that the inertia about the COM is not > 0.
    """
    tractor = topology_of(robot).tractor
    field = ("RobotParams.tractor_yaw_inertia" if isinstance(robot, RobotParams)
             else "Topology.tractor.yaw_inertia")
    e2 = settings.tractor_com_x**2 + settings.tractor_com_y**2
    izz = tractor.yaw_inertia - tractor.mass * e2
    if izz <= 0.0:
        raise ParameterError(
            f"MujocoSettings.tractor_com_x, tractor_com_y = {settings.tractor_com_x!r}, "
            f"{settings.tractor_com_y!r} m is out of range: the yaw inertia about P, "
            f"{field} = {tractor.yaw_inertia!r}, must exceed "
            f"M_f |e|^2 = {tractor.mass * e2!r} kg m^2")
    return izz


def set_drives(spec: mujoco.MjSpec, elements: SpecElements, motor: MotorParams | None) -> None:
    """Make the actuators ``T_r``, ``T_l`` the drives of ``motor``: MuJoCo ``dcmotor``
    actuators with a torque feedforward input (ctrl = the commanded wheel torque), the
    wheel-side torque constant k = N K, the resistance, the supply as the drive voltage
    limit and the current limit as the torque saturation (README, step 14); or, for None,
    plain ``motor`` actuators without any limit (the paper's ideal torque sources)."""
    for name in names.MOTORS:
        act = elements.actuator(name)
        if motor is None:
            act.set_to_motor()
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_FALSE
            act.forcerange = (0.0, 0.0)
        else:
            k = motor.wheel_torque_constant
            act.set_to_dcmotor(motorconst=[k, k], resistance=motor.resistance,
                               saturation=[motor.torque_limit, 0.0, 0.0],
                               controller=[0.0, 0.0, 0.0, 0.0, 0.0, motor.voltage],
                               ctrlspec=int(mujoco.mjtCtrlInput.mjINPUT_FF))
        act.gear = [1.0, *act.gear[1:]]
        act.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


def set_tractor(el: SpecElements, topology: Topology, settings: MujocoSettings) -> None:
    """Write the tractor body: frame at P, z = r; COM at P + e (0 by default); yaw inertia
    I_fd about P (:func:`tractor_com_yaw_inertia`); its chassis box of that yaw inertia."""
    com_yaw = tractor_com_yaw_inertia(topology, settings)
    props = topology.tractor
    tractor = el.body(names.TRACTOR_BODY)
    tractor.pos = (0.0, 0.0, topology.tractor.wheel.radius)
    tractor.mass = props.mass
    tractor.ipos = (settings.tractor_com_x, settings.tractor_com_y, 0.0)
    tractor.inertia = box_inertia(props.mass, com_yaw)
    side = math.sqrt(6.0 * props.yaw_inertia / props.mass) / 2.0
    chassis = el.geom(names.TRACTOR_CHASSIS_GEOM)
    chassis.pos, chassis.size = (0.0, 0.0, 0.0), (side, side, BODY_HEIGHT / 2.0)


def set_casters(el: SpecElements, topology: Topology,
                settings: MujocoSettings) -> list[mujoco.MjsGeom]:
    """Write the spring casters at +-L_c: ball centre r - r_c below P at q = 0 (touching the
    floor); spring push k (q - springref) = F0 down on the caster at q = 0; damping
    :func:`caster_damping`. Returns the two ball geoms (front, rear)."""
    r = topology.tractor.wheel.radius
    damping = caster_damping(topology)
    casters = []
    for sign, body_name, joint_name, geom_name, ball_name, strut_name in (
            (1.0, names.CASTER_BODY, names.CASTER_JOINT, names.CASTER_GEOM,
             names.CASTER_BALL_GEOM, names.CASTER_STRUT_GEOM),
            (-1.0, names.REAR_CASTER_BODY, names.REAR_CASTER_JOINT, names.REAR_CASTER_GEOM,
             names.REAR_CASTER_BALL_GEOM, names.REAR_CASTER_STRUT_GEOM)):
        body = el.body(body_name)
        body.pos = (sign * CASTER_ARM, 0.0, -(r - CASTER_RADIUS))
        body.mass = CASTER_MASS
        body.ipos = (0.0, 0.0, 0.0)
        body.inertia = (0.4 * CASTER_MASS * CASTER_RADIUS**2,) * 3  # solid sphere
        joint = el.joint(joint_name)
        if joint.type != mujoco.mjtJoint.mjJNT_SLIDE or tuple(joint.axis) != (0.0, 0.0, 1.0):
            raise ModelError(
                f"joint {joint_name!r} in {el.path} must slide along the body z axis")
        joint.stiffness = [CASTER_STIFFNESS] + [0.0] * (len(joint.stiffness) - 1)  # linear
        joint.springref = -CASTER_PRELOAD / CASTER_STIFFNESS
        joint.damping = [damping] + [0.0] * (len(joint.damping) - 1)
        joint.armature = CASTER_ARMATURE
        joint.ref = 0.0
        geom = el.geom(geom_name)
        geom.pos = (0.0, 0.0, 0.0)
        geom.size = (CASTER_RADIUS, 0.0, 0.0)
        geom.solref = (settings.contact_timeconst, settings.contact_dampratio)
        ball = el.geom(ball_name)
        ball.pos, ball.size = geom.pos, geom.size
        el.geom(strut_name).fromto = (0.0, 0.0, 0.0, sign * CASTER_ARM, 0.0,
                                      -(r - 2.0 * CASTER_RADIUS))
        casters.append(geom)
    return casters
