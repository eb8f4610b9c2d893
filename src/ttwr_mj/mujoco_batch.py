"""Batched MuJoCo physics: many cases of one scenario stepped together by ``mujoco.batch``.

:class:`BatchMujocoPlant` implements :class:`ttwr_mj.grid.BatchPlant`, so the batched MuJoCo
closed loop is the same runner as the vectorised slip-free grid,
:func:`ttwr_mj.grid.run_batch_closed_loop`, with the controller called once per control period
on arrays of the N cases (:class:`~ttwr_mj.controller.Controller`'s array path).

How the cases are batched
-------------------------
``mujoco.batch.Batch(model, nsim, nthread, persistent=True)`` keeps one ``MjData`` per
simulation and steps them on native threads. It can run each simulation on a model of its own
(``Batch.set_models``) as long as the models share their structure (the sizes of everything
MjData holds). Friction *can* differ per simulation (``Batch.expand('geom_friction')`` would
do it too), but this module compiles one model per case with
:func:`ttwr_mj.mjcf.build_spec`, exactly as :class:`~ttwr_mj.mujoco_plant.MujocoPlant` does,
so that any parameter the spec writes (friction, mu, a, masses) may differ between the cases
and no field of a compiled model is ever edited. The cases of one batch must share the
control period (timestep and substeps); the controller further needs one path, speed target
and set of gains (:func:`run_batch`).

Each case starts from the state its own :class:`~ttwr_mj.mujoco_plant.MujocoPlant` reaches in
``reset`` (placement and settling), copied with ``mj_getState(mjSTATE_INTEGRATION)``. A
control period is ``Batch.step(ids, nstep=control_substeps, stage=mjSTAGE_VEL)``: the same
calls as the plant's ``mj_step2``/``mj_step1`` pairs, so a case's physics is bit-identical to
the plant's under the same torques (``tests/test_friction.py`` checks it).

Contact columns
---------------
The batch cannot hand out ``data.contact`` or ``efc_force`` (arena fields), so the model of a
batch gets MuJoCo ``contact`` sensors between the floor and each tire and caster (added to the
spec here, after the model's own sensors; they do not act on the dynamics; see
:func:`build_batch_model`). When a sample is recorded the live cases are brought to
``mj_forward`` (which changes no state), so that the forces are those of the current state
under the last torques, as the plant's are (the step before a recorded sample ends with
``mj_forward``, stage ACC, so no separate call is needed). A sample is the raw sensor and
frame values, gathered in one copy; the columns are computed from many samples at once
(:meth:`BatchMujocoPlant.decode`, called by the runner's recorder). The columns mean what
:meth:`MujocoPlant.contact_state` says: the slip is the tire's velocity at the contact point
(the rim point below the centre when not in contact), ``lat_slip`` along the axle (body y),
``long_slip`` rim speed minus ground speed along the heading; ``load`` the normal force,
``friction_use`` = sum |F_t| / (friction * sum F_n).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import mujoco
import mujoco.batch
import numpy as np

from . import names
from .controller import Controller
from .errors import ModelError, ParameterError
from .grid import run_batch_closed_loop
from .mjcf import build_spec, find_model_file
from .model import SlipFreeModel
from .mujoco_plant import MAX_HEIGHT_ERROR, MAX_TILT, MujocoPlant, state_failure
from .params import MujocoSettings, RobotParams
from .scenario import Scenario
from .simulate import make_controller
from .trajectory import Status, Trajectory

#: Contact slots of a wheel's sensors, by wheel shape: an ellipsoid or sphere touches a plane
#: at one point; a cylinder at two on its rim edges (measured), four allowed. A sensor reports
#: how many contacts matched, so :meth:`BatchMujocoPlant.decode` detects an overflow.
CONTACT_SLOTS = {"ellipsoid": 1, "sphere": 1, "cylinder": 4}
#: Contact slots of a caster's sensor (a sphere: one point).
CASTER_SLOTS = 1
#: Sensors added by :func:`build_batch_model`: per wheel a force and a motion sensor, then one
#: force sensor per caster.
FORCE_SENSORS = {w: f"{w}_contact_force" for w in names.WHEELS}
MOTION_SENSORS = {w: f"{w}_contact_motion" for w in names.WHEELS}
CASTER_SENSORS = {"caster": "caster_contact_force", "rear_caster": "rear_caster_contact_force"}
# data bits of a contact sensor (XML data="found force normal tangent linvel") and reductions
_FOUND, _FORCE, _NORMAL, _TANGENT, _LINVEL = 1, 2, 32, 64, 128
_MINDIST, _MAXFORCE = 1, 2
_FORCE_SLOT = 4  # found (1), force (3)
_MOTION_SLOT = 10  # found (1), normal (3), tangent (3), linvel (3)
_TWO_PI = 2.0 * math.pi
_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
_STAGE_ACC = int(mujoco.mjtStage.mjSTAGE_ACC)
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION
_WARNING_NAMES = [mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING))]


def remainder(x: np.ndarray) -> np.ndarray:
    """IEEE remainder of x by 2 pi, elementwise: bit-identical to ``math.remainder(x, 2 pi)``.

    ``np.fmod`` is exact (truncated quotient); shifting a result in (pi, 2 pi) by 2 pi is exact
    too (Sterbenz), which turns it into the round-to-nearest remainder in [-pi, pi].
    """
    r = np.fmod(x, _TWO_PI)
    if np.abs(r).max(initial=0.0) > math.pi:  # rare: only where an angle crosses +-pi
        r = np.where(r > math.pi, r - _TWO_PI, r)
        r = np.where(r < -math.pi, r + _TWO_PI, r)
    return r


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b over the last axis (of size 3); ``np.cross`` costs several times more."""
    a0, a1, a2 = a[..., 0], a[..., 1], a[..., 2]
    b0, b1, b2 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0], axis=-1)


