"""Batched MuJoCo physics: many cases of one scenario stepped together by ``mujoco.batch``.

:class:`BatchMujocoPlant` implements :class:`ttwr_mj.plants.base.BatchPlant`, so the batched
MuJoCo closed loop is the same runner as the vectorised slip-free grid,
:func:`ttwr_mj.sim.loop.run_batch_closed_loop`, with the controller called once per control
period on arrays of the N cases (the array path of
:class:`~ttwr_mj.core.paper_controller.PaperController`).

How the cases are batched
-------------------------
``mujoco.batch.Batch(model, nsim, nthread, persistent=True)`` keeps one ``MjData`` per
simulation and steps them on native threads. It can run each simulation on a model of its own
(``Batch.set_models``) as long as the models share their structure (the sizes of everything
MjData holds). Each case's model is that of its own
:class:`~ttwr_mj.plants.mujoco.plant.MujocoPlant` (:func:`ttwr_mj.plants.mujoco.mjcf.build_model`),
so any parameter the spec writes (friction, mu, a, masses) may differ between the cases and no
field of a compiled model is ever edited. The cases of one batch must share the control
period (timestep and substeps) and the wheel shape; the controller further needs one path,
speed target and set of gains (:func:`ttwr_mj.sim.run.run_batch`).

Each case starts from the state its own plant reaches in ``reset`` (placement and settling),
copied with ``mj_getState(mjSTATE_INTEGRATION)``. A batch of fewer slots than cases builds
each case's plant as it loads the case into a slot (:meth:`BatchMujocoPlant.load`: the
slot's model replaced through ``Batch.set_models``, the other slots running on). A control period is
``Batch.step(ids, nstep=control_substeps, stage=mjSTAGE_VEL)``: the same calls as the plant's
``mj_step2``/``mj_step1`` sequence, so a case's physics is bit-identical to the plant's under
the same torques (``tests/plants/mujoco/test_batch.py`` checks it).

Recording is the plant's (:class:`~ttwr_mj.plants.mujoco.contacts.Sampler`): the step before
a recorded sample ends with ``mj_forward`` (stage ACC), so the contact sensors hold the forces
of the current state; a sample is the raw values of every case gathered in one copy, decoded
many samples at once.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import mujoco.batch
import numpy as np

from ttwr_mj.core.angles import atan2_array, wrap_array, yaw_array
from ttwr_mj.core.contract import Observation
from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import Ground, MotorParams, MujocoSettings, RobotParams
from ttwr_mj.core.trajectory import Status
from ttwr_mj.plants.base import check_slots
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.contacts import CaseConstants, Sampler, ground_friction
from ttwr_mj.plants.mujoco.plant import LIMITS, MujocoPlant, warning_message

_STAGE_VEL = int(mujoco.mjtStage.mjSTAGE_VEL)
_STAGE_ACC = int(mujoco.mjtStage.mjSTAGE_ACC)
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


class BatchMujocoPlant:
    """N TTWRs in MuJoCo stepped together (implements :class:`ttwr_mj.plants.base.BatchPlant`).

    Parameters
    ----------
    robots, settings:
        One robot and one settings record per case (equal lengths K >= 1). All settings must
        share ``timestep`` and ``control_substeps``.
    scene:
        Model file (a path or a name in ``models/``); default ``models/scene.xml``.
    nthread:
        Native threads of the batch (0: all CPUs). Results do not depend on it.
    deadline:
        A ``time.monotonic()`` value; :meth:`advance` raises :class:`TimeoutError` once it is
        past (checked every 256 control periods). None: no limit.
    motor:
        The drives of every case (None: ideal torque sources).
    grounds:
        Each case's ground (None: the default floor, no patches); the cases must share their
        patches' geometry (the model structure), their frictions may differ.
    slots:
        Simulations of the batch (default one per case): slot i starts with case i, and
        :meth:`load` puts any case into a slot (its model compiled then, set into the batch
        with ``Batch.set_models``).

    Notes
    -----
    A case fails, and is frozen, on the conditions of :meth:`MujocoPlant.failure` (a MuJoCo
    warning, non-finite sensors, tipping or leaving the ground: ``LIMITS``), and with status
    ``error`` when MuJoCo raises in its simulation. After :meth:`reset` the clock ``t`` is
    the time of the most advanced simulation, which every active case shares; after a
    :meth:`load`, each slot's own.
    """

    def __init__(
        self, robots: Sequence[RobotParams], settings: Sequence[MujocoSettings], *,
        scene: str | Path | None = None, nthread: int = 1, deadline: float | None = None,
        motor: MotorParams | None = None,
        grounds: Sequence[Ground] | None = None, slots: int | None = None,
    ) -> None:
        n = len(robots)
        if n < 1 or len(settings) != n:
            raise ParameterError(f"BatchMujocoPlant needs one settings per robot and at least "
                                 f"one case: got {n} robots, {len(settings)} settings")
        shared = {(s.timestep, s.control_substeps, s.wheel_shape) for s in settings}
        if len(shared) > 1:
            raise ParameterError(f"BatchMujocoPlant: the cases must share timestep, "
                                 f"control_substeps and wheel_shape, got {sorted(shared)}")
        grounds = [Ground()] * n if grounds is None else list(grounds)
        shapes = {tuple((p.center, p.size, p.yaw) for p in g.patches) for g in grounds}
        if len(grounds) != n or len(shapes) > 1:
            raise ParameterError("BatchMujocoPlant: the cases must have one list of ground "
                                 "patches each, of the same geometry (only their frictions "
                                 "may differ)")
        self.scene = names.DEFAULT_MODEL if scene is None else scene
        self.size = size = check_slots("BatchMujocoPlant", slots, n)
        self.robots = tuple(robots)
        self.settings = tuple(settings)
        self.grounds = tuple(grounds)
        self.motor = motor
        self._limit = math.inf if motor is None else motor.torque_limit
        self.path: Curve | None = None
        self.plants = [self._plant(i) for i in range(size)]  # the plant of each slot's case
        self.models = [plant.model for plant in self.plants]
        self._case = list(range(size))  # the case in each slot
        self._metas = {i: plant.meta() for i, plant in enumerate(self.plants)}  # by case
        first = self.plants[0]
        self.columns = first.columns
        self.control_period = first.control_period
        self.nthread = nthread
        self.deadline = deadline
        self._nsub = settings[0].control_substeps
        self.batch = mujoco.batch.Batch(first.model, size, nthread, persistent=True)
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
        act_r, act_l = first.index.actuators(names.MOTORS)
        self._ctrl_r, self._ctrl_l = self._ctrl[:, act_r], self._ctrl[:, act_l]  # views
        self.sensors = sen = first.sensors
        # the sensors read every control period: quaternions, the velocity of P, the yaw
        # rate, the heights of P and Q, the positions of P and Q
        self._hot = np.array([*range(sen.tractor_quat, sen.tractor_quat + 4),
                              *range(sen.trailer_quat, sen.trailer_quat + 4),
                              sen.tractor_linvel, sen.tractor_linvel + 1,
                              sen.tractor_angvel + 2, sen.tractor_pos + 2,
                              sen.trailer_pos + 2, sen.tractor_pos, sen.tractor_pos + 1,
                              sen.trailer_pos, sen.trailer_pos + 1])
        self._mu = np.array([p.robot.mu for p in self.plants])
        self._r = np.array([p.robot.wheel_radius for p in self.plants])
        self._height_tol = LIMITS.max_height_error * self._r  # as LIMITS.unphysical_array
        self.sampler = Sampler(first.index, settings[0].wheel_shape, CaseConstants(
            self._mu, self._r, grounds[0].patches,
            np.array([ground_friction(p.model, p.patches) for p in self.plants])))
        self._calls = 0
        self.reset(0.0, 0.0, 0.0, 0.0)

    def _plant(self, case: int) -> MujocoPlant:
        return MujocoPlant(self.robots[case], self.settings[case], self.scene, self.motor,
                           self.grounds[case], textures=False)  # never drawn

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
        self._clocks: np.ndarray | None = None  # each slot's, once a case was loaded
        self._forces_current = False  # the last step ended with mj_forward (see advance)

    def load(self, slot: int, case: int, x: float, y: float, theta: float, phi: float
             ) -> None:
        """Put case ``case`` into slot ``slot`` at rest, as :meth:`reset` places it: its
        own plant built (its model set into the batch) and reset, its integration state
        copied into the slot, its clock at 0, its failure cleared (or that of its settling,
        as :meth:`reset` reports it); the other slots are untouched."""
        if self._case[slot] != case:
            plant = self.plants[slot] = self._plant(case)
            self.models[slot] = plant.model
            self.batch.set_models(self.models)
            self._mu[slot] = plant.robot.mu
            self._r[slot] = plant.robot.wheel_radius
            self._height_tol[slot] = LIMITS.max_height_error * self._r[slot]
            self.sampler.constants.friction[slot] = ground_friction(plant.model, plant.patches)
            self._case[slot] = case
            self._metas[case] = plant.meta()
        plant = self.plants[slot]
        plant.reset(x, y, theta, phi)
        row = np.empty(self._state.shape[1])
        mujoco.mj_getState(plant.model, plant.data, row, _STATE)
        self._state[slot] = row
        self._failed[slot] = False
        self._failures.pop(slot, None)
        failure = plant.failure()
        if failure is not None:
            self._fail(slot, *failure)
        self._warnings[slot] = 0
        self._warning_count = int(self._warnings.sum())
        self._forward(np.array([slot]))  # as reset: the contact sensors of the new state
        self._s[slot] = 0.0
        self._raw[:, slot] = self._yaw[:, slot] = (theta, theta - phi)
        one = np.zeros(self.size, dtype=bool)
        one[slot] = True
        self._update(one)
        self._clocks = self._time.copy()
        self._forces_current = False

    def measure(self) -> Observation:
        """The :class:`~ttwr_mj.core.contract.Observation` of every case (those of
        :meth:`MujocoPlant.measure`); arrays (N,), views: do not edit."""
        x, y, x0, y0 = self._pq
        t = self._clock if self._clocks is None else self._clocks
        return Observation(t, self._s, self._v, self._omega, self._phi, self._beta,
                           x, y, self._yaw[0], x0, y0, self._yaw[1], self.path)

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
            moving, ids = self._everyone, None
        else:
            moving = active & ~self._failed
            if not moving.any():
                return
            ids = np.flatnonzero(moving)
        lim = self._limit  # clipped to the drives' limit, as MujocoPlant.advance does
        # np.clip's ufunc, min(max(T, -lim), lim), without its Python wrapper
        for torque, ctrl in ((torque_right, self._ctrl_r), (torque_left, self._ctrl_l)):
            if ids is None:  # written straight into the batch's controls
                np.minimum(np.maximum(torque, -lim), lim, out=ctrl)
            else:
                ctrl[ids] = np.minimum(np.maximum(torque[ids], -lim), lim)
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
                before = self._clock if self._clocks is None else float(self._clocks[i])
                self._fail(i, Status.DIVERGED, warning_message(
                    self._warnings[i].tolist(), before))  # MuJoCo reset its clock
        if len(self._failures) > n_failed:  # their last sample: forces of the failed state
            self._forward(np.array(list(self._failures)[n_failed:]))
            self._clock = float(self._time.max())
        else:  # every case that moved is at the same time
            self._clock = float(self._time[0 if ids is None else ids[0]])
        if self._clocks is not None:
            self._clocks = self._time.copy()

    def failed(self) -> np.ndarray:
        return self._failed.copy()

    def recordable(self) -> np.ndarray:
        """Mask of the cases whose current state may be recorded as their last sample:
        finite sensors and no MuJoCo warning (see :meth:`MujocoPlant.recordable`)."""
        return np.isfinite(self._sd).all(axis=1) & ~self._warnings.any(axis=1)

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
        head = np.column_stack([self._time, self._yaw[0], self._yaw[1], self._raw[1],
                                self._phi, self._v, self._omega, self._s])
        return self.sampler.gather(head, self._sd, self._xmat, self._xpos, self._cvel,
                                   self._com)

    def decode(self, samples: np.ndarray) -> np.ndarray:
        """Rows (..., N, C) in the order of :attr:`columns` from samples (..., N, K)
        (:meth:`ttwr_mj.plants.mujoco.contacts.Sampler.decode`)."""
        return self.sampler.decode(samples)

    def meta(self, case: int) -> dict[str, Any]:
        """The metadata of the case's own plant, and how it was batched (``size``: the
        slots)."""
        return {**self._metas[case],
                "batch": {"size": self.size, "case": case, "nthread": self.nthread}}

    # ------------------------------------------------------------------ internals
    def _update(self, cases: np.ndarray) -> None:
        """Refresh v, omega, phi, beta, P, Q, the continuous yaws and the state checks of
        ``cases``.

        The arithmetic of :meth:`MujocoPlant._update`, elementwise. A case that was not
        stepped has unchanged sensors, so its values are unchanged too.
        """
        vals = self._sd[:, self._hot].T  # (17, N): the sensors read every control period
        q = vals[:8].reshape(2, 4, -1)  # quaternions (w, x, y, z) of tractor and trailer
        qx, qy = q[:, 1], q[:, 2]
        yaw = yaw_array(q[:, 0], qx, qy, q[:, 3])  # (2, N)
        theta = yaw[0]
        self._v = vals[8] * np.cos(theta) + vals[9] * np.sin(theta)
        self._omega = vals[10]  # a row of the new array vals
        self._pq = px, py, qx0, qy0 = vals[13:17]
        axle = atan2_array(py - qy0, px - qx0)  # heading of Q -> P
        # one wrap for the hitch angle phi, the yaws' turns and beta: rows (4, N)
        turn = wrap_array(np.concatenate([yaw[:1] - yaw[1:], yaw - self._raw,
                                          (axle - yaw[1])[None]]))
        self._phi = turn[0]
        self._yaw = self._yaw + turn[1:3]
        self._raw = yaw
        self._beta = turn[3]
        tilt = qx * qx + qy * qy  # (2, N)
        # LIMITS.unphysical_array in a few reductions: any tilt past the bound, any height
        # error past the tolerance (|h - r| - tol <= 0 exactly when |h - r| <= tol, and NaN
        # fails it), or a non-finite value sends every case to the full check
        if tilt.max() > LIMITS.tilt_bound \
                or not (np.abs(vals[11:13] - self._r) - self._height_tol).max() <= 0.0 \
                or not math.isfinite(vals.sum()):  # the rare path: find the cases
            bad = LIMITS.unphysical_array(tilt[0], tilt[1], vals[11], vals[12], self._r)
            bad |= ~np.isfinite(vals).all(axis=0)
            for i in np.flatnonzero(bad & cases & ~self._failed).tolist():
                self._fail(i, *LIMITS.verdict(
                    self._sd[i].tolist(), float(self._time[i]), self.sensors,
                    float(self._r[i])))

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
