"""The ground's piece of the model: the floor, the ground patches and each wheel's explicit
contact pair with them (README, step 12), and the slip floor those contacts give."""

from __future__ import annotations

import math

import mujoco

from ttwr_mj.core.errors import ModelError
from ttwr_mj.core.params import GroundPatch, MujocoSettings
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.mjcf.elements import SpecElements

#: Thickness [m] of a ground patch: a mat on the floor, thick enough that a wheel on it
#: touches the patch and not the floor (a resting wheel sinks 26 to 36 um into the soft
#: contact of model 0.4.0, README step 12); the k-th patch of a scenario lies (k + 1) x
#: this high, so a later patch lies on an earlier one.
PATCH_THICKNESS = 6e-5

#: Run [m] of a ground patch's bevelled edge over one ``PATCH_THICKNESS`` of rise (a slope
#: of 0.3 %): the mat's edges are ramps, so a wheel rolls onto it and off it without a step
#: (model 0.4.1, README step 17: measured on the ice-patch cycloid).
PATCH_RAMP = 0.02


def patch_rgba(friction: float) -> tuple[float, float, float, float]:
    """Colour of a ground patch by its friction: pale ice blue at friction 0.01 and below,
    through grey, to dark brown at 1 and above (log scale), slightly translucent."""
    f = min(max((math.log10(friction) + 2.0) / 2.0, 0.0), 1.0)  # 0 at 0.01, 1 at 1
    ice, rough = (0.75, 0.9, 1.0), (0.35, 0.2, 0.1)
    return (*(a + f * (b - a) for a, b in zip(ice, rough, strict=True)), 0.85)


def friction_timeconst(settings: MujocoSettings) -> float:
    """solreffriction[0] [s] of the wheel-ground pairs: 2 / (d b_f), so that MuJoCo's friction
    rows get the reference damping b = 2 / (dmax tc) = ``settings.friction_damping`` with
    dmax = d = ``settings.contact_impedance`` (README, step 12)."""
    return 2.0 / (settings.contact_impedance * settings.friction_damping)


def contact_solimp(settings: MujocoSettings) -> list[float]:
    """solimp of the wheel-ground contacts: a constant impedance d = ``contact_impedance``
    (d0 = dmax), width 1 mm, midpoint 0.5, power 2 (README, step 12)."""
    d = settings.contact_impedance
    return [d, d, 0.001, 0.5, 2.0]


def set_wheel_pair(pair: mujoco.MjsPair, ground: mujoco.MjsGeom, friction: float,
                   settings: MujocoSettings) -> None:
    """Write the contact of a wheel with a ground geom into its explicit pair: condim 3, the
    ground's friction (sliding ``friction`` in both tangent directions, its torsional and
    rolling values), margin and gap; normal rows solref (``contact_timeconst``,
    ``contact_dampratio``); friction rows solreffriction (:func:`friction_timeconst`, 1);
    solimp :func:`contact_solimp` (README, step 12)."""
    pair.condim = 3
    pair.friction = [friction, friction, ground.friction[1], ground.friction[2],
                     ground.friction[2]]
    pair.solref = [settings.contact_timeconst, settings.contact_dampratio]
    pair.solreffriction = [friction_timeconst(settings), 1.0]
    pair.solimp = contact_solimp(settings)
    pair.margin, pair.gap = ground.margin, ground.gap


def patch_vertices(patch: GroundPatch, k: int) -> list[float]:
    """Vertices (x, y, z flattened) [m] of a ground patch's mat in its own frame (origin at
    the patch's center on the floor, x along ``patch.size[0]``), the k-th of its ground: a
    flat top at height (k + 1) ``PATCH_THICKNESS`` and bevelled sides of slope
    ``PATCH_THICKNESS / PATCH_RAMP`` whose mid-height lies on the patch's rectangle,
    continued to ``PATCH_THICKNESS`` below the floor (so that a wheel sunk into the floor
    meets the ramp, not a thin wedge, whose foot tilted the contact normals). MuJoCo collides
    with their convex hull, the bevelled prism (README, step 17).

    Raises
    ------
    ModelError
        A patch no longer than its two ramps (its top would vanish).
    """
    top = (k + 1) * PATCH_THICKNESS
    run = (k + 1) * PATCH_RAMP  # the ramp's run from the floor to the top
    if min(patch.size) <= run:
        raise ModelError(f"ground.patches[{k}]: GroundPatch.size = {tuple(patch.size)} is out "
                         f"of range: on MuJoCo the k-th patch (k from 0) must be longer and "
                         f"wider than its ramps, (k + 1) x {PATCH_RAMP} m = {run:g} m")
    out: list[float] = []
    for z, grow in ((top, -0.5 * run), (-PATCH_THICKNESS, 0.5 * run + PATCH_RAMP)):
        for sx in (-1.0, 1.0):
            for sy in (-1.0, 1.0):
                out += [sx * (0.5 * patch.size[0] + grow), sy * (0.5 * patch.size[1] + grow), z]
    return out


