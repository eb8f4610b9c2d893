"""Contact columns from MuJoCo contact sensors, and the raw sample both MuJoCo plants record.

The model gets ``contact`` sensors between the ground (any geom of the world body: the floor
and the ground patches) and each tire and caster (:func:`add_contact_sensors`) and a
``jointvel`` sensor on each driven wheel (:func:`add_spin_sensors`), both called by
:func:`ttwr_mj.plants.mujoco.mjcf.build_spec`; they do not act on the dynamics. A recorded
sample of either plant is one copy of raw values (:class:`Sampler`): the plant's own state
(time, continuous yaws, phi, v, omega, s), the positions of P and Q, the contact and spin
sensors and, per wheel, the world axle, the centre, ``cvel`` and the centre of mass of the
tree (for the rim velocity of a wheel without contact). :meth:`Sampler.decode` turns many
samples into trajectory rows at once.

What the contact columns mean (per wheel, in the order of ``WHEELS``, or of a chain's
:meth:`~ttwr_mj.core.topology.Topology.wheels`):

- ``lat_slip``: the velocity of the tire's material point at the contact along the axle
  (body y, pointing left) [m/s]: the mean over the wheel's contact points of the motion
  sensor's relative velocity, rotated from the contact frame to the world; without contact,
  the velocity of the rim point below the centre;
- ``long_slip``: the same velocity along the wheel's heading, rim speed minus ground speed
  (> 0 when the wheel spins) [m/s];
- ``load``: the total normal force [N]; ``friction_use`` = sum |F_t| / (friction * sum F_n),
  in [0, 1] inside the friction cone, 0 without contact, with the friction of the ground
  under the wheel's centre (:func:`ttwr_mj.core.ground.friction_under`);
- ``slip_power``: sum |F_t| x |u| [W], u the contact point's slip velocity (lat, long): the
  power friction dissipates while the tire slides (the force then opposes the slip), an
  upper bound of it in stick (the soft contact's creep);
- then the loads of the front and the rear caster [N], and the spin rates [rad/s] of the
  two driven wheels about their axles (``spin_tractor_right``, ``spin_tractor_left``:
  positive rolling forward; the drives' speed, :mod:`ttwr_mj.core.motor`).

The forces are those of the last constraint solve, so the plants run the acceleration stage
at the current state (``mj_forward``, which changes no state) before a sample is taken:
they are the forces of the current state under the last torques.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco
import numpy as np

from ttwr_mj.core.angles import atan2_array, wrap_array
from ttwr_mj.core.errors import ModelError
from ttwr_mj.core.ground import region_of
from ttwr_mj.core.params import DRIVEN_WHEELS, WHEELS, GroundPatch
from ttwr_mj.core.trajectory import SPIN_COLUMNS
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.index import ModelIndex, SensorAddresses

#: Contact slots of a wheel's sensors, by wheel shape: an ellipsoid or sphere touches a plane
#: at one point; a cylinder at two on its rim edges (measured), four allowed. A sensor reports
#: how many contacts matched, so :meth:`Sampler.decode` detects an overflow.
CONTACT_SLOTS = {"ellipsoid": 1, "sphere": 1, "cylinder": 4}


def ground_friction(model: mujoco.MjModel, patches: Sequence[GroundPatch]) -> np.ndarray:
    """The sliding friction of the ground as compiled: each patch's, then the floor's, shape
    (P + 1,) (the ground wins a wheel's contact by priority, so it is the contact's value;
    :class:`CaseConstants`)."""
    index = ModelIndex(model)
    geoms = [names.PATCH_GEOM.format(index=k) for k in range(len(patches))]
    return np.array([model.geom_friction[index.geom(g), 0]
                     for g in (*geoms, names.FLOOR_GEOM)])


def contact_slots(wheel_shape: str, patches: bool) -> int:
    """Contact slots of each wheel's sensors: :data:`CONTACT_SLOTS`, doubled on a ground with
    patches (a wheel crossing a patch's edge touches the ground below and the edge at once).
    """
    return CONTACT_SLOTS[wheel_shape] * (2 if patches else 1)
#: Contact slots of a caster's sensor (a sphere: one point).
CASTER_SLOTS = 1
#: The contact sensors: per wheel a force and a motion sensor (the names of a wheel's), then
#: one force sensor per caster (front, rear).
FORCE_SENSOR, MOTION_SENSOR = "{}_contact_force", "{}_contact_motion"
CASTER_SENSORS = {"caster": "caster_contact_force", "rear_caster": "rear_caster_contact_force"}


def contact_columns(wheels: tuple[str, ...]) -> tuple[str, ...]:
    """Columns of the contact block of a row of a robot with ``wheels``, in order."""
    return (*(f"{quantity}_{w}" for quantity in ("lat_slip", "long_slip", "load",
                                                 "friction_use", "slip_power")
              for w in wheels),
            "load_caster", "load_rear_caster", *SPIN_COLUMNS)


#: Columns of the contact block of a row of the one-trailer robot, in order.
CONTACT_COLUMNS = contact_columns(WHEELS)
# data bits of a contact sensor (XML data="found force normal tangent linvel") and reductions
_FOUND, _FORCE, _NORMAL, _TANGENT, _LINVEL = 1, 2, 32, 64, 128
_MINDIST, _MAXFORCE = 1, 2
_FORCE_SLOT = 4  # found (1), force (3)
_MOTION_SLOT = 10  # found (1), normal (3), tangent (3), linvel (3)
#: The body of every ground geom (the floor and the patches): the contact sensors match it.
GROUND_BODY = "world"
#: The plant's own values at the head of a sample.
HEAD = ("t", "theta", "theta0", "theta0_wrapped", "phi", "v", "omega", "s")


def _add_sensor(spec: mujoco.MjSpec, name: str, geom: str, data: int, reduce: int,
                slots: int) -> None:
    spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_CONTACT,
                    objtype=mujoco.mjtObj.mjOBJ_BODY, objname=GROUND_BODY,
                    reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=geom,
                    intprm=[data, reduce, slots])


def add_spin_sensors(spec: mujoco.MjSpec) -> None:
    """Append a ``jointvel`` sensor on each driven wheel's spin joint
    (``names.SPIN_SENSORS``): the drives' wheel speed [rad/s]."""
    for wheel in DRIVEN_WHEELS:
        spec.add_sensor(name=names.SPIN_SENSORS[wheel], type=mujoco.mjtSensor.mjSENS_JOINTVEL,
                        objtype=mujoco.mjtObj.mjOBJ_JOINT, objname=names.WHEEL_JOINTS[wheel])


def add_contact_sensors(spec: mujoco.MjSpec, wheel_shape: str,
                        wheels: tuple[str, ...], patches: bool = False) -> None:
    """Append the contact sensors to ``spec``, after the model's own sensors (which keep
    their addresses).

    Between the ground (the world body, first) and the tire (second) of each of ``wheels``
    (the robot's, :meth:`ttwr_mj.core.topology.Topology.wheels`),
    :func:`contact_slots` slots
    each of ``{wheel}_contact_force`` (``data="found force"``, ``reduce="maxforce"``,
    evaluated with the accelerations: the forces of the last constraint solve in the contact
    frame, normal first) and ``{wheel}_contact_motion`` (``data="found normal tangent
    linvel"``, ``reduce="mindist"``, evaluated with the velocities: the contact frame of the
    current collision and the tire's velocity at the contact point relative to the floor);
    ``data="found force"`` (``CASTER_SLOTS``) for each caster. They add no state.
    """
    slots = contact_slots(wheel_shape, patches)
    for wheel in wheels:
        geom = names.WHEEL_GEOM.format(wheel)
        _add_sensor(spec, FORCE_SENSOR.format(wheel), geom, _FOUND | _FORCE, _MAXFORCE, slots)
        _add_sensor(spec, MOTION_SENSOR.format(wheel), geom,
                    _FOUND | _NORMAL | _TANGENT | _LINVEL, _MINDIST, slots)
    for caster, geom in (("caster", names.CASTER_GEOM), ("rear_caster", names.REAR_CASTER_GEOM)):
        _add_sensor(spec, CASTER_SENSORS[caster], geom, _FOUND | _FORCE, _MAXFORCE,
                    CASTER_SLOTS)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (of size 3); ``np.cross`` costs several times more."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


@dataclass(frozen=True)
class CaseConstants:
    """What decoding needs of each case: mu, the wheel radius r [m], the ground patches
    (their geometry, shared by the cases of a batch) and the friction table of the ground:
    the patches' frictions then the floor's, shape (P + 1,) for one plant, (N, P + 1) for a
    batch (indexed by :func:`ttwr_mj.core.ground.region_of`, -1 the floor)."""

    mu: float | np.ndarray
    wheel_radius: float | np.ndarray
    patches: tuple[GroundPatch, ...]
    friction: np.ndarray

    def friction_at(self, xy: np.ndarray) -> np.ndarray:
        """The friction under points (..., [N,] W, 2) [m] (the W wheels' centres)."""
        region = region_of(self.patches, xy)  # (..., [N,] W)
        table = np.asarray(self.friction)
        if table.ndim == 1:
            return table[region]
        return table[np.arange(len(table))[:, None], region]


class Sampler:
    """The raw sample of a MuJoCo TTWR and its decoding into rows (see the module notes).

    Parameters
    ----------
    index:
        The compiled model's index (its model has the contact sensors).
    wheel_shape:
        The wheels' geom shape (sets the contact slots).
    constants:
        mu, r and the ground (patches, friction) of the case(s).
    wheels:
        The robot's wheels (:meth:`~ttwr_mj.core.topology.Topology.wheels`; the one-trailer
        robot's by default), whose contact columns :meth:`contact_block` decodes.
    """

    def __init__(self, index: ModelIndex, wheel_shape: str, constants: CaseConstants,
                 wheels: tuple[str, ...] = WHEELS) -> None:
        m = index.model
        self.shape = wheel_shape
        # the slots the model's sensors hold (contact_slots: more with ground patches)
        self.wheels = wheels
        self.slots = k = index.sensor_dim(FORCE_SENSOR.format(wheels[0])) // _FORCE_SLOT
        self.constants = constants
        sensors = SensorAddresses.of(index)
        force = [np.arange(index.sensor(FORCE_SENSOR.format(w)),
                           index.sensor(FORCE_SENSOR.format(w)) + k * _FORCE_SLOT)
                 for w in wheels]
        motion = [np.arange(index.sensor(MOTION_SENSOR.format(w)),
                            index.sensor(MOTION_SENSOR.format(w)) + k * _MOTION_SLOT)
                  for w in wheels]
        casters = [np.arange(index.sensor(c), index.sensor(c) + CASTER_SLOTS * _FORCE_SLOT)
                   for c in CASTER_SENSORS.values()]
        pq = np.array([sensors.tractor_pos, sensors.tractor_pos + 1, sensors.trailer_pos,
                       sensors.trailer_pos + 1])
        spins = np.array([index.sensor(names.SPIN_SENSORS[w]) for w in DRIVEN_WHEELS])
        blocks = {"pq": pq, "force": np.concatenate(force), "motion": np.concatenate(motion),
                  "casters": np.concatenate(casters), "spin": spins}
        self.sensor_index = np.concatenate(list(blocks.values()))
        bodies = np.array([index.body(names.WHEEL_BODY.format(w)) for w in wheels])[:, None]
        roots = np.array([int(m.body_rootid[b]) for b in bodies[:, 0]])[:, None]
        self.axle_index = (9 * bodies + [1, 4, 7]).ravel()  # column y of xmat (row-major)
        self.centre_index = (3 * bodies + np.arange(3)).ravel()
        self.cvel_index = (6 * bodies + np.arange(6)).ravel()
        self.com_index = (3 * roots + np.arange(3)).ravel()
        sizes = {**{name: len(v) for name, v in blocks.items()}, "axle": len(self.axle_index),
                 "centre": len(self.centre_index), "cvel": len(self.cvel_index),
                 "com": len(self.com_index)}
        start = len(HEAD)
        self.layout: dict[str, slice] = {}
        for key, size in sizes.items():
            self.layout[key] = slice(start, start + size)
            start += size
        self.size = start

    def gather(self, head: np.ndarray, sensordata: np.ndarray, xmat: np.ndarray,
               xpos: np.ndarray, cvel: np.ndarray, subtree_com: np.ndarray) -> np.ndarray:
        """One sample (..., K) from the plant's head values (..., 8) (:data:`HEAD`) and the
        data fields of one ``MjData`` (as they are) or of a batch (leading axis N)."""
        lead = head.shape[:-1]
        return np.concatenate([
            head,
            sensordata[..., self.sensor_index],
            xmat.reshape(*lead, -1)[..., self.axle_index],
            xpos.reshape(*lead, -1)[..., self.centre_index],
            cvel.reshape(*lead, -1)[..., self.cvel_index],
            subtree_com.reshape(*lead, -1)[..., self.com_index],
        ], axis=-1)

    def decode(self, samples: np.ndarray) -> np.ndarray:
        """Rows (..., C) from samples (..., K): the base columns (without the torques), the
        contact columns (:data:`CONTACT_COLUMNS`) and the gear residual |beta - mu phi|.

        beta is the direction of the link QP relative to the trailer heading, from the
        positions of P and Q; phi the plant's (wrapped) hitch angle.
        """
        t, th, th0, raw0, phi, v, om, s = np.moveaxis(samples[..., :len(HEAD)], -1, 0)
        px, py, qx, qy = np.moveaxis(samples[..., self.layout["pq"]], -1, 0)
        beta = wrap_array(atan2_array(py - qy, px - qx) - raw0)
        gear = np.abs(wrap_array(beta - self.constants.mu * phi))
        return np.concatenate([
            np.stack([t, px, py, th, qx, qy, th0, phi, beta, v, om, s], axis=-1),
            self.contact_block(samples), gear[..., None],
        ], axis=-1)

    def contact_block(self, samples: np.ndarray) -> np.ndarray:
        """The contact columns (..., 5 W + 4) of samples (..., K), W wheels, in the order of
        :func:`contact_columns` (see the module notes). A one-point contact (ellipsoid,
        sphere) gives the velocity of its point exactly."""
        lay = self.layout
        lead = samples.shape[:-1]
        nw, k = len(self.wheels), self.slots
        force = samples[..., lay["force"]].reshape(*lead, nw, k, _FORCE_SLOT)
        if force[..., 0, 0].max(initial=0.0) > k:
            raise ModelError(f"a wheel touched the floor at more than the {k} contact point(s) "
                             f"its sensors hold (wheel shape {self.shape!r}): raise "
                             "CONTACT_SLOTS")
        on = force[..., 0] > 0.0
        load = np.where(on, force[..., 1], 0.0).sum(axis=-1)  # (..., W)
        tang = np.where(on, np.hypot(force[..., 2], force[..., 3]), 0.0).sum(axis=-1)
        motion = samples[..., lay["motion"]].reshape(*lead, nw, k, _MOTION_SLOT)
        found = motion[..., 0] > 0.0
        normal, tangent, rel = motion[..., 1:4], motion[..., 4:7], motion[..., 7:10]
        world = (rel[..., :1] * normal + rel[..., 1:2] * tangent
                 + rel[..., 2:3] * _cross(normal, tangent))  # (..., W, k, 3)
        count = found.sum(axis=-1)
        u = (world * found[..., None]).sum(axis=-2) / np.maximum(count, 1)[..., None]
        if not count.all():
            u = np.where((count > 0)[..., None], u, self._rim_velocity(samples))
        axle = samples[..., lay["axle"]].reshape(*lead, nw, 3)
        ax, ay, az = axle[..., 0], axle[..., 1], axle[..., 2]
        lat = u[..., 0] * ax + u[..., 1] * ay + u[..., 2] * az
        lon = -(u[..., 0] * ay - u[..., 1] * ax) / np.hypot(ax, ay)
        in_contact = load > 0.0
        centres = samples[..., lay["centre"]].reshape(*lead, nw, 3)[..., :2]
        friction = self.constants.friction_at(centres)
        use = np.where(in_contact, tang / (friction * np.where(in_contact, load, 1.0)), 0.0)
        power = tang * np.hypot(lat, lon)
        casters = samples[..., lay["casters"]].reshape(*lead, 2, CASTER_SLOTS, _FORCE_SLOT)
        caster_load = np.where(casters[..., 0] > 0.0, casters[..., 1], 0.0).sum(axis=-1)
        return np.concatenate([lat, lon, load, use, power, caster_load,
                               samples[..., lay["spin"]]], axis=-1)

    def _rim_velocity(self, samples: np.ndarray) -> np.ndarray:
        """World velocity (..., W, 3) of each wheel's rim point below its centre:
        v_c + omega x (p - c), from ``cvel`` (angular, then linear at c, the centre of mass of
        the wheel's tree)."""
        lay = self.layout
        lead = samples.shape[:-1]
        p = samples[..., lay["centre"]].reshape(*lead, -1, 3).copy()
        p[..., 2] -= np.asarray(self.constants.wheel_radius)[..., None]
        cvel = samples[..., lay["cvel"]].reshape(*lead, -1, 6)
        com = samples[..., lay["com"]].reshape(*lead, -1, 3)
        return cvel[..., 3:] + _cross(cvel[..., :3], p - com)
