"""The robot at rest, analytically: the static loads on the wheels and casters, and the
tractor's pitch on its caster springs (README, steps 5 and 10)."""

from __future__ import annotations

from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.topology import Topology, axle_wheels, trailer_body
from ttwr_mj.plants.mujoco.mjcf.elements import topology_of
from ttwr_mj.plants.mujoco.mjcf.hitch import LINK_MASS
from ttwr_mj.plants.mujoco.mjcf.tractor import (
    CASTER_ARM,
    CASTER_MASS,
    CASTER_PRELOAD,
    CASTER_RADIUS,
    CASTER_STIFFNESS,
)


def static_loads(robot: RobotParams | Topology, gravity: float = 9.81) -> dict[str, float]:
    """Analytic normal forces [N] at rest on a level floor, straight pose (README, step 10),
    by wheel (:meth:`ttwr_mj.core.topology.Topology.wheels`) and caster.

    The pitch and roll hinges at each hitch point make the trailers' loads statically
    determinate: each link and the trailer behind it hang on the hitch point and on that
    trailer's wheels; the link's weight splits half to the hitch point (P, or Q_{k-1} of the
    trailer ahead) and half to Q_k. The tractor (COM at P: no
    ``MujocoSettings.tractor_com_x``, ``tractor_com_y`` offset) stands on its two wheels and
    on the two spring casters at +-L_c: pitch balance gives both springs the same force, the
    preload F0 at the rest pose, and each caster ball carries F0 + m_c g. The tractor wheels
    carry the rest.
    """
    topology = topology_of(robot)
    g, w = gravity, topology.tractor.wheel.mass
    link_at_end = LINK_MASS * g / 2.0  # each end of a link carries half of it
    caster = CASTER_PRELOAD + CASTER_MASS * g
    tractor_wheel = ((topology.tractor.mass + 2.0 * w) * g + link_at_end
                     - 2.0 * CASTER_PRELOAD) / 2.0
    loads = dict.fromkeys(axle_wheels("tractor"), tractor_wheel)
    count = len(topology.trailers)
    for k, trailer in enumerate(topology.trailers):
        behind = link_at_end if k + 1 < count else 0.0  # the next link's end at Q_k
        axle = ((trailer.mass + 2.0 * trailer.wheel.mass) * g + link_at_end + behind) / 2.0
        loads.update(dict.fromkeys(axle_wheels(trailer_body(k)), axle))
    return {**loads, "caster": caster, "rear_caster": caster}


def caster_pitch(pitch_torque: float) -> float:
    """Pitch [rad] of the tractor on its caster springs under ``pitch_torque`` [N m] at rest.

    alpha = T / (2 k L_c^2), positive nose-down like the torque (README, step 5).
    """
    return pitch_torque / (2.0 * CASTER_STIFFNESS * CASTER_ARM**2)


def caster_loads(robot: RobotParams | Topology, pitch_torque: float,
                 gravity: float = 9.81) -> tuple[float, float]:
    """Front and rear caster loads [N] at rest under a pitch torque [N m] on the tractor body.

    ``pitch_torque`` T is about the body y axis, positive nose-down; a driving torque T_r + T_l
    reacts on the body as -(T_r + T_l). Pitch balance about the axle moves the loads by
    -+ T / (2 L_c) (front, rear) while their sum stays 2 (F0 + m_c g): the wheels fix the height
    of P. Two small geometric terms of the pitch alpha (:func:`caster_pitch`) are included: the
    balls, r - r_c below P, move by (r - r_c) alpha along the floor, which lengthens the lever
    of the springs' 2 F0 (relative (r - r_c) F0 / (k L_c^2), 0.8 %); and both springs lengthen
    by (r - r_c) alpha^2 / 2. Statically the front caster unloads at T = -2 L_c (F0 + m_c g)
    (README, step 10).
    """
    drop = topology_of(robot).tractor.wheel.radius - CASTER_RADIUS
    alpha = caster_pitch(pitch_torque)
    rest = CASTER_PRELOAD + CASTER_MASS * gravity
    shift = pitch_torque / (2.0 * CASTER_ARM) * (
        1.0 + drop * CASTER_PRELOAD / (CASTER_STIFFNESS * CASTER_ARM**2))
    longer = CASTER_STIFFNESS * drop * alpha**2 / 2.0
    return rest + shift - longer, rest - shift - longer
