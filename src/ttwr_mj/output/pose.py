"""The MuJoCo model posed from a trajectory of any engine: a
:class:`~ttwr_mj.output.video.Recording` that :class:`~ttwr_mj.output.video.RunView` draws
with the overlays of a MuJoCo run.

A MuJoCo run is recorded live (:func:`ttwr_mj.studies.videos.record`: the state ``qpos`` of the
contact dynamics at each frame time); a run of another engine (the slip-free plant, the tyre
plant) has only its trajectory's columns. :class:`Poser` turns those into ``qpos`` of the MuJoCo
model of the same robot:

- the rest pose: the model settled on its wheels at the origin under zero torque
  (:meth:`ttwr_mj.plants.mujoco.plant.MujocoPlant.reset`): the tractor's height, pitch and roll,
  the link's pitch and roll and the casters' spring slides keep their values there;
- the tractor's free joint: P = (x, y) at the rest height, the yaw theta (a rotation of the rest
  attitude about the vertical);
- the hitch hinge psi1 = beta - phi and the trailer hinge psi2 = -beta (the plant's reset), from
  the trajectory's phi and beta (beta = mu phi on the slip-free plant; the gear's residual is
  drawn on MuJoCo); on a train (:class:`~ttwr_mj.plants.mujoco.chain.MujocoChainPlant`) each
  hitch k's hinges alike from its phi_{k} and beta_{k} (``trailer_names(k).hitch`` and
  ``.hinge``), so that each trailer's body takes its pose x{k}, y{k}, theta{k};
- the spin of each wheel about its axle: a driven wheel's angle integrated (trapezoid rule) from
  its recorded spin rate (``spin_tractor_right``, ``spin_tractor_left``: a wheel that spins in
  slip turns faster than it rolls), a trailer wheel's the distance its centre rolled along its
  trailer's heading, Q_k's advance -+ d/2 times the trailer's turn (right, left), over its
  rolling radius (from its centre to its contact point at rest: r less half its soft
  contact's penetration).

:func:`posed_recording` samples the columns at the frame times t_k = k / fps (linear
interpolation; the angles unwrapped first), for the frames of a MuJoCo run of the same length
(:class:`~ttwr_mj.studies.videos.FrameRecorder`: up to half a control period past the last
sample).
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import mujoco
import numpy as np

from ttwr_mj.core.params import DRIVEN_WHEELS
from ttwr_mj.core.topology import TRACTOR_POSE, Topology, axle_wheels, pose_names, trailer_body
from ttwr_mj.core.trajectory import Status, Trajectory
from ttwr_mj.output.video import Recording, recording_of
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.plant import MujocoPlant

__all__ = ["Poser", "angle_columns", "frame_times", "pose_columns", "posed_recording"]


def angle_columns(topology: Topology) -> tuple[str, ...]:
    """The angle columns of a trajectory of ``topology``'s robot, unwrapped before they are
    interpolated: the yaws (theta, theta0, theta1, ...) and every hitch's phi and beta."""
    yaws = (pose_names(k)[2] for k in range(len(topology.trailers)))
    return (TRACTOR_POSE[2], *yaws, *topology.hitches())


def pose_columns(topology: Topology) -> tuple[str, ...]:
    """The columns a pose of ``topology``'s robot is made of (besides t): the tractor's and
    each trailer's pose, each hitch's phi and beta and the driven wheels' spins."""
    return (*TRACTOR_POSE, *topology.trailer_poses(), *topology.hitches(),
            *(f"spin_{w}" for w in DRIVEN_WHEELS))