def _add_contact_sensor(spec: mujoco.MjSpec, name: str, geom: str, data: int, reduce: int,
                        slots: int) -> None:
    spec.add_sensor(name=name, type=mujoco.mjtSensor.mjSENS_CONTACT,
                    objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=names.FLOOR_GEOM,
                    reftype=mujoco.mjtObj.mjOBJ_GEOM, refname=geom,
                    intprm=[data, reduce, slots])


def build_batch_model(
    robot: RobotParams, settings: MujocoSettings, scene: str | Path = names.DEFAULT_MODEL,
) -> mujoco.MjModel:
    """The model of :func:`ttwr_mj.mjcf.build_model` plus the contact sensors of a batch.

    Between the floor (first) and each tire (second), ``CONTACT_SLOTS[wheel_shape]`` slots
    each of:

    - ``{wheel}_contact_force``: ``data="found force"``, ``reduce="maxforce"``, evaluated with
      the accelerations: the forces of the last constraint solve (``mj_step`` or
      ``mj_forward``), in the contact frame (normal first);
    - ``{wheel}_contact_motion``: ``data="found normal tangent linvel"``,
      ``reduce="mindist"``, evaluated with the velocities: the contact frame of the current
      collision and the tire's velocity at the contact point relative to the floor.

    and ``data="found force"`` (``CASTER_SLOTS``) for each caster. They are appended after
    the model's own sensors, which keep their addresses, and add no state: the state vector
    (``mjSTATE_INTEGRATION``) is that of the plant's model.
    """
    spec = build_spec(robot, settings, scene)
    slots = CONTACT_SLOTS[settings.wheel_shape]
    for wheel in names.WHEELS:
        geom = names.WHEEL_GEOMS[wheel]
        _add_contact_sensor(spec, FORCE_SENSORS[wheel], geom, _FOUND | _FORCE, _MAXFORCE, slots)
        _add_contact_sensor(spec, MOTION_SENSORS[wheel], geom,
                            _FOUND | _NORMAL | _TANGENT | _LINVEL, _MINDIST, slots)
    for caster, geom in (("caster", names.CASTER_GEOM), ("rear_caster", names.REAR_CASTER_GEOM)):
        _add_contact_sensor(spec, CASTER_SENSORS[caster], geom, _FOUND | _FORCE, _MAXFORCE,
                            CASTER_SLOTS)
    try:
        return spec.compile()
    except ValueError as exc:
        raise ModelError(f"cannot compile the batch model of {find_model_file(scene)}: {exc}") \
            from exc


