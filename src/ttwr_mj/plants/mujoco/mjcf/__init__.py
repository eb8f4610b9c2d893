"""Build the MuJoCo model of the TTWR from :class:`RobotParams`, :class:`MujocoSettings` and
:class:`Ground`.

The static MJCF (``models/ttwr.xml`` included by ``models/scene.xml``) is loaded with
:meth:`mujoco.MjSpec.from_file`; every parameter is written into a named element of the spec
and the spec is compiled. Nothing is written into the compiled :class:`mujoco.MjModel`
(derived fields would go stale). ``models/README.md`` derives every number.

The model is composed from per-body pieces, one module each: :mod:`.tractor` (the body, its
spring casters and drives), :mod:`.hitch` (a trailer's link and gear), :mod:`.trailer`,
:mod:`.wheels` and :mod:`.ground` (the floor, the patches, the wheels' contact pairs);
:mod:`.spec` composes them over the robot's topology (:func:`build_spec`, :func:`build_model`;
a chain's further trailers are renamed copies of the file's trailer, :func:`add_trailer`),
:mod:`.elements` finds the file and its named elements, :mod:`.statics` gives the loads at
rest and :mod:`.record` reads the compiled settings back. Every name used outside is
re-exported here (``mjcf.build_model``, ``mjcf.CASTER_ARM``, ...).

Modelling choices that are not parameters of the paper are module constants
(``CASTER_ARM``, ``CASTER_PRELOAD``, ...); the static XML holds the same values, so compiling
``scene.xml`` directly gives the model of the default parameters.
"""

from __future__ import annotations

from ttwr_mj.plants.mujoco.mjcf.elements import (
    SpecElements,
    find_model_file,
)
from ttwr_mj.plants.mujoco.mjcf.ground import (
    PATCH_RAMP,
    PATCH_THICKNESS,
    add_patches,
    contact_solimp,
    effective_timeconst,
    friction_timeconst,
    patch_rgba,
    patch_vertices,
    set_floor,
    set_wheel_pair,
    slip_floor,
)
from ttwr_mj.plants.mujoco.mjcf.hitch import (
    LINK_MASS,
    LINK_RADIUS,
    MAX_LINK_LENGTH,
    MIN_LINK_LENGTH,
    gear_coupling,
    link_inertia,
    set_hitch,
)
from ttwr_mj.plants.mujoco.mjcf.record import (
    CompiledFields,
    settings_record,
)
from ttwr_mj.plants.mujoco.mjcf.spec import (
    build_model,
    build_spec,
    check_robot,
)
from ttwr_mj.plants.mujoco.mjcf.statics import (
    caster_loads,
    caster_pitch,
    static_loads,
)
from ttwr_mj.plants.mujoco.mjcf.tractor import (
    BODY_HEIGHT,
    CASTER_ARM,
    CASTER_ARMATURE,
    CASTER_DAMPING_RATIO,
    CASTER_MASS,
    CASTER_PRELOAD,
    CASTER_RADIUS,
    CASTER_STIFFNESS,
    box_inertia,
    caster_damping,
    caster_pitch_inertia,
    set_casters,
    set_drives,
    set_tractor,
    tractor_com_yaw_inertia,
)
from ttwr_mj.plants.mujoco.mjcf.trailer import (
    add_trailer,
    set_trailer,
)
from ttwr_mj.plants.mujoco.mjcf.wheels import (
    set_wheel,
)

__all__ = [
    "BODY_HEIGHT",
    "CASTER_ARM",
    "CASTER_ARMATURE",
    "CASTER_DAMPING_RATIO",
    "CASTER_MASS",
    "CASTER_PRELOAD",
    "CASTER_RADIUS",
    "CASTER_STIFFNESS",
    "LINK_MASS",
    "LINK_RADIUS",
    "MAX_LINK_LENGTH",
    "MIN_LINK_LENGTH",
    "PATCH_RAMP",
    "PATCH_THICKNESS",
    "CompiledFields",
    "SpecElements",
    "add_patches",
    "add_trailer",
    "box_inertia",
    "build_model",
    "build_spec",
    "caster_damping",
    "caster_loads",
    "caster_pitch",
    "caster_pitch_inertia",
    "check_robot",
    "contact_solimp",
    "effective_timeconst",
    "find_model_file",
    "friction_timeconst",
    "gear_coupling",
    "link_inertia",
    "patch_rgba",
    "patch_vertices",
    "set_casters",
    "set_drives",
    "set_floor",
    "set_hitch",
    "set_tractor",
    "set_trailer",
    "set_wheel",
    "set_wheel_pair",
    "settings_record",
    "slip_floor",
    "static_loads",
    "tractor_com_yaw_inertia",
]
