"""The MuJoCo plant: the TTWR simulated with soft contacts, behind the :class:`Plant` interface.

A physics wrapper in the manner of dm_control: named accessors only, ids and sensor
addresses resolved once (:class:`~ttwr_mj.plants.mujoco.index.ModelIndex`), MuJoCo warnings
turned into a reported failure (MuJoCo otherwise resets the state silently on a NaN).

Hot path (:meth:`MujocoPlant.advance`, :meth:`MujocoPlant.measure`,
:meth:`MujocoPlant.failure`): three MuJoCo calls per control period, one ``tolist`` of the
pose sensors and plain-float math. A recorded sample is one copy of raw values
(:meth:`MujocoPlant.sample`); its contact columns come from the model's contact sensors and
are decoded many samples at a time (:class:`~ttwr_mj.plants.mujoco.contacts.Sampler`, shared
with the batch). The step before a recorded sample ends with the acceleration stage of
``mj_forward`` (which changes no state), so that the forces are those of the current state
under the last torques.

Synchronised sensors: after ``mj_step`` the derived fields (``xpos``, ``sensordata``) describe
the state *before* the last step. To report the state at ``data.time``, each physics step is
run as ``mj_step2`` then ``mj_step1`` (the dm_control order): the same computations as
``mj_step`` in the same order, so the trajectory is identical, but position- and
velocity-dependent fields are current after the call. A control period of n steps is
``mj_step2``, ``mj_step`` (n - 1 steps) and ``mj_step1``: the same sequence in three calls.
RK4 does not support the split; it runs ``mj_step`` then one ``mj_step1``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ttwr_mj.core.angles import wrap, yaw
from ttwr_mj.core.contract import Observation
from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError, require_finite
from ttwr_mj.core.params import Ground, MotorParams, MujocoSettings, RobotParams
from ttwr_mj.core.topology import Topology
from ttwr_mj.core.trajectory import BASE_COLUMNS, Status
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.contacts import CONTACT_COLUMNS, CaseConstants, Sampler, ground_friction
from ttwr_mj.plants.mujoco.index import ModelIndex, SensorAddresses, StateLimits
from ttwr_mj.plants.mujoco.mjcf import build_model, find_model_file, settings_record

SETTLE_TIME = 0.1  # [s] zero-torque settling in reset(); the contacts settle in ~60 ms
#: The failure checks of both MuJoCo plants (tipping, leaving the ground).
LIMITS = StateLimits()
#: Columns of a MuJoCo trajectory row, before the torques.
COLUMNS = (*[c for c in BASE_COLUMNS if c not in ("T_r", "T_l")], *CONTACT_COLUMNS,
           "gear_residual")
WARNING_NAMES = [mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING))]
_STAGE_VEL = mujoco.mjtStage.mjSTAGE_VEL
_step, _step1, _step2 = mujoco.mj_step, mujoco.mj_step1, mujoco.mj_step2
_forward_skip = mujoco.mj_forwardSkip
_cos, _sin, _atan2 = math.cos, math.sin, math.atan2
_new = tuple.__new__


def warning_message(counts: Sequence[int], t: float) -> str:
    """The failure message of MuJoCo's warning counters ``counts`` raised in the control
    period that started at time t [s] (the state's own clock is reset with it)."""
    parts = [f"{WARNING_NAMES[i]} x{n}" for i, n in enumerate(counts) if n]
    return (f"MuJoCo warning at t = {t:.6g} s (in the control period from then): "
            + ", ".join(parts))


class MujocoPlant:
    """The TTWR in MuJoCo (implements :class:`ttwr_mj.plants.base.Plant`).

    Parameters
    ----------
    robot:
        Physical parameters (Table 2); ``robot.mu`` sets the gear equality.
    settings:
        Solver and contact settings.
    scene:
        Model file (a path or a name in ``models/``); default ``models/scene.xml``.
    motor:
        The drives of the driven wheels (MuJoCo ``dcmotor`` actuators), or None for ideal
        torque sources (the paper's).
    ground:
        The floor's friction and its patches (:class:`~ttwr_mj.core.params.Ground`).
    topology:
        The robot with its further trailers (a train: the model of
        :class:`~ttwr_mj.plants.mujoco.chain.MujocoChainPlant`, which reads them); default
        ``robot.topology``, the robot and its one trailer.
    textures:
        False leaves the scene's textures out of the model (a plant that is never drawn: a
        slot of a batch; the same physics, 26 ms less to compile:
        :func:`~ttwr_mj.plants.mujoco.mjcf.spec.drop_textures`).

    Notes
    -----
    ``s`` is the arc length of P, integrated by the trapezoid rule on the measured v over each
    control period: s += (v_before + v_after) / 2 * control_period. ``theta`` and ``theta0`` in
    a row are continuous (unwrapped across control periods); ``phi`` and ``beta`` are wrapped
    into [-pi, pi].
    """

    columns = COLUMNS

    def __init__(
        self,
        robot: RobotParams,
        settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen, never mutated)
        scene: str | Path | None = None,
        motor: MotorParams | None = None,
        ground: Ground = Ground(),  # noqa: B008 (frozen, never mutated)
        topology: Topology | None = None,
        textures: bool = True,
    ):
        self.robot = robot
        self.settings = settings
        self.motor = motor
        # a drive delivers at most its torque limit whatever it is asked: the command is
        # written clipped to it (the same motion; a command beyond MuJoCo's largest value,
        # mjMAXVAL, would be a warning), an ideal source gets it as it is
        self._limit = math.inf if motor is None else motor.torque_limit
        self.ground = ground
        self.patches = ground.patches
        self.path: Curve | None = None
        self.model_file = find_model_file(names.DEFAULT_MODEL if scene is None else scene)
        self.topology = robot.topology if topology is None else topology
        self.model = m = build_model(robot if topology is None else topology, settings,
                                     self.model_file, motor, ground, textures)
        self.data = mujoco.MjData(m)
        self.index = index = ModelIndex(m)
        self.control_period = settings.control_period
        self.sampler = Sampler(index, settings.wheel_shape, CaseConstants(
            robot.mu, robot.wheel_radius, self.patches, ground_friction(m, self.patches)),
            self.topology.wheels())
        self._nsub = settings.control_substeps
        self._split = settings.integrator != "RK4"
        self._mu = robot.mu
        self._r = robot.wheel_radius
        self._act_r, self._act_l = index.actuators(names.MOTORS)
        self._root_qpos = index.qpos(names.ROOT_JOINT)
        self._hitch_qpos = index.qpos(names.HITCH_JOINT)
        self._trailer_qpos = index.qpos(names.TRAILER_JOINT)
        self.sensors = SensorAddresses.of(index)  # checks the layout _update unpacks
        self._pose = self.data.sensordata[:self.sensors.end]  # views into data, read in place
        self._ctrl = self.data.ctrl
        self._warnings = self.data.warning.number
        self.reset(0.0, 0.0, 0.0, 0.0)

    # ------------------------------------------------------------------ Plant interface
    def reset(self, x: float, y: float, theta: float, phi: float) -> None:
        """Place the robot at rest: P at (x, y), tractor yaw theta, hitch angle phi.

        The hinges are set consistently with the gear: hitch psi1 = (mu - 1) phi, trailer
        hinge psi2 = -mu phi, so beta = mu phi exactly. P starts at height r (wheels touching
        the floor) and the robot settles under zero torque for ``SETTLE_TIME`` into its
        contact equilibrium (about 4 um of penetration); then the small drift of settling is
        undone (P back to (x, y), the heading back to theta by a rotation about the vertical
        through P, the two gear hinges back to their exact values; the floor is uniform), the
        velocities are zeroed, and the clock and the arc length restart at 0. Warnings raised
        while settling are kept and reported by :meth:`failure`. (On a ground patch the robot
        settles on the patch; the shift back is within the patch.)
        """
        x, y, theta, phi = (require_finite("MujocoPlant.reset", n, v)
                            for n, v in (("x", x), ("y", y), ("theta", theta), ("phi", phi)))
        if abs(self._mu * phi) >= math.pi / 2:
            raise ParameterError("is out of range: |beta| = |mu phi| must be < pi/2",
                                 owner="MujocoPlant.reset", field="phi", value=phi,
                                 valid="|mu phi| < pi/2")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        a = self._root_qpos
        d.qpos[a:a + 7] = (x, y, self._r, math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2))
        self._place_hinges(phi)
        mujoco.mj_step(m, d, nstep=max(1, round(SETTLE_TIME / self.settings.timestep)))
        mujoco.mj_forward(m, d)  # sensors of the settled state (mj_step leaves them stale)
        # Undo the tiny drift of settling (~1e-11 m, ~1e-7 rad): P back to (x, y), the
        # heading back to theta (a rotation about the vertical through P), the hitch and
        # trailer hinges back to their exact values; height, pitch and roll stay settled.
        q = self.sensors.tractor_quat
        dtheta = wrap(theta - yaw(*self._pose[q:q + 4].tolist()))
        quat = np.array(d.qpos[a + 3:a + 7])
        mujoco.mju_mulQuat(d.qpos[a + 3:a + 7],
                           np.array([math.cos(dtheta / 2), 0.0, 0.0, math.sin(dtheta / 2)]),
                           quat)
        d.qpos[a:a + 2] = (x, y)
        self._place_hinges(phi)
        d.qvel[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._forces_current = True  # mj_forward ran at this state
        self._s = 0.0
        self._failure: tuple[Status, str] | None = None
        self._bad: tuple[Status, str] | None = None  # the state left the robot's (LIMITS)
        self._theta_raw = theta
        self._theta0_raw = theta - phi
        self._theta = theta
        self._theta0 = theta - phi
        self._update()
        self._t_before = self._t

    def measure(self) -> Observation:
        """The :class:`~ttwr_mj.core.contract.Observation` of the state, plain floats.

        v is the velocity of P along the tractor heading, omega the tractor's world-z angular
        velocity, phi = wrap(theta - theta0) from the two bodies' world orientations, beta the
        direction of the link QP relative to the trailer heading; P, Q, theta and theta0 are
        the trajectory row's.
        """
        return _new(Observation, (self._t, self._s, self._v, self._omega, self._phi,
                                  self._beta, self._x, self._y, self._theta, self._x0,
                                  self._y0, self._theta0, self.path))

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> Observation | None:
        """Hold T_r, T_l [N m] for ``control_substeps`` physics steps, integrate s and return
        :meth:`measure`, or None once :meth:`failure` is set.

        With ``record_next`` the period ends with the acceleration stage of ``mj_forward``,
        so that :meth:`sample` has the contact forces of the new state.
        """
        m, d = self.model, self.data
        self._t_before = self._t  # MuJoCo resets the clock with the state on a bad value
        ctrl, lim = self._ctrl, self._limit
        ctrl[self._act_r] = min(max(torque_right, -lim), lim)
        ctrl[self._act_l] = min(max(torque_left, -lim), lim)
        if self._split:
            _step2(m, d)
            if self._nsub > 1:
                _step(m, d, self._nsub - 1)
            _step1(m, d)
        else:
            _step(m, d, self._nsub)
            _step1(m, d)
        self._forces_current = record_next
        if record_next:
            _forward_skip(m, d, _STAGE_VEL, 0)
        v_prev = self._v
        self._update()
        self._s += 0.5 * (v_prev + self._v) * self.control_period
        if self._bad or any(self._warnings.tolist()):
            return None
        return _new(Observation, (self._t, self._s, self._v, self._omega, self._phi,
                                  self._beta, self._x, self._y, self._theta, self._x0,
                                  self._y0, self._theta0, self.path))

    def failure(self) -> tuple[Status, str] | None:
        """None while valid, else ``(status, message)``; sticky until :meth:`reset`.

        Failure is: any MuJoCo warning counter above zero since :meth:`reset` (bad qpos, qvel,
        qacc or ctrl, full contact or constraint buffers, bad inertia: MuJoCo resets the state
        on the first three, which this reports instead of hiding); a non-finite sensor value
        or a body sunk into the floor (``diverged``); the tractor or the trailer tipped over,
        or P or Q off the ground (``tipped``, a physical regime: ``LIMITS``).
        """
        if self._failure is None:
            if any(self._warnings.tolist()):
                self._failure = (Status.DIVERGED,
                                 warning_message(self._warnings.tolist(), self._t_before))
            elif self._bad:
                self._failure = self._bad
        return self._failure

    def recordable(self) -> bool:
        """Whether the current state may be recorded as the run's last sample: its pose
        sensors are finite and no MuJoCo warning was raised (on a bad qpos, qvel or qacc
        MuJoCo resets the state to the model's reference pose, which is no state of this
        run)."""
        return not any(self._warnings.tolist()) and math.isfinite(sum(self._pose.tolist()))

    def sample(self) -> tuple:
        """The raw sample of the current state: the plant's own values
        (:data:`~ttwr_mj.plants.mujoco.contacts.HEAD`) and copies of the data fields that
        :meth:`~ttwr_mj.plants.mujoco.contacts.Sampler.gather` reads; runs the acceleration
        stage first unless the last step ended with it."""
        d = self.data
        if not self._forces_current:
            _forward_skip(self.model, d, _STAGE_VEL, 0)
            self._forces_current = True
        return ((self._t, self._theta, self._theta0, self._theta0_raw, self._phi, self._v,
                 self._omega, self._s), d.sensordata.copy(), d.xmat.copy(), d.xpos.copy(),
                d.cvel.copy(), d.subtree_com.copy())

    def decode(self, samples: Sequence[tuple]) -> np.ndarray:
        fields = [np.array(field, dtype=float) for field in zip(*samples, strict=True)]
        return self.sampler.decode(self.sampler.gather(*fields))

    def meta(self) -> dict[str, Any]:
        """Parameters, settings, the compiled settings record, versions and the model file."""
        return {
            "plant": "mujoco",
            "robot": self.robot.to_dict(),
            "settings": self.settings.to_dict(),
            "actuator": "ideal" if self.motor is None else "motor",
            "motor": None if self.motor is None else self.motor.to_dict(),
            "ground": self.ground.to_dict(),
            "compiled": settings_record(self.model),
            "mujoco_version": mujoco.__version__,
            "numpy_version": np.__version__,
            "model_file": str(self.model_file),
            "reset": {"settle_time": SETTLE_TIME},
            "failure_criteria": {"max_tilt": LIMITS.max_tilt,
                                 "max_height_error": LIMITS.max_height_error},
            "columns": list(self.columns),
        }

    # ------------------------------------------------------------------ named accessors
    def row(self) -> dict[str, float]:
        """The current state as a trajectory row, by column name."""
        return dict(zip(self.columns, self.decode([self.sample()])[0].tolist(), strict=True))

    def tractor_pose(self) -> tuple[float, float, float]:
        """(x, y, theta) of P and the tractor; theta continuous."""
        p = self.sensors.tractor_pos
        return float(self._pose[p]), float(self._pose[p + 1]), self._theta

    def trailer_pose(self) -> tuple[float, float, float]:
        """(x0, y0, theta0) of Q and the trailer; theta0 continuous."""
        q = self.sensors.trailer_pos
        return float(self._pose[q]), float(self._pose[q + 1]), self._theta0

    def trailer_speed(self) -> float:
        """v0 [m/s]: velocity of Q along the trailer heading."""
        a = self.sensors.trailer_linvel
        return (float(self._pose[a]) * math.cos(self._theta0_raw)
                + float(self._pose[a + 1]) * math.sin(self._theta0_raw))

    def hitch_angle(self) -> float:
        """phi = wrap(theta - theta0) [rad] from the bodies' world orientations."""
        return self._phi

    # ------------------------------------------------------------------ internals
    def _place_hinges(self, phi: float) -> None:
        """Set the hitch's two hinges on the gear for the hitch angle phi."""
        self.data.qpos[self._hitch_qpos] = (self._mu - 1.0) * phi
        self.data.qpos[self._trailer_qpos] = -self._mu * phi

    def _update(self) -> None:
        """Read the pose sensors once and refresh t, v, omega, phi, beta, P, Q, the angles and
        the state check."""
        # the pose sensors in the order SensorAddresses.of checked: P (position, quaternion,
        # linear and angular velocity), then Q (position, quaternion; velocities not read)
        (xp, yp, zp, qw, qx, qy, qz, vx, vy, _, _, _, wz,
         xq, yq, zq, rw, rx, ry, rz) = self._pose[:20].tolist()
        theta = yaw(qw, qx, qy, qz)
        theta0 = yaw(rw, rx, ry, rz)
        self._v = vx * _cos(theta) + vy * _sin(theta)
        self._omega = wz
        self._phi = wrap(theta - theta0)
        # beta as the decoded row has it (contacts.Sampler.decode): QP against the trailer
        self._beta = wrap(_atan2(yp - yq, xp - xq) - theta0)
        self._x, self._y, self._x0, self._y0 = xp, yp, xq, yq
        self._theta += wrap(theta - self._theta_raw)
        self._theta0 += wrap(theta0 - self._theta0_raw)
        self._theta_raw = theta
        self._theta0_raw = theta0
        self._t = self.data.time
        if LIMITS.unphysical(qx * qx + qy * qy, rx * rx + ry * ry, zp, zq, self._r) \
                and not self._bad:
            self._bad = LIMITS.verdict(self._pose.tolist(), self._t, self.sensors, self._r)