class Poser:
    """Poses ``plant``'s model (a :class:`~ttwr_mj.plants.mujoco.plant.MujocoPlant` of the
    run's robot, a train's :class:`~ttwr_mj.plants.mujoco.chain.MujocoChainPlant`) from
    trajectory columns (see the module notes).

    Making one resets ``plant`` to its rest pose at the origin (its settling run, about 0.1 s
    of simulated time); the plant is not stepped afterwards.
    """

    def __init__(self, plant: MujocoPlant) -> None:
        plant.reset(0.0, 0.0, 0.0, 0.0)
        self.plant = plant
        self.rest = plant.data.qpos.copy()
        topology = plant.topology
        self.angles, self.columns = angle_columns(topology), pose_columns(topology)
        index = plant.index
        self._root = index.qpos(names.ROOT_JOINT)
        chain = [names.trailer_names(k) for k in range(len(topology.trailers))]
        self._hinges = [(index.qpos(t.hitch), index.qpos(t.hinge), *topology.hitch(k))
                        for k, t in enumerate(chain)]
        self._wheels = {w: index.qpos(names.WHEEL_JOINT.format(w)) for w in topology.wheels()}
        # each trailer's wheels, right then left, with its pose and its half track d / 2
        self._axles = [(axle_wheels(trailer_body(k)), pose_names(k), trailer.track / 2.0)
                       for k, trailer in enumerate(topology.trailers)]
        # a trailer wheel's rolling radius: from its centre to its contact point at rest,
        # which MuJoCo puts midway through the penetration delta (about 4e-5 m): r - delta / 2,
        # the mean of r and the centre's height h = r - delta
        data = mujoco.MjData(plant.model)
        data.qpos[:] = self.rest
        mujoco.mj_kinematics(plant.model, data)
        self.rolling_radius = {
            w: 0.5 * (topology.axle(w).wheel.radius
                      + float(data.xpos[index.body(names.WHEEL_BODY.format(w)), 2]))
            for wheels, _, _ in self._axles for w in wheels}

    def wheel_angles(self, data: Mapping[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Each wheel's spin angle [rad] at the rows of ``data`` (a run's columns from its
        start, in time order), from 0 at the first row (module notes)."""
        t = np.asarray(data["t"], dtype=float)
        dt = np.diff(t)
        angles = {}
        for w in DRIVEN_WHEELS:
            spin = np.asarray(data[f"spin_{w}"], dtype=float)
            angles[w] = _cumulative(0.5 * (spin[1:] + spin[:-1]) * dt)
        for wheels, (xs, ys, ths), half_track in self._axles:
            yaw = np.unwrap(np.asarray(data[ths], dtype=float))
            heading = 0.5 * (yaw[1:] + yaw[:-1])
            advance = np.diff(data[xs]) * np.cos(heading) + np.diff(data[ys]) * np.sin(heading)
            turn = np.diff(yaw)
            for w, side in zip(wheels, (-1.0, 1.0), strict=True):
                angles[w] = _cumulative(advance - side * half_track * turn) / self.rolling_radius[w]
        return angles

    def qpos(self, data: Mapping[str, np.ndarray], times: np.ndarray | None = None
             ) -> np.ndarray:
        """(N, nq) poses of the model at ``times`` [s] (None: at the rows of ``data``), from
        a run's columns ``data`` (at least t and :attr:`columns`: the poses, the hitches'
        phi and beta and the driven wheels' spins, each (M,), from the run's start in time
        order)."""
        rows = {c: np.asarray(data[c], dtype=float) for c in ("t", *self.columns)}
        for c in self.angles:
            rows[c] = np.unwrap(rows[c])
        rows.update({f"angle_{w}": a for w, a in self.wheel_angles(rows).items()})
        if times is not None:
            rows = {c: np.interp(times, rows["t"], v) for c, v in rows.items()}
        qpos = np.tile(self.rest, (len(rows["t"]), 1))
        a = self._root
        qpos[:, a] = rows["x"]
        qpos[:, a + 1] = rows["y"]
        # the rest attitude (w, x, y, z), turned by theta about the vertical: (c, 0, 0, s) * q
        c, s = np.cos(rows["theta"] / 2.0), np.sin(rows["theta"] / 2.0)
        w, x, y, z = self.rest[a + 3:a + 7]
        qpos[:, a + 3:a + 7] = np.column_stack([c * w - s * z, c * x - s * y, c * y + s * x,
                                                c * z + s * w])
        for hitch, hinge, phi, beta in self._hinges:
            qpos[:, hitch] = rows[beta] - rows[phi]
            qpos[:, hinge] = -rows[beta]
        for wheel, adr in self._wheels.items():
            qpos[:, adr] = self.rest[adr] + rows[f"angle_{wheel}"]
        return qpos

    def recording(self, data: Mapping[str, np.ndarray], status: Status, message: str,
                  fps: float | None = None) -> Recording:
        """The :class:`~ttwr_mj.output.video.Recording` of a run with the columns ``data``
        that ended with ``status`` and ``message``: at the frame times of ``fps``
        (:func:`frame_times`), or at its rows (None); its columns are ``data``'s at the
        same times (interpolated, the angles unwrapped)."""
        if fps is None:
            frames = {c: np.asarray(v, dtype=float) for c, v in data.items()}
            qpos = self.qpos(data)
        else:
            times = frame_times(float(data["t"][-1]), fps, self.plant.control_period)
            frames = {c: np.interp(times, data["t"],
                                   np.unwrap(v) if c in self.angles
                                   else np.asarray(v, dtype=float))
                      for c, v in data.items()}
            frames["t"] = times
            qpos = self.qpos(data, times)
        return recording_of(self.plant, qpos, frames, status, message)


def frame_times(t_last: float, fps: float, control_period: float) -> np.ndarray:
    """The frame times t_k = k / fps [s] of a run whose last sample is at ``t_last``: those a
    MuJoCo run's recorder takes (a frame up to half a ``control_period`` past the last
    sample, where the pose holds the last sample's)."""
    count = math.floor((t_last + 0.5 * control_period) * fps + 1e-9) + 1
    return np.arange(count) / fps


def posed_recording(plant: MujocoPlant, trajectory: Trajectory, fps: float) -> Recording:
    """The recording at ``fps`` of ``trajectory`` (a :class:`~ttwr_mj.core.trajectory.Trajectory`
    of any engine) on ``plant``'s model (:class:`Poser`)."""
    return Poser(plant).recording(trajectory.data, trajectory.status, trajectory.message, fps)


def _cumulative(steps: np.ndarray) -> np.ndarray:
    """Running sums of ``steps`` (M - 1,) from 0: (M,)."""
    return np.concatenate([[0.0], np.cumsum(steps)])
