"""Finding the model file, and named lookups in its :class:`mujoco.MjSpec`."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco

from ttwr_mj.core.errors import ModelError, ParameterError
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.topology import Topology
from ttwr_mj.plants.mujoco import names

#: MuJoCo's integrator and cone of each name of MujocoSettings.integrator, .cone.
MJ_INTEGRATORS = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}
MJ_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC,
            "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}


def topology_of(robot: RobotParams | Topology) -> Topology:
    """The robot's :class:`~ttwr_mj.core.topology.Topology`: ``robot`` itself, or a
    :class:`~ttwr_mj.core.params.RobotParams`' one-trailer topology.

    Raises
    ------
    ParameterError
        If ``robot`` is neither.
    """
    if isinstance(robot, RobotParams):
        return robot.topology
    if not isinstance(robot, Topology):
        raise ParameterError(f"robot = {robot!r} must be a RobotParams or a Topology")
    return robot


def find_model_file(name: str | Path) -> Path:
    """Resolve a model file: an existing path, or a file name in ``models/`` (".xml" optional).

    Raises
    ------
    ModelError
        If no such file exists; the message lists the models that do.
    """
    if not isinstance(name, str | Path) or not str(name):
        raise ModelError(f"model file {name!r} must be a non-empty path")
    path = Path(name)
    candidates = [path]
    if not path.is_absolute() and path.parent == Path("."):
        candidates.append(names.MODELS_DIR / path)
        if path.suffix != ".xml":
            candidates.append(names.MODELS_DIR / f"{path}.xml")
    for candidate in candidates:
        if candidate.is_file():
            return candidate.resolve()
    available = ", ".join(sorted(p.name for p in names.MODELS_DIR.glob("*.xml")))
    raise ModelError(
        f"model file {str(name)!r} not found (models in {names.MODELS_DIR}: {available})"
    )


class SpecElements:
    """Named lookups in an :class:`mujoco.MjSpec` that raise instead of returning None.

    ``spec.body(name)`` returns None for a missing name; these raise :class:`ModelError`
    naming the element kind, the name and the file (the pattern of mujoco sysid's
    ``model_modifier.py``).
    """

    def __init__(self, spec: mujoco.MjSpec, path: str | Path):
        self.spec = spec
        self.path = str(path)

    def _get(self, kind: str, name: str) -> Any:
        element = getattr(self.spec, kind)(name)
        if element is None:
            raise ModelError(f"{kind} {name!r} not found in {self.path}")
        return element

    def body(self, name: str) -> mujoco.MjsBody:
        return self._get("body", name)

    def joint(self, name: str) -> mujoco.MjsJoint:
        return self._get("joint", name)

    def geom(self, name: str) -> mujoco.MjsGeom:
        return self._get("geom", name)

    def site(self, name: str) -> mujoco.MjsSite:
        return self._get("site", name)

    def equality(self, name: str) -> mujoco.MjsEquality:
        return self._get("equality", name)

    def actuator(self, name: str) -> mujoco.MjsActuator:
        return self._get("actuator", name)

    def sensor(self, name: str) -> mujoco.MjsSensor:
        return self._get("sensor", name)

    def camera(self, name: str) -> mujoco.MjsCamera:
        return self._get("camera", name)

    def key(self, name: str) -> mujoco.MjsKey:
        return self._get("key", name)

    def pair(self, name: str) -> mujoco.MjsPair:
        return self._get("pair", name)

    def check_all(self, topology: Topology) -> None:
        """Raise :class:`ModelError` for the first element of the model of ``topology``
        (:func:`ttwr_mj.plants.mujoco.names.element_names`) missing."""
        for kind, group in names.element_names(topology).items():
            for name in group:
                self._get(kind, name)


_JOINT_QPOS = {mujoco.mjtJoint.mjJNT_FREE: 7, mujoco.mjtJoint.mjJNT_BALL: 4,
               mujoco.mjtJoint.mjJNT_SLIDE: 1, mujoco.mjtJoint.mjJNT_HINGE: 1}


def qpos_size(spec: mujoco.MjSpec) -> int:
    """nq of the spec: the qpos sizes of its joints."""
    return sum(_JOINT_QPOS[j.type] for j in spec.joints)


def qpos_address(spec: mujoco.MjSpec, joint_name: str) -> int:
    """qpos address of a joint from the spec's joints in tree order (checked after compiling)."""
    adr = 0
    for joint in spec.joints:
        if joint.name == joint_name:
            return adr
        adr += _JOINT_QPOS[joint.type]
    raise ModelError(f"joint {joint_name!r} not found")
