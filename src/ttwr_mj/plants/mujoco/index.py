"""Named access to a compiled model: ids and addresses resolved once, and the state checks.

:class:`ModelIndex` is the one place that turns an element name of
:mod:`ttwr_mj.plants.mujoco.names` into an id or an address (the ``index`` of dm_control's
physics wrapper); the plants, the renderer and the benchmarks read the model through it.
:class:`StateLimits` is the one set of checks that a state is physical (the robot on its
wheels, upright), in a float form for one plant and an array form for a batch.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import mujoco
import numpy as np

from ttwr_mj.core.errors import ModelError
from ttwr_mj.core.trajectory import Status
from ttwr_mj.plants.mujoco import names

_OBJ = mujoco.mjtObj


class ModelIndex:
    """Ids and addresses of the named elements of ``model``.

    Every lookup raises :class:`~ttwr_mj.core.errors.ModelError` naming the element kind and
    the name when the model lacks it (``mj_name2id`` returns -1 instead).
    """

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model = model

    def id(self, kind: mujoco.mjtObj, name: str) -> int:
        """Id of the element ``name`` of ``kind``."""
        i = mujoco.mj_name2id(self.model, kind, name)
        if i < 0:
            label = kind.name.removeprefix("mjOBJ_").lower()
            raise ModelError(f"{label} {name!r} is not in the model")
        return i

    def body(self, name: str) -> int:
        return self.id(_OBJ.mjOBJ_BODY, name)

    def joint(self, name: str) -> int:
        return self.id(_OBJ.mjOBJ_JOINT, name)

    def geom(self, name: str) -> int:
        return self.id(_OBJ.mjOBJ_GEOM, name)

    def actuator(self, name: str) -> int:
        return self.id(_OBJ.mjOBJ_ACTUATOR, name)

    def equality(self, name: str) -> int:
        return self.id(_OBJ.mjOBJ_EQUALITY, name)

    def qpos(self, joint: str) -> int:
        """Address of the joint's first coordinate in ``qpos``."""
        return int(self.model.jnt_qposadr[self.joint(joint)])

    def sensor(self, name: str) -> int:
        """Address of the sensor's first value in ``sensordata``."""
        return int(self.model.sensor_adr[self.id(_OBJ.mjOBJ_SENSOR, name)])

    def sensor_dim(self, name: str) -> int:
        """Number of values of the sensor in ``sensordata``."""
        return int(self.model.sensor_dim[self.id(_OBJ.mjOBJ_SENSOR, name)])

    def actuators(self, names_: Sequence[str]) -> list[int]:
        return [self.actuator(n) for n in names_]


