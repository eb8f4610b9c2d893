"""Reading the MuJoCo model of a chain: the tractor's and every trailer's pose, by the names
of the robot's topology.

The model of a tractor and N trailers is :func:`ttwr_mj.plants.mujoco.mjcf.build_model` of a
:class:`~ttwr_mj.core.topology.Topology` (trailer k + 1 hitched at the axle midpoint Q_k of
trailer k, one gear equality per hitch; ``docs/model.md``, "The MuJoCo model of a chain").
:class:`ChainReader` places such a model at rest and reads its state as the trajectory's
pose columns (:meth:`~ttwr_mj.core.topology.Topology.base_columns`), with the meanings they
have for one trailer (:class:`~ttwr_mj.plants.mujoco.plant.MujocoPlant`): P = (x, y) and the
tractor's yaw theta; Q_k = (x{k}, y{k}) and trailer k's yaw theta{k}; hitch k's angle
phi_k = wrap(theta_{k-1} - theta_k) (theta_{-1} = theta, the tractor's) and its steering
angle beta_k, the direction of the link from Q_k to the hitch point (P, or Q_{k-1}) relative
to trailer k's heading, both from the bodies' world poses. The gear makes beta_k = mu_k
phi_k; :meth:`ChainReader.gear_residuals` measures how well. :meth:`ChainReader.contacts`
decodes the contact columns of every wheel of the chain, with the meanings of
:mod:`ttwr_mj.plants.mujoco.contacts` (``lat_slip_trailer_1_right``, ...).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ttwr_mj.core.angles import wrap, yaw
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import Ground, MujocoSettings
from ttwr_mj.core.topology import TRACTOR_POSE, Topology
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.contacts import HEAD, CaseConstants, Sampler, contact_columns
from ttwr_mj.plants.mujoco.index import ModelIndex
from ttwr_mj.plants.mujoco.plant import ground_friction

__all__ = ["ChainReader"]


class ChainReader:
    """The poses of the tractor and of each trailer of ``topology`` in ``model`` (its
    :func:`~ttwr_mj.plants.mujoco.mjcf.build_model` with ``settings`` and ``ground``), read
    from the pose sensors, and the contact columns of its wheels.

    Ids and addresses are resolved once; :meth:`pose` and :meth:`contacts` read one
    ``MjData``, whose sensors describe the state after ``mj_forward`` (or ``mj_step1``).
    """

    def __init__(self, model: mujoco.MjModel, topology: Topology,
                 settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen)
                 ground: Ground = Ground()) -> None:  # noqa: B008 (frozen, never mutated)
        index = ModelIndex(model)
        self.model, self.topology = model, topology
        chain = [names.trailer_names(k) for k in range(len(topology.trailers))]
        self._pos = [index.sensor(names.TRACTOR_POS_SENSOR),
                     *(index.sensor(t.sensors[0]) for t in chain)]
        self._quat = [index.sensor(names.TRACTOR_QUAT_SENSOR),
                      *(index.sensor(t.sensors[1]) for t in chain)]
        self._hitch = [index.qpos(t.hitch) for t in chain]
        self._hinge = [index.qpos(t.hinge) for t in chain]
        self._root = index.qpos(names.ROOT_JOINT)
        self._mu = np.array([t.mu for t in topology.trailers])
        self.columns = (*TRACTOR_POSE, *topology.trailer_poses(), *topology.hitches())
        self.sampler = Sampler(index, settings.wheel_shape, CaseConstants(
            topology.trailers[0].mu, topology.tractor.wheel.radius, ground.patches,
            ground_friction(model, ground.patches)), topology.wheels())
        self.contact_columns = contact_columns(topology.wheels())

    def reset(self, data: mujoco.MjData, x: float = 0.0, y: float = 0.0, theta: float = 0.0,
              phi: tuple[float, ...] | None = None) -> None:
        """Place the chain at rest: P at (x, y) at the wheel radius above the floor, the
        tractor's yaw theta, hitch k at ``phi[k]`` (default all 0, straight) with its hinges
        on the gear (hitch psi1 = (mu_k - 1) phi_k, trailer hinge psi2 = -mu_k phi_k, so
        beta_k = mu_k phi_k exactly); then ``mj_forward``.

        Raises
        ------
        ParameterError
            ``phi`` of the wrong length, or a hitch with |mu_k phi_k| >= pi/2.
        """
        count = len(self.topology.trailers)
        phi = (0.0,) * count if phi is None else tuple(phi)
        if len(phi) != count:
            raise ParameterError(f"has {len(phi)} angles, the chain {count} hitches",
                                 owner="ChainReader.reset", field="phi", value=phi,
                                 valid=f"{count} angles")
        mujoco.mj_resetData(self.model, data)
        a = self._root
        data.qpos[a:a + 7] = (x, y, self.topology.tractor.wheel.radius, math.cos(theta / 2),
                              0.0, 0.0, math.sin(theta / 2))
        for k, (angle, mu) in enumerate(zip(phi, self._mu, strict=True)):
            if abs(mu * angle) >= math.pi / 2:
                raise ParameterError("is out of range: |beta_k| = |mu_k phi_k| must be < pi/2",
                                     owner="ChainReader.reset", field=f"phi[{k}]",
                                     value=angle, valid="|mu_k phi_k| < pi/2")
            data.qpos[self._hitch[k]] = (mu - 1.0) * angle
            data.qpos[self._hinge[k]] = -mu * angle
        mujoco.mj_forward(self.model, data)

    def pose(self, data: mujoco.MjData) -> dict[str, float]:
        """The pose columns (:attr:`columns`: x, y, theta, then x{k}, y{k}, theta{k} of each
        trailer, then phi and beta of each hitch) of ``data``'s sensors; yaws wrapped into
        [-pi, pi]."""
        sd = data.sensordata
        points = [(float(sd[p]), float(sd[p + 1])) for p in self._pos]
        yaws = [yaw(*sd[q:q + 4].tolist()) for q in self._quat]
        poses = [v for k in range(1, len(points)) for v in (*points[k], yaws[k])]
        hitches = []
        for k in range(1, len(points)):
            (xa, ya), (xq, yq) = points[k - 1], points[k]
            hitches += [wrap(yaws[k - 1] - yaws[k]), wrap(math.atan2(ya - yq, xa - xq) - yaws[k])]
        values = (*points[0], yaws[0], *poses, *hitches)
        return dict(zip(self.columns, values, strict=True))

    def gear_residuals(self, data: mujoco.MjData) -> np.ndarray:
        """|beta_k - mu_k phi_k| [rad] of each hitch, from the bodies' world poses."""
        pose = self.pose(data)
        hitches = [self.topology.hitch(k) for k in range(len(self.topology.trailers))]
        return np.array([abs(wrap(pose[beta] - mu * pose[phi]))
                         for (phi, beta), mu in zip(hitches, self._mu, strict=True)])

    def contacts(self, data: mujoco.MjData) -> dict[str, float]:
        """The contact columns (:attr:`contact_columns`: lat_slip, long_slip, load,
        friction_use and slip_power of every wheel, the casters' loads, the drives' spins) of
        ``data``, whose forces are those of its last ``mj_forward``."""
        sample = self.sampler.gather(np.zeros(len(HEAD)), data.sensordata, data.xmat,
                                     data.xpos, data.cvel, data.subtree_com)
        block = self.sampler.contact_block(sample)
        return dict(zip(self.contact_columns, block.tolist(), strict=True))