class BatchMujocoPlant:
    """N TTWRs in MuJoCo stepped together (implements :class:`ttwr_mj.grid.BatchPlant`).

    Parameters
    ----------
    robots, settings:
        One robot and one settings record per case (equal lengths N >= 1). All settings must
        share ``timestep`` and ``control_substeps``.
    scene:
        Model file (a path or a name in ``models/``); default ``models/scene.xml``.
    nthread:
        Native threads of the batch (0: all CPUs). Results do not depend on it.
    deadline:
        A ``time.monotonic()`` value; :meth:`advance` raises :class:`TimeoutError` once it is
        past (checked every 256 control periods). None: no limit.

    Notes
    -----
    A case fails, and is frozen, on the conditions of :meth:`MujocoPlant.failure` (a MuJoCo
    warning, non-finite sensors, tipping past ``MAX_TILT``, P or Q off the ground height by
    more than ``MAX_HEIGHT_ERROR * r``), and with status ``error`` when MuJoCo raises in its
    simulation. The clock ``t`` is the time of the most advanced simulation, which every
    active case shares.
    """

    def __init__(
        self, robots: Sequence[RobotParams], settings: Sequence[MujocoSettings], *,
        scene: str | Path | None = None, nthread: int = 1, deadline: float | None = None,
    ) -> None:
        n = len(robots)
        if n < 1 or len(settings) != n:
            raise ParameterError(f"BatchMujocoPlant needs one settings per robot and at least "
                                 f"one case: got {n} robots, {len(settings)} settings")
        shared = {(s.timestep, s.control_substeps, s.wheel_shape) for s in settings}
        if len(shared) > 1:
            raise ParameterError(f"BatchMujocoPlant: the cases must share timestep, "
                                 f"control_substeps and wheel_shape, got {sorted(shared)}")
        scene = names.DEFAULT_MODEL if scene is None else scene
        self.size = n
        self.robots = tuple(robots)
        self.settings = tuple(settings)
        self.plants = [MujocoPlant(r, s, scene) for r, s in zip(robots, settings, strict=True)]
        self.models = [build_batch_model(r, s, scene) for r, s in zip(robots, settings,
                                                                       strict=True)]
        first = self.plants[0]
        self.columns = first.columns
        self.control_period = first.control_period
        self.nthread = nthread
        self.deadline = deadline
        m = self.models[0]
        if mujoco.mj_stateSize(m, _STATE) != mujoco.mj_stateSize(first.model, _STATE):
            raise ModelError("the batch model's state differs from the plant model's")
        self._nsub = settings[0].control_substeps
        self.batch = mujoco.batch.Batch(m, n, nthread, persistent=True)
        self.batch.set_models(self.models)
        b = self.batch
        self._state = b.state
        self._time = b.bind("time")
        self._ctrl = b.bind("ctrl")
        self._sd = b.bind("sensordata")
        self._cvel = b.bind("cvel")
        self._com = b.bind("subtree_com")
        self._xpos = b.bind("xpos")
        self._xmat = b.bind("xmat")
        self._warnings = b.warning[:, :, 1]  # mjWarningStat (lastinfo, number): the counters

        obj = mujoco.mjtObj

        def oid(kind: mujoco.mjtObj, name: str) -> int:
            i = mujoco.mj_name2id(m, kind, name)
            if i < 0:
                raise ModelError(f"{kind.name} {name!r} not found in the batch model")
            return i

        def adr(name: str) -> int:
            return int(m.sensor_adr[oid(obj.mjOBJ_SENSOR, name)])

        self._act_r = oid(obj.mjOBJ_ACTUATOR, names.MOTOR_RIGHT)
        self._act_l = oid(obj.mjOBJ_ACTUATOR, names.MOTOR_LEFT)
        self._ppos, self._pquat = adr(names.TRACTOR_POS_SENSOR), adr(names.TRACTOR_QUAT_SENSOR)
        self._pvel, self._pang = adr(names.TRACTOR_LINVEL_SENSOR), adr(names.TRACTOR_ANGVEL_SENSOR)
        self._qpos, self._qquat = adr(names.TRAILER_POS_SENSOR), adr(names.TRAILER_QUAT_SENSOR)
        self._slots = k = CONTACT_SLOTS[settings[0].wheel_shape]
        self._force_cols = np.concatenate(
            [np.arange(adr(FORCE_SENSORS[w]), adr(FORCE_SENSORS[w]) + k * _FORCE_SLOT)
             for w in names.WHEELS])
        self._motion_cols = np.concatenate(
            [np.arange(adr(MOTION_SENSORS[w]),
                       adr(MOTION_SENSORS[w]) + k * _MOTION_SLOT)
             for w in names.WHEELS])
        caster_cols = np.concatenate([np.arange(adr(c), adr(c) + CASTER_SLOTS * _FORCE_SLOT)
                                      for c in CASTER_SENSORS.values()])
        self._hot = np.array([*range(self._pquat, self._pquat + 4),
                              *range(self._qquat, self._qquat + 4), self._pvel,
                              self._pvel + 1, self._pang + 2, self._ppos + 2, self._qpos + 2])
        self._wheel_body = np.array([oid(obj.mjOBJ_BODY, names.WHEEL_BODIES[w])
                                     for w in names.WHEELS])
        wheel_root = np.array([int(m.body_rootid[b]) for b in self._wheel_body])
        # what sample() gathers, and where decode() finds it (after the 8 plant values)
        pq = np.array([self._ppos, self._ppos + 1, self._qpos, self._qpos + 1])
        blocks = {"pq": pq, "force": self._force_cols, "motion": self._motion_cols,
                  "casters": caster_cols}
        self._sample_sensors = np.concatenate(list(blocks.values()))
        wb = self._wheel_body[:, None]
        self._axle_idx = (9 * wb + [1, 4, 7]).ravel()  # column y of xmat (row-major 3 x 3)
        self._centre_idx = (3 * wb + np.arange(3)).ravel()
        self._cvel_idx = (6 * wb + np.arange(6)).ravel()
        self._com_idx = (3 * wheel_root[:, None] + np.arange(3)).ravel()
        sizes = {**{k: len(v) for k, v in blocks.items()}, "axle": len(self._axle_idx),
                 "centre": len(self._centre_idx), "cvel": len(self._cvel_idx),
                 "com": len(self._com_idx)}
        start = 8
        self._layout: dict[str, slice] = {}
        for key, size in sizes.items():
            self._layout[key] = slice(start, start + size)
            start += size
        gids = [oid(obj.mjOBJ_GEOM, names.WHEEL_GEOMS[w]) for w in names.WHEELS]
        self._friction = np.array([[mod.geom_friction[g, 0] for g in gids]
                                   for mod in self.models])  # (N, 4)
        self._mu = np.array([r.mu for r in robots])
        self._r = np.array([r.wheel_radius for r in robots])
        self._tilt_bound = (1.0 - math.cos(MAX_TILT)) / 2.0
        self._height_bound = MAX_HEIGHT_ERROR * self._r
        self._calls = 0
        self.reset(0.0, 0.0, 0.0, 0.0)

    # ------------------------------------------------------------------ BatchPlant interface
    def reset(self, x: Any, y: Any, theta: Any, phi: Any) -> None:
        """Place every robot at rest as :meth:`MujocoPlant.reset` does (floats or arrays (N,)).

        Each case's own plant is reset (placement, settling under zero torque, shift back,
        zero velocity, clock 0) and its integration state copied into the batch. A case whose
        settling raised a MuJoCo warning starts failed, as the plant reports it.
        """
        n = self.size
        x, y, theta, phi = (np.broadcast_to(np.asarray(c, dtype=float), (n,))
                            for c in (x, y, theta, phi))
        self._failed = np.zeros(n, dtype=bool)
        self._failures: dict[int, tuple[Status, str]] = {}  # in the order they failed
        self._everyone = np.ones(n, dtype=bool)
        self._warning_count = 0  # sum of the warning counters at the last look
        row = np.empty(self._state.shape[1])
        for i, plant in enumerate(self.plants):
            plant.reset(float(x[i]), float(y[i]), float(theta[i]), float(phi[i]))
            mujoco.mj_getState(plant.model, plant.data, row, _STATE)
            self._state[i] = row
            failure = plant.failure()
            if failure is not None:
                self._fail(i, *failure)
        self._warnings[...] = 0  # the counters of an earlier run
        self.batch.forward()  # mj_forward, as the plant's reset ends: contact sensors current
        self._s = np.zeros(n)
        self._raw = np.stack([theta, theta - phi])  # last wrapped yaws of tractor, trailer
        self._yaw = self._raw.copy()  # continuous yaws theta, theta0
        self._update(np.ones(n, dtype=bool))
        self._clock = float(self._time.max())
        self._forces_current = False  # the last step ended with mj_forward (see advance)

    def measure(self) -> tuple[float, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(t [s], s [m], v [m/s], omega [rad/s], phi [rad]); arrays (N,), views: do not edit."""
        return self._clock, self._s, self._v, self._omega, self._phi

    def advance(self, torque_right: np.ndarray, torque_left: np.ndarray,
                active: np.ndarray, record_next: bool = False) -> None:
        """Hold T_r, T_l [N m] for one control period on the active cases that have not failed.

        With ``record_next`` the step ends with all of mj_forward at the new state (stage
        ACC), so that :meth:`sample` has the current contact forces without a separate forward.

        Raises
        ------
        TimeoutError
            When ``deadline`` has passed.
        """
        self._calls += 1
        if self.deadline is not None and self._calls % 256 == 0 \
                and time.monotonic() > self.deadline:
            raise TimeoutError("the batch ran past its wall-clock deadline")
        n_failed = len(self._failures)
        everyone = not n_failed and bool(active.all())
        if everyone:
            moving, ids, rows = self._everyone, None, slice(None)
        else:
            moving = active & ~self._failed
            if not moving.any():
                return
            ids = np.flatnonzero(moving)
            rows = ids
        self._ctrl[rows, self._act_r] = torque_right[rows]
        self._ctrl[rows, self._act_l] = torque_left[rows]
        self._forces_current = record_next and everyone
        try:
            self.batch.step(ids, nstep=self._nsub,
                            stage=_STAGE_ACC if self._forces_current else _STAGE_VEL)
        except mujoco.batch.SimulationError as exc:
            self._raised(exc)
        v_prev = self._v
        self._update(moving)
        ds = 0.5 * (v_prev + self._v) * self.control_period
        self._s = self._s + (ds if everyone else np.where(moving, ds, 0.0))
        warnings = int(self._warnings.sum())
        if warnings != self._warning_count:  # find the cases
            self._warning_count = warnings
            warned = moving & self._warnings.any(axis=1)
            for i in np.flatnonzero(warned & ~self._failed).tolist():
                self._fail(i, Status.DIVERGED, self._warning_message(i))
        if len(self._failures) > n_failed:  # their last sample: forces of the failed state
            self._forward(np.array(list(self._failures)[n_failed:]))
            self._clock = float(self._time.max())
        else:  # every case that moved is at the same time
            self._clock = float(self._time[0 if ids is None else ids[0]])

    def failed(self) -> np.ndarray:
        return self._failed.copy()

    def failure(self, case: int) -> tuple[Status, str] | None:
        return self._failures.get(case)

    def sample(self) -> np.ndarray:
        """The raw sample of every case, shape (N, K) (see :meth:`decode`).

        Runs ``mj_forward`` on the cases that have not failed first, unless the last step
        ended with it (``record_next``; a failed case had it when it failed), so that the
        contact forces are those of the current state under the last torques, as the plant
        reports them (after a step the force sensors hold the solve of the step before).
        """
        live = ~self._failed
        if live.any() and not (self._forces_current and live.all()):
            self._forward(None if live.all() else np.flatnonzero(live))
        n = self.size
        return np.concatenate([
            np.column_stack([self._time, self._yaw[0], self._yaw[1], self._raw[1], self._phi,
                             self._v, self._omega, self._s]),
            self._sd[:, self._sample_sensors],
            self._xmat.reshape(n, -1)[:, self._axle_idx],
            self._xpos.reshape(n, -1)[:, self._centre_idx],
            self._cvel.reshape(n, -1)[:, self._cvel_idx],
            self._com.reshape(n, -1)[:, self._com_idx],
        ], axis=1)

    def decode(self, samples: np.ndarray) -> np.ndarray:
        """Rows (..., N, C) in the order of :attr:`columns` from samples (..., N, K).

        A sample holds, per case: t, the continuous yaws theta and theta0, the last wrapped
        trailer yaw, phi, v, omega, s; the positions of P and Q; the contact sensors; and,
        per wheel, the world axle (body y axis), centre, ``cvel`` and the subtree centre of
        mass of its root body.
        """
        lay = self._layout
        t, th, th0, raw0, phi, v, om, s = np.moveaxis(samples[..., :8], -1, 0)
        px, py, qx, qy = np.moveaxis(samples[..., lay["pq"]], -1, 0)
        beta = remainder(np.arctan2(py - qy, px - qx) - raw0)
        gear = np.abs(remainder(beta - self._mu * phi))
        return np.concatenate([
            np.stack([t, px, py, th, qx, qy, th0, phi, beta, v, om, s], axis=-1),
            self._contact_columns(samples), gear[..., None],
        ], axis=-1)
    def meta(self, case: int) -> dict[str, Any]:
        """The metadata of the case's own plant, and how it was batched."""
        return {**self.plants[case].meta(),
                "batch": {"size": self.size, "case": case, "nthread": self.nthread,
                          "contact_columns": "contact sensors (mujoco_batch.build_batch_model)"}}

    # ------------------------------------------------------------------ contact columns
    def _contact_columns(self, samples: np.ndarray) -> np.ndarray:
        """Contact columns (..., N, 18) of samples (..., N, K): lat_slip, long_slip, load,
        friction_use (4 wheels each), then the loads of the caster and the rear caster [N].

        The slip velocity of a wheel is the mean over its contact points of the tire's
        velocity there (the motion sensor, rotated from the contact frame to the world); a
        one-point contact (ellipsoid, sphere) is the plant's force-weighted point exactly.
        Without contact it is the velocity of the rim point below the wheel centre.
        """
        lay = self._layout
        lead = samples.shape[:-1]  # (..., N)
        nw, k = len(names.WHEELS), self._slots
        force = samples[..., lay["force"]].reshape(*lead, nw, k, _FORCE_SLOT)
        if force[..., 0, 0].max(initial=0.0) > k:
            raise ModelError(f"a wheel touched the floor at more than the {k} contact point(s) "
                             f"its sensors hold (wheel shape {self.settings[0].wheel_shape!r}): "
                             "raise CONTACT_SLOTS")
        on = force[..., 0] > 0.0
        load = np.where(on, force[..., 1], 0.0).sum(axis=-1)  # (..., N, 4)
        tang = np.where(on, np.hypot(force[..., 2], force[..., 3]), 0.0).sum(axis=-1)
        motion = samples[..., lay["motion"]].reshape(*lead, nw, k, _MOTION_SLOT)
        found = motion[..., 0] > 0.0
        normal, tangent, rel = motion[..., 1:4], motion[..., 4:7], motion[..., 7:10]
        world = (rel[..., :1] * normal + rel[..., 1:2] * tangent
                 + rel[..., 2:3] * _cross(normal, tangent))  # (..., N, 4, k, 3)
        count = found.sum(axis=-1)
        u = (world * found[..., None]).sum(axis=-2) / np.maximum(count, 1)[..., None]
        if not count.all():
            u = np.where((count > 0)[..., None], u, self._rim_velocity(samples))
        axle = samples[..., lay["axle"]].reshape(*lead, nw, 3)
        ax, ay, az = axle[..., 0], axle[..., 1], axle[..., 2]
        lat = u[..., 0] * ax + u[..., 1] * ay + u[..., 2] * az
        lon = -(u[..., 0] * ay - u[..., 1] * ax) / np.hypot(ax, ay)
        in_contact = load > 0.0
        use = np.where(in_contact, tang / (self._friction * np.where(in_contact, load, 1.0)),
                       0.0)
        casters = samples[..., lay["casters"]].reshape(*lead, 2, CASTER_SLOTS, _FORCE_SLOT)
        caster_load = np.where(casters[..., 0] > 0.0, casters[..., 1], 0.0).sum(axis=-1)
        return np.concatenate([lat, lon, load, use, caster_load], axis=-1)

    def _rim_velocity(self, samples: np.ndarray) -> np.ndarray:
        """World velocity (..., N, 4, 3) of each wheel's rim point below its centre:
        v_c + omega x (p - c), from ``cvel`` (angular, linear at c, the subtree centre of
        mass of the root body)."""
        lay = self._layout
        lead = samples.shape[:-1]
        p = samples[..., lay["centre"]].reshape(*lead, -1, 3).copy()
        p[..., 2] -= self._r[:, None]
        cvel = samples[..., lay["cvel"]].reshape(*lead, -1, 6)
        com = samples[..., lay["com"]].reshape(*lead, -1, 3)
        return cvel[..., 3:] + _cross(cvel[..., :3], p - com)

    # ------------------------------------------------------------------ internals
    def _update(self, cases: np.ndarray) -> None:
        """Refresh v, omega, phi, the continuous yaws and the state checks of ``cases``.

        The arithmetic of :meth:`MujocoPlant._update`, elementwise. A case that was not
        stepped has unchanged sensors, so its values are unchanged too.
        """
        vals = self._sd[:, self._hot].T  # (13, N): the sensors read every control period
        q = vals[:8].reshape(2, 4, -1)  # quaternions (w, x, y, z) of tractor and trailer
        qw, qx, qy, qz = q[:, 0], q[:, 1], q[:, 2], q[:, 3]
        yaw = np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))  # (2, N)
        theta = yaw[0]
        self._v = vals[8] * np.cos(theta) + vals[9] * np.sin(theta)
        self._omega = vals[10]  # a row of the new array vals
        turn = remainder(np.concatenate([yaw[:1] - yaw[1:], yaw - self._raw]))
        self._phi = turn[0]
        self._yaw = self._yaw + turn[1:]
        self._raw = yaw
        tilt = qx * qx + qy * qy
        height = np.abs(vals[11:13] - self._r)
        if tilt.max() > self._tilt_bound or (height > self._height_bound).any() \
                or not math.isfinite(vals.sum()):  # the rare path: find the cases
            bad = ((tilt > self._tilt_bound).any(axis=0)
                   | (height > self._height_bound).any(axis=0)
                   | ~np.isfinite(vals).all(axis=0))
            for i in np.flatnonzero(bad & cases & ~self._failed).tolist():
                self._fail(i, Status.DIVERGED, self._state_message(i))

    def _forward(self, ids: np.ndarray | None) -> None:
        try:
            self.batch.forward(ids)
        except mujoco.batch.SimulationError as exc:
            self._raised(exc)

    def _raised(self, exc: mujoco.batch.SimulationError) -> None:
        """Fail the simulations in which MuJoCo raised (the others ran)."""
        for i in exc.ids.tolist():
            self._fail(i, Status.ERROR, f"MuJoCo raised at t = {self._time[i]:.6g} s: "
                                        f"{self.batch.error(i)}")

    def _fail(self, case: int, status: Status, message: str) -> None:
        if not self._failed[case]:
            self._failed[case] = True
            self._failures[case] = (status, message)

    def _state_message(self, case: int) -> str:
        return state_failure(self._sd[case].tolist(), float(self._time[case]), self._pquat,
                             self._qquat, self._ppos, self._qpos, float(self._r[case]))

    def _warning_message(self, case: int) -> str:
        counts = self._warnings[case].tolist()
        parts = [f"{_WARNING_NAMES[i]} x{n}" for i, n in enumerate(counts) if n]
        return f"MuJoCo warning at t = {self._time[case]:.6g} s: " + ", ".join(parts)