@dataclass(frozen=True)
class StateLimits:
    """When a MuJoCo state stops being a robot on its wheels.

    A body tipped over when it tilts more than ``max_tilt`` [rad] from vertical; the robot
    left the ground (reared up or flew) when P or Q is more than ``max_height_error`` x r
    above the height r of its axle. Both are physics the planar models do not describe: the
    regime ``tipped`` (:meth:`verdict`), a result. Non-finite sensors, or P or Q that sank
    more than ``max_height_error`` x r into the floor, are a numerical failure
    (``diverged``).
    """

    max_tilt: float = 0.5
    max_height_error: float = 0.25

    @cached_property
    def tilt_bound(self) -> float:
        """tilt > max_tilt  <=>  qx^2 + qy^2 > tilt_bound for a unit quaternion (w, x, y, z),
        since the world z of the body z axis is 1 - 2 (qx^2 + qy^2)."""
        return (1.0 - math.cos(self.max_tilt)) / 2.0

    def unphysical(self, tractor_tilt: float, trailer_tilt: float, height_p: float,
                   height_q: float, wheel_radius: float) -> bool:
        """Whether one state is not physical (floats; the checks of :meth:`unphysical_array`).

        ``*_tilt`` is qx^2 + qy^2 of the body's unit quaternion (w, x, y, z), ``height_*`` the
        height [m] of P and Q. A NaN height counts as unphysical.
        """
        bound = self.tilt_bound
        return (tractor_tilt > bound or trailer_tilt > bound
                or not abs(height_p - wheel_radius) <= self.max_height_error * wheel_radius
                or not abs(height_q - wheel_radius) <= self.max_height_error * wheel_radius)

    def unphysical_array(self, tractor_tilt: np.ndarray, trailer_tilt: np.ndarray,
                         height_p: np.ndarray, height_q: np.ndarray,
                         wheel_radius: np.ndarray) -> np.ndarray:
        """:meth:`unphysical` elementwise over cases (arrays of one shape)."""
        bound, height = self.tilt_bound, self.max_height_error * wheel_radius
        return ((tractor_tilt > bound) | (trailer_tilt > bound)
                | ~(np.abs(height_p - wheel_radius) <= height)
                | ~(np.abs(height_q - wheel_radius) <= height))

    def verdict(self, sd: Sequence[float], t: float, sensors: SensorAddresses,
                wheel_radius: float) -> tuple[Status, str]:
        """Why the sensor reading ``sd`` is not a robot on its wheels, as (status, message):
        ``diverged`` for non-finite values or a body sunk into the floor, ``tipped`` for a
        body tipped over or the robot off the ground."""
        if not math.isfinite(sum(sd)):
            return Status.DIVERGED, f"non-finite sensor values at t = {t:.6g} s"
        p, q = sensors.tractor_quat, sensors.trailer_quat
        up = 1.0 - 2.0 * (sd[p + 1] ** 2 + sd[p + 2] ** 2)  # world z of the tractor z axis
        up0 = 1.0 - 2.0 * (sd[q + 1] ** 2 + sd[q + 2] ** 2)
        if min(up, up0) <= math.cos(self.max_tilt):
            tilt = math.degrees(math.acos(max(-1.0, min(1.0, min(up, up0)))))
            body = "tractor" if up <= up0 else "trailer"
            return Status.TIPPED, (f"the {body} tipped over at t = {t:.6g} s: tilt "
                                   f"{tilt:.1f} deg > {math.degrees(self.max_tilt):.1f} deg")
        r = wheel_radius
        zp, zq = sd[sensors.tractor_pos + 2], sd[sensors.trailer_pos + 2]
        heights = (f"height of P {zp:.4g} m, of Q {zq:.4g} m, expected {r:.4g} +- "
                   f"{self.max_height_error * r:.3g} m")
        if min(zp, zq) < r - self.max_height_error * r:
            return Status.DIVERGED, f"the robot sank into the floor at t = {t:.6g} s: {heights}"
        return Status.TIPPED, f"the robot left the ground at t = {t:.6g} s: {heights}"


@dataclass(frozen=True)
class SensorAddresses:
    """Addresses in ``sensordata`` of the model's pose and velocity sensors (world frame):
    position, orientation (w, x, y, z), linear and angular velocity of P and of Q."""

    tractor_pos: int
    tractor_quat: int
    tractor_linvel: int
    tractor_angvel: int
    trailer_pos: int
    trailer_quat: int
    trailer_linvel: int
    trailer_angvel: int

    @classmethod
    def of(cls, index: ModelIndex) -> SensorAddresses:
        """The addresses in ``index``'s model; they must be one block at the start of
        ``sensordata`` in the order of :data:`names.SENSORS` (read as one slice)."""
        found = cls(*(index.sensor(n) for n in names.SENSORS))
        expected = 0
        for name, adr in zip(names.SENSORS, vars(found).values(), strict=True):
            if adr != expected:
                raise ModelError(f"sensor {name!r} is at sensordata[{adr}], expected "
                                 f"[{expected}]: the pose sensors must come first, in the "
                                 "order of names.SENSORS")
            expected += index.sensor_dim(name)
        return found

    @property
    def end(self) -> int:
        """One past the last of these values: they are the first block of ``sensordata``."""
        return self.trailer_angvel + 3