def add_patches(spec: mujoco.MjSpec, floor: mujoco.MjsGeom,
                patches: tuple[GroundPatch, ...], wheels: tuple[str, ...],
                settings: MujocoSettings = MujocoSettings()) -> None:  # noqa: B008 (frozen)
    """Add each ground patch as a mesh geom on the floor: a mat with bevelled edges
    (:func:`patch_vertices`), the k-th with its top at (k + 1) ``PATCH_THICKNESS`` (later
    patches on top), with the floor's contact settings (contype, priority, condim, solref,
    solimp) and its own friction, tinted by it (:func:`patch_rgba`); and for each of
    ``wheels`` (the robot's, :meth:`ttwr_mj.core.topology.Topology.wheels`) an explicit pair
    with it (:func:`set_wheel_pair`, named ``names.PATCH_PAIR``)."""
    world = spec.worldbody
    for k, patch in enumerate(patches):
        half = 0.5 * patch.yaw
        mesh = spec.add_mesh(name=names.PATCH_MESH.format(index=k),
                             uservert=patch_vertices(patch, k))
        geom = world.add_geom(
            name=names.PATCH_GEOM.format(index=k), type=mujoco.mjtGeom.mjGEOM_MESH,
            meshname=mesh.name, pos=(patch.center[0], patch.center[1], 0.0),
            quat=(math.cos(half), 0.0, 0.0, math.sin(half)),
            rgba=patch_rgba(patch.friction))
        geom.friction = (patch.friction, *floor.friction[1:])
        for attr in ("contype", "conaffinity", "condim", "priority", "solref", "solimp",
                     "margin", "gap"):
            setattr(geom, attr, getattr(floor, attr))
        for wheel in wheels:
            pair = spec.add_pair(name=names.PATCH_PAIR.format(index=k, wheel=wheel),
                                 geomname1=geom.name, geomname2=names.WHEEL_GEOM.format(wheel))
            set_wheel_pair(pair, geom, patch.friction, settings)


def effective_timeconst(timeconst: float, timestep: float, refsafe: bool = True) -> float:
    """The solref time constant MuJoCo uses: clamped to >= 2 timesteps while refsafe is on."""
    return max(timeconst, 2.0 * timestep) if refsafe else timeconst


def slip_floor(model: mujoco.MjModel, speed: float, yaw_rate: float) -> float:
    """Predicted steady lateral slip [m/s] of an axle at forward ``speed`` and ``yaw_rate``.

    u = |speed * yaw_rate| / b * (1 + (1 - d0) / (d0 * impratio)) (README, step 13). The
    friction rows' reference acceleration is -b * u, b = 2 / (dmax * tc) with tc the
    effective time constant of the wheel-floor pair's friction rows (its solreffriction, or
    its solref where that is 0; >= 2 timesteps): ``MujocoSettings.friction_damping``. A
    steady turn needs the centripetal acceleration speed * yaw_rate from it. The soft
    constraint reaches only a fraction 1 / (1 + eps) of its reference, eps = R / A =
    (1 - d) / (d * impratio) with the impedance d = d0 (constant, d0 = dmax).
    Independent of the friction coefficient inside the cone.
    """
    pid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_PAIR,
                            names.FLOOR_PAIRS["tractor_right"])
    if pid < 0:
        raise ModelError(f"pair {names.FLOOR_PAIRS['tractor_right']!r} not found in the model")
    refsafe = not model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_REFSAFE
    tc_f = float(model.pair_solreffriction[pid, 0]) or float(model.pair_solref[pid, 0])
    tc = effective_timeconst(tc_f, float(model.opt.timestep), refsafe)
    d0, dmax = float(model.pair_solimp[pid, 0]), float(model.pair_solimp[pid, 1])
    eps = (1.0 - d0) / (d0 * float(model.opt.impratio))
    return dmax * tc / 2.0 * abs(speed * yaw_rate) * (1.0 + eps)


def set_floor(el: SpecElements, settings: MujocoSettings, friction: float) -> mujoco.MjsGeom:
    """Write the floor's ``friction`` (:attr:`Ground.friction`) and the wheels' contact
    settings (solref, solimp :func:`contact_solimp`) into it; returns it."""
    floor = el.geom(names.FLOOR_GEOM)
    floor.friction = (friction, *floor.friction[1:])
    floor.solref = (settings.contact_timeconst, settings.contact_dampratio)
    floor.solimp = contact_solimp(settings)
    return floor
