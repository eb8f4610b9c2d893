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
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ttwr_mj.core.angles import atan2_array, wrap, wrap_array, yaw, yaw_array
from ttwr_mj.core.contract import observation_type
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import Ground, MotorParams, MujocoSettings, RobotParams
from ttwr_mj.core.topology import TRACTOR_POSE, Topology, Trailer, hitch_suffix
from ttwr_mj.core.trajectory import BASE_COLUMNS, Status
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.contacts import (
    HEAD,
    CaseConstants,
    Sampler,
    contact_columns,
    ground_friction,
)
from ttwr_mj.plants.mujoco.index import ModelIndex
from ttwr_mj.plants.mujoco.plant import LIMITS, MujocoPlant

__all__ = ["ChainReader", "MujocoChainPlant", "link_angles"]


def link_angles(xa: Any, ya: Any, yaw_a: Any, xq: Any, yq: Any, yaw_q: Any) -> tuple:
    """(phi, beta) of a hitch: the hitch angle wrap(yaw_a - yaw_q) between the body ahead
    (its hitch point (xa, ya), yaw_a) and the trailer (its axle midpoint Q = (xq, yq), yaw_q),
    and the direction of the link from Q to the hitch point relative to the trailer's
    heading; floats, or arrays of one shape (the same values)."""
    if isinstance(xa, np.ndarray):
        return (wrap_array(yaw_a - yaw_q),
                wrap_array(atan2_array(ya - yq, xa - xq) - yaw_q))
    return wrap(yaw_a - yaw_q), wrap(math.atan2(ya - yq, xa - xq) - yaw_q)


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
        #: sensordata addresses of the pose sensors: position (x, y, z) and orientation
        #: (w, x, y, z) of the tractor, then of each trailer
        self.positions = [index.sensor(names.TRACTOR_POS_SENSOR),
                          *(index.sensor(t.sensors[0]) for t in chain)]
        self.orientations = [index.sensor(names.TRACTOR_QUAT_SENSOR),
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
        p, q = self.positions[0], self.orientations[0]
        tractor = (float(sd[p]), float(sd[p + 1]), yaw(*sd[q:q + 4].tolist()))
        xs, ys, yaws, phis, betas = self.bodies(np.asarray(sd)[None])
        poses = [float(v[0, k]) for k in range(len(self._hitch)) for v in (xs, ys, yaws)]
        hitches = [float(v[0, k]) for k in range(len(self._hitch)) for v in (phis, betas)]
        return dict(zip(self.columns, (*tractor, *poses, *hitches), strict=True))

    def bodies(self, sd: np.ndarray) -> tuple[np.ndarray, ...]:
        """Each trailer's axle midpoint Q_k (x, y), yaw (wrapped), hitch angle phi_k and
        steering angle beta_k from sensor readings ``sd`` (S, nsensordata): five arrays
        (S, N), trailer k in column k (see the module docstring for the meanings;
        :func:`link_angles`)."""
        pos = np.array(self.positions)
        quat = np.array(self.orientations)
        x, y = sd[:, pos], sd[:, pos + 1]
        yaws = yaw_array(sd[:, quat], sd[:, quat + 1], sd[:, quat + 2], sd[:, quat + 3])
        phi, beta = link_angles(x[:, :-1], y[:, :-1], yaws[:, :-1], x[:, 1:], y[:, 1:],
                                yaws[:, 1:])
        return x[:, 1:], y[:, 1:], yaws[:, 1:], phi, beta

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


class MujocoChainPlant(MujocoPlant):
    """The MuJoCo plant of a train (implements :class:`ttwr_mj.plants.base.Plant`): the
    robot and its further ``trailers`` (trailer k + 1 hitched at Q_k), one model of the
    whole chain (:func:`~ttwr_mj.plants.mujoco.mjcf.build_model` of its topology).

    It is :class:`~ttwr_mj.plants.mujoco.plant.MujocoPlant` with the chain read on top: the
    first trailer's values as there, the contact columns of every wheel of the chain, and
    each further trailer's pose, hitch and gear residual, read by :class:`ChainReader`'s
    meanings (:attr:`columns` end with ``x{k}, y{k}, theta{k}`` of each further trailer,
    then ``phi_{k}, beta_{k}`` of each further hitch, then ``gear_residual_{k}``; a yaw
    theta{k} is continuous: theta{k-1} - phi_k). :meth:`measure` returns the record of
    :func:`~ttwr_mj.core.contract.observation_type`. A further trailer tipped over or off
    the ground is ``tipped``, its non-finite reading ``diverged``, as for the first. Its
    further hitches start straight (:meth:`reset` takes the first hitch's angle).
    """

    _reader: ChainReader | None = None  # set once the model is built
    _further: tuple[tuple[int, int], ...] = ()  # each further hitch's two hinge addresses

    def __init__(
        self,
        robot: RobotParams,
        trailers: tuple[Trailer, ...],
        settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen, never mutated)
        scene: str | Path | None = None,
        motor: MotorParams | None = None,
        ground: Ground = Ground(),  # noqa: B008 (frozen, never mutated)
    ) -> None:
        own = robot.topology
        topology = Topology(own.tractor, (*own.trailers, *trailers))
        super().__init__(robot, settings, scene, motor, ground, topology=topology)
        self._reader = reader = ChainReader(self.model, topology, settings, ground)
        index = ModelIndex(self.model)
        count = len(topology.trailers)
        #: the sensor addresses of each further trailer's position and orientation
        self._addresses = list(zip(reader.positions[2:], reader.orientations[2:],
                                   strict=True))
        self._further = tuple((index.qpos(names.trailer_names(k).hitch),
                               index.qpos(names.trailer_names(k).hinge))
                              for k in range(1, count))
        self._mus = np.array([t.mu for t in topology.trailers[1:]])
        self.observation_type = observation_type(count)
        poses = [c for k in range(1, count) for c in topology.trailer_pose(k)]
        hitches = [c for k in range(1, count) for c in topology.hitch(k)]
        gears = [f"gear_residual{hitch_suffix(k)}" for k in range(1, count)]
        base = [c for c in BASE_COLUMNS if c not in ("T_r", "T_l")]
        self.columns = (*base, *contact_columns(topology.wheels()), "gear_residual", *poses,
                        *hitches, *gears)
        self.reset(0.0, 0.0, 0.0, 0.0)

    def measure(self) -> tuple:
        """The chain's observation: :meth:`MujocoPlant.measure`'s fields, then each further
        hitch's (phi_k, beta_k) and trailer's (x{k}, y{k}, theta{k}) in their places."""
        first = super().measure()
        hitches, poses = self._tail
        return self.observation_type(*first[:6], *hitches, *first[6:12], *poses, self.path)

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> tuple | None:
        """:meth:`MujocoPlant.advance`, observed as :meth:`measure`."""
        if super().advance(torque_right, torque_left, record_next) is None:
            return None
        return self.measure()

    def decode(self, samples: Sequence[tuple]) -> np.ndarray:
        """:meth:`MujocoPlant.decode`'s rows and the further trailers' columns."""
        rows = super().decode(samples)
        sd = np.array([sample[1] for sample in samples], dtype=float)
        theta0 = np.array([sample[0][2] for sample in samples], dtype=float)
        return np.concatenate([rows, self._further_columns(sd, theta0)], axis=1)

    def meta(self) -> dict[str, Any]:
        """:meth:`MujocoPlant.meta` and the further trailers."""
        return {**super().meta(), "trailers": [asdict(t) for t in self.topology.trailers[1:]]}

    def _further_columns(self, sd: np.ndarray, theta0: np.ndarray) -> np.ndarray:
        """Columns (S, 6 (N - 1)) of the further trailers from readings ``sd`` (S, nsd) and
        trailer 0's continuous yaw ``theta0`` (S,): poses, hitches, gear residuals."""
        assert self._reader is not None
        x, y, _, phi, beta = self._reader.bodies(sd)
        theta = np.empty_like(phi[:, 1:])
        ahead = theta0
        for k in range(theta.shape[1]):  # one subtraction a hitch, as _update makes them
            theta[:, k] = ahead = ahead - phi[:, k + 1]
        poses = np.stack([x[:, 1:], y[:, 1:], theta], axis=2).reshape(len(sd), -1)
        hitches = np.stack([phi[:, 1:], beta[:, 1:]], axis=2).reshape(len(sd), -1)
        gears = np.abs(wrap_array(beta[:, 1:] - self._mus * phi[:, 1:]))
        return np.concatenate([poses, hitches, gears], axis=1)

    def _place_hinges(self, phi: float) -> None:
        """The first hitch at phi on the gear, the further ones straight."""
        super()._place_hinges(phi)
        for hitch, hinge in self._further:
            self.data.qpos[hitch] = 0.0
            self.data.qpos[hinge] = 0.0

    def _update(self) -> None:
        """:meth:`MujocoPlant._update`, then the further trailers' values and checks, in
        plain floats (a few microseconds a trailer: the hot path)."""
        super()._update()
        if self._reader is None:
            return
        sd = self.data.sensordata
        hitches: list[float] = []
        poses: list[float] = []
        xa, ya, yaw_a, theta = self._x0, self._y0, self._theta0_raw, self._theta0
        for k, (p, q) in enumerate(self._addresses, start=1):
            x, y, z = sd[p:p + 3].tolist()
            qw, qx, qy, qz = sd[q:q + 4].tolist()
            yaw_q = yaw(qw, qx, qy, qz)
            phi, beta = link_angles(xa, ya, yaw_a, x, y, yaw_q)
            theta = theta - phi
            hitches += (phi, beta)
            poses += (x, y, theta)
            tilt = qx * qx + qy * qy
            if not self._bad and LIMITS.unphysical(tilt, tilt, z, z, self._r):
                finite = math.isfinite(x + y + z + qw + qx + qy + qz)
                self._bad = (Status.TIPPED if finite else Status.DIVERGED,
                             f"trailer {k} tipped over or left the ground at t = "
                             f"{self._t:.6g} s" if finite else
                             f"non-finite sensor values at t = {self._t:.6g} s")
            xa, ya, yaw_a = x, y, yaw_q
        self._tail = (hitches, poses)
