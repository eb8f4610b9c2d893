"""A wheel's piece of the model: its body, spin hinge, tire and rim, and its explicit pair
with the floor (README, steps 3 and 12); the same piece on every axle, with that axle's
wheel and track."""

from __future__ import annotations

import math

import mujoco

from ttwr_mj.core.errors import ModelError
from ttwr_mj.core.params import MujocoSettings
from ttwr_mj.core.topology import Topology
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.mjcf.elements import SpecElements
from ttwr_mj.plants.mujoco.mjcf.ground import contact_solimp, set_wheel_pair

_WHEEL_TYPES = {
    "ellipsoid": mujoco.mjtGeom.mjGEOM_ELLIPSOID,
    "sphere": mujoco.mjtGeom.mjGEOM_SPHERE,
    "cylinder": mujoco.mjtGeom.mjGEOM_CYLINDER,
}
_IDENTITY_QUAT = (1.0, 0.0, 0.0, 0.0)
_Z_TO_Y_QUAT = (math.sqrt(0.5), -math.sqrt(0.5), 0.0, 0.0)  # a cylinder's axis (z) onto body y


def set_wheel(el: SpecElements, wheel: str, topology: Topology, settings: MujocoSettings,
              floor: mujoco.MjsGeom, friction: float) -> None:
    """Write ``wheel`` (a name of ``topology.wheels()``): right at y = -d/2 of its axle; spin
    inertia I_w about the axle (body y), I_wd otherwise (the wheel and track of its axle,
    :meth:`~ttwr_mj.core.topology.Topology.axle`); its tire of ``settings.wheel_shape``
    with the floor's ``friction``.

    The ground outranks the wheels: a wheel's contact takes the floor's (or the patch's)
    friction and the floor carries the wheels' contact settings; the wheel touches the
    ground through its explicit pair only (:func:`set_wheel_pair`, README step 12).
    """
    axle = topology.axle(wheel)
    r, d, props, path = axle.wheel.radius, axle.track, axle.wheel, el.path
    body = el.body(names.WHEEL_BODY.format(wheel))
    body.pos = (0.0, -d / 2.0 if wheel.endswith("right") else d / 2.0, 0.0)
    body.mass = props.mass
    body.ipos = (0.0, 0.0, 0.0)
    body.inertia = (props.yaw_inertia, props.spin_inertia, props.yaw_inertia)
    joint = el.joint(names.WHEEL_JOINT.format(wheel))
    if tuple(joint.axis) != (0.0, 1.0, 0.0):
        raise ModelError(f"joint {joint.name!r} in {path} must spin about the body y axis")
    geom = el.geom(names.WHEEL_GEOM.format(wheel))
    geom.type = _WHEEL_TYPES[settings.wheel_shape]
    if settings.wheel_shape == "ellipsoid":
        geom.size, geom.quat = (r, settings.wheel_width / 2.0, r), _IDENTITY_QUAT
    elif settings.wheel_shape == "sphere":
        geom.size, geom.quat = (r, 0.0, 0.0), _IDENTITY_QUAT
    else:
        geom.size, geom.quat = (r, settings.wheel_width / 2.0, 0.0), _Z_TO_Y_QUAT
    geom.friction = (friction, *geom.friction[1:])
    geom.solref = (settings.contact_timeconst, settings.contact_dampratio)
    geom.solimp = contact_solimp(settings)
    el.geom(names.WHEEL_RIM_GEOM.format(wheel)).size = (r, settings.wheel_width / 2.0, 0.0)
    if geom.priority >= floor.priority:
        raise ModelError(
            f"geom {geom.name!r} in {path} must have a contact priority below the floor's "
            f"({geom.priority} >= {floor.priority}): the ground decides the friction, "
            "else a patch's friction would not reach the wheel"
        )
    if list(geom.solimp) != list(floor.solimp) or floor.condim != 3:
        raise ModelError(f"geom {names.FLOOR_GEOM!r} in {path} must have condim 3 and the "
                         f"wheels' solimp {list(geom.solimp)}: the wheel contacts take "
                         "the floor's")
    # -- the wheels touch the ground through explicit pairs only (README, step 12)
    pair = el.pair(names.FLOOR_PAIR.format(wheel))
    if (pair.geomname1, pair.geomname2) != (names.FLOOR_GEOM, geom.name):
        raise ModelError(f"pair {pair.name!r} in {path} must join {names.FLOOR_GEOM!r} "
                         f"and {geom.name!r}")
    if ("world", body.name) not in {(e.bodyname1, e.bodyname2) for e in el.spec.excludes}:
        raise ModelError(
            f"{path} must exclude the contacts of body 'world' with "
            f"{body.name!r}: the wheel touches the ground through pairs")
    set_wheel_pair(pair, floor, friction, settings)