def batch_controller(scenario: Scenario, robots: Sequence[RobotParams]) -> Controller:
    """The paper's controller of ``scenario`` on arrays: the torque map of each case's robot
    (:meth:`SlipFreeModel.batch`), the scenario's path, speed target and gains."""
    return make_controller(scenario, SlipFreeModel.batch(list(robots)))


def _shared(scenario: Scenario) -> dict[str, Any]:
    """What the cases of one batch must share: everything but the robot and the friction."""
    record = scenario.describe()
    record.pop("robot")
    record["mujoco"] = {k: v for k, v in record["mujoco"].items() if k != "friction"}
    return record


def run_batch(
    scenarios: Sequence[Scenario], *, nthread: int = 1, deadline: float | None = None,
    meta: Callable[[int], dict[str, Any]] | None = None,
) -> list[Trajectory]:
    """Run the scenarios on the MuJoCo plant as one batch; one trajectory per scenario.

    Parameters
    ----------
    scenarios:
        N >= 1 scenarios that differ only in their robot and their friction (same path, speed
        target, gains, target, disturbance, durations, periods and other MuJoCo settings).
    nthread:
        Native threads of the batch.
    deadline:
        ``time.monotonic()`` value after which the run raises :class:`TimeoutError`.
    meta:
        Extra metadata of case i, merged into its trajectory's ``meta``.

    Returns
    -------
    list of Trajectory
        Case i's trajectory: :func:`ttwr_mj.simulate.run_scenario` of ``scenarios[i]`` on
        the MuJoCo plant, to rounding (the vectorised controller interpolates the curvature
        table with ``np.interp``).
    """
    if not scenarios:
        raise ParameterError("run_batch needs at least one scenario")
    first = scenarios[0]
    shared = _shared(first)
    for sc in scenarios[1:]:
        if _shared(sc) != shared:
            raise ParameterError(f"run_batch: scenario {sc.name!r} differs from "
                                 f"{first.name!r} in more than its robot and friction")
    settings = [sc.mujoco for sc in scenarios]
    if not math.isclose(settings[0].control_period, first.control_period, rel_tol=1e-9):
        raise ParameterError(
            f"Scenario.control_period = {first.control_period!r} s differs from the MuJoCo "
            f"control period timestep * control_substeps = {settings[0].control_period!r} s")
    robots = [sc.robot for sc in scenarios]
    plant = BatchMujocoPlant(robots, settings, nthread=nthread, deadline=deadline)
    controller = batch_controller(first, robots)
    x, y, heading = first.path.start_pose()
    plant.reset(x, y, heading, first.phi0)
    metas = [{"engine": "mujoco", "scenario": sc.describe(), "plant": plant.meta(i),
              **(meta(i) if meta else {})} for i, sc in enumerate(scenarios)]
    return run_batch_closed_loop(plant, controller, t_end=first.duration,
                                 s_end=first.path.length, record_period=first.record_period,
                                 meta=metas)
