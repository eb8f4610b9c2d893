"""The MuJoCo plant: the TTWR simulated with soft contacts, behind the :class:`Plant` interface.

A physics wrapper in the manner of dm_control: named accessors only, ids and sensor
addresses resolved once, MuJoCo warnings turned into a reported failure (MuJoCo otherwise
resets the state silently on a NaN).

Hot path (:meth:`MujocoPlant.advance`, :meth:`MujocoPlant.measure`,
:meth:`MujocoPlant.failure`): one ``data.sensordata.tolist()`` per control period and
plain-float math. Contact forces are computed only in :meth:`MujocoPlant.row`, on a probe copy
of the data (see :meth:`MujocoPlant.contact_state`).

Synchronised sensors: after ``mj_step`` the derived fields (``xpos``, ``sensordata``) describe
the state *before* the last step. To report the state at ``data.time``, each physics step is
run as ``mj_step2`` then ``mj_step1`` (the dm_control order): the same computations as
``mj_step`` in the same order, so the trajectory is identical, but position- and
velocity-dependent fields are current after the call. RK4 does not support the split; it
runs ``mj_step`` then one ``mj_step1``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from . import names
from .errors import ParameterError, require_finite
from .mjcf import build_model, find_model_file, settings_record
from .params import MujocoSettings, RobotParams
from .trajectory import BASE_COLUMNS, Status

SETTLE_TIME = 0.1  # [s] zero-torque settling in reset(); the contacts settle in ~60 ms
MAX_TILT = 0.5  # [rad] tractor or trailer tilt (from vertical) that counts as tipping over
MAX_HEIGHT_ERROR = 0.25  # height of P or Q off r by more than this fraction of r: off the ground

_TWO_PI = 2.0 * math.pi
_atan2, _cos, _sin = math.atan2, math.cos, math.sin
_remainder, _isfinite = math.remainder, math.isfinite
_WARNING_NAMES = [mujoco.mjtWarning(i).name for i in range(int(mujoco.mjtWarning.mjNWARNING))]


def wrap(angle: float) -> float:
    """Angle wrapped into [-pi, pi]."""
    return math.remainder(angle, _TWO_PI)


def _yaw(qw: float, qx: float, qy: float, qz: float) -> float:
    """Heading of the body x axis projected on the floor, from a unit quaternion."""
    return math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))


def state_failure(sd: Sequence[float], t: float, pquat: int, qquat: int, ppos: int, qpos: int,
                  wheel_radius: float) -> str:
    """Why a sensor reading ``sd`` is not a valid state: non-finite values, a body tipped over
    (tilt > MAX_TILT) or the robot off the ground (P or Q more than MAX_HEIGHT_ERROR r from
    height r). ``pquat`` etc. are the sensor addresses of the tractor/trailer orientation and
    position."""
    if not math.isfinite(sum(sd)):
        return f"non-finite sensor values at t = {t:.6g} s"
    up = 1.0 - 2.0 * (sd[pquat + 1] ** 2 + sd[pquat + 2] ** 2)  # world z of the tractor z axis
    up0 = 1.0 - 2.0 * (sd[qquat + 1] ** 2 + sd[qquat + 2] ** 2)
    if min(up, up0) <= math.cos(MAX_TILT):
        tilt = math.degrees(math.acos(max(-1.0, min(1.0, min(up, up0)))))
        body = "tractor" if up <= up0 else "trailer"
        return (f"the {body} tipped over at t = {t:.6g} s: tilt {tilt:.1f} deg > "
                f"{math.degrees(MAX_TILT):.1f} deg")
    r = wheel_radius
    return (f"the robot left the ground at t = {t:.6g} s: height of P {sd[ppos + 2]:.4g} m, "
            f"of Q {sd[qpos + 2]:.4g} m, expected {r:.4g} +- {MAX_HEIGHT_ERROR * r:.3g} m")


class MujocoPlant:
    """The TTWR in MuJoCo (implements :class:`ttwr_mj.plant.Plant`).

    Parameters
    ----------
    robot:
        Physical parameters (Table 2); ``robot.mu`` sets the gear equality.
    settings:
        Solver and contact settings.
    scene:
        Model file (a path or a name in ``models/``); default ``models/scene.xml``.

    Notes
    -----
    ``s`` is the arc length of P, integrated by the trapezoid rule on the measured v over each
    control period: s += (v_before + v_after) / 2 * control_period. ``theta`` and ``theta0`` in
    :meth:`row` are continuous (unwrapped across control periods); ``phi`` and ``beta`` are
    wrapped into [-pi, pi].
    """

    def __init__(
        self,
        robot: RobotParams,
        settings: MujocoSettings = MujocoSettings(),  # noqa: B008 (frozen, never mutated)
        scene: str | Path | None = None,
    ):
        self.robot = robot
        self.settings = settings
        self.model_file = find_model_file(names.DEFAULT_MODEL if scene is None else scene)
        self.model = build_model(robot, settings, self.model_file)
        self.data = mujoco.MjData(self.model)
        self.control_period = settings.timestep * settings.control_substeps
        self.columns = (
            *[c for c in BASE_COLUMNS if c not in ("T_r", "T_l")],
            *[f"lat_slip_{w}" for w in names.WHEELS],
            *[f"long_slip_{w}" for w in names.WHEELS],
            *[f"load_{w}" for w in names.WHEELS],
            *[f"friction_use_{w}" for w in names.WHEELS],
            "load_caster",
            "load_rear_caster",
            "gear_residual",
        )
        m = self.model
        self._nsub = settings.control_substeps
        self._split = settings.integrator != "RK4"
        self._mu = robot.mu
        self._r = robot.wheel_radius

        def oid(kind: mujoco.mjtObj, name: str) -> int:
            i = mujoco.mj_name2id(m, kind, name)
            assert i >= 0, name  # build_model has checked every name
            return i

        obj = mujoco.mjtObj
        self._act_r = oid(obj.mjOBJ_ACTUATOR, names.MOTOR_RIGHT)
        self._act_l = oid(obj.mjOBJ_ACTUATOR, names.MOTOR_LEFT)
        root = oid(obj.mjOBJ_JOINT, names.ROOT_JOINT)
        self._root_qpos = int(m.jnt_qposadr[root])
        self._hitch_qpos = int(m.jnt_qposadr[oid(obj.mjOBJ_JOINT, names.HITCH_JOINT)])
        self._trailer_qpos = int(m.jnt_qposadr[oid(obj.mjOBJ_JOINT, names.TRAILER_JOINT)])
        sadr = {n: int(m.sensor_adr[oid(obj.mjOBJ_SENSOR, n)]) for n in names.SENSORS}
        self._s_ppos = sadr[names.TRACTOR_POS_SENSOR]
        self._s_pquat = sadr[names.TRACTOR_QUAT_SENSOR]
        self._s_pvel = sadr[names.TRACTOR_LINVEL_SENSOR]
        self._s_pang = sadr[names.TRACTOR_ANGVEL_SENSOR]
        self._s_qpos = sadr[names.TRAILER_POS_SENSOR]
        self._s_qquat = sadr[names.TRAILER_QUAT_SENSOR]
        self._s_qvel = sadr[names.TRAILER_LINVEL_SENSOR]
        self._wheel_geom = {oid(obj.mjOBJ_GEOM, names.WHEEL_GEOMS[w]): k
                            for k, w in enumerate(names.WHEELS)}
        self._wheel_body = [oid(obj.mjOBJ_BODY, names.WHEEL_BODIES[w]) for w in names.WHEELS]
        self._caster_geom = oid(obj.mjOBJ_GEOM, names.CASTER_GEOM)
        self._rear_caster_geom = oid(obj.mjOBJ_GEOM, names.REAR_CASTER_GEOM)
        self._ctrl = self.data.ctrl  # views into data, written in place
        self._sensordata = self.data.sensordata
        # tilt > MAX_TILT  <=>  1 - 2 (qx^2 + qy^2) < cos(MAX_TILT)
        self._tilt_bound = (1.0 - math.cos(MAX_TILT)) / 2.0
        self._height_bound = MAX_HEIGHT_ERROR * self._r
        self._warnings = self.data.warning.number
        self._force = np.zeros(6)
        self._vel = np.zeros(6)
        self._probe = mujoco.MjData(m)  # contact forces of the current state (contact_state)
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
        while settling are kept and reported by :meth:`failure`.
        """
        x, y, theta, phi = (require_finite("MujocoPlant.reset", n, v)
                            for n, v in (("x", x), ("y", y), ("theta", theta), ("phi", phi)))
        if abs(self._mu * phi) >= math.pi / 2:
            raise ParameterError(
                f"MujocoPlant.reset.phi = {phi!r} is out of range: |beta| = |mu phi| must be "
                "< pi/2"
            )
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        a = self._root_qpos
        d.qpos[a:a + 7] = (x, y, self._r, math.cos(theta / 2), 0.0, 0.0, math.sin(theta / 2))
        d.qpos[self._hitch_qpos] = (self._mu - 1.0) * phi
        d.qpos[self._trailer_qpos] = -self._mu * phi
        mujoco.mj_step(m, d, nstep=max(1, round(SETTLE_TIME / self.settings.timestep)))
        mujoco.mj_forward(m, d)  # sensors of the settled state (mj_step leaves them stale)
        # Undo the tiny drift of settling (~1e-11 m, ~1e-7 rad): P back to (x, y), the
        # heading back to theta (a rotation about the vertical through P), the hitch and
        # trailer hinges back to their exact values; height, pitch and roll stay settled.
        sd = d.sensordata
        a4 = self._s_pquat
        dtheta = wrap(theta - _yaw(*(float(q) for q in sd[a4:a4 + 4])))
        quat = np.array(d.qpos[a + 3:a + 7])
        mujoco.mju_mulQuat(d.qpos[a + 3:a + 7],
                           np.array([math.cos(dtheta / 2), 0.0, 0.0, math.sin(dtheta / 2)]),
                           quat)
        d.qpos[a:a + 2] = (x, y)
        d.qpos[self._hitch_qpos] = (self._mu - 1.0) * phi
        d.qpos[self._trailer_qpos] = -self._mu * phi
        d.qvel[:] = 0.0
        d.time = 0.0
        mujoco.mj_forward(m, d)
        self._s = 0.0
        self._failure: tuple[Status, str] | None = None
        self._bad = ""
        self._theta_raw = theta
        self._theta0_raw = theta - phi
        self._theta = theta
        self._theta0 = theta - phi
        self._update()

    def measure(self) -> tuple[float, float, float, float, float]:
        """(t [s], s [m], v [m/s], omega [rad/s], phi [rad]) as plain floats.

        v is the velocity of P along the tractor heading, omega the tractor's world-z angular
        velocity, phi = wrap(theta - theta0) from the two bodies' world orientations.
        """
        return self._t, self._s, self._v, self._omega, self._phi

    def advance(self, torque_right: float, torque_left: float) -> None:
        """Hold T_r, T_l [N m] for ``control_substeps`` physics steps, then integrate s."""
        m, d = self.model, self.data
        ctrl = self._ctrl
        ctrl[self._act_r] = torque_right
        ctrl[self._act_l] = torque_left
        if self._split:
            step1, step2 = mujoco.mj_step1, mujoco.mj_step2
            for _ in range(self._nsub):
                step2(m, d)
                step1(m, d)
        else:
            mujoco.mj_step(m, d, nstep=self._nsub)
            mujoco.mj_step1(m, d)
        v_prev = self._v
        self._update()
        self._s += 0.5 * (v_prev + self._v) * self.control_period

    def failure(self) -> tuple[Status, str] | None:
        """None while valid, else ``(Status.DIVERGED, message)``; sticky until :meth:`reset`.

        Failure is: any MuJoCo warning counter above zero since :meth:`reset` (bad qpos, qvel,
        qacc or ctrl, full contact or constraint buffers, bad inertia: MuJoCo resets the state
        on the first three, which this reports instead of hiding); a non-finite sensor value;
        the tractor or the trailer tilted more than ``MAX_TILT`` from vertical (tipping), or P
        or Q more than ``MAX_HEIGHT_ERROR * r`` away from the height r (off the ground or
        through it).
        """
        if self._failure is None:
            if any(self._warnings.tolist()):
                self._failure = (Status.DIVERGED, self._warning_message())
            elif self._bad:
                self._failure = (Status.DIVERGED, self._bad)
        return self._failure

    def row(self) -> list[float]:
        """The current sample in the order of :attr:`columns` (a new list of plain floats)."""
        sd = self.data.sensordata.tolist()
        px, py = sd[self._s_ppos], sd[self._s_ppos + 1]
        qx, qy = sd[self._s_qpos], sd[self._s_qpos + 1]
        beta = wrap(math.atan2(py - qy, px - qx) - self._theta0_raw)
        contacts = self.contact_state()
        return [
            self._t, px, py, self._theta, qx, qy, self._theta0, self._phi, beta, self._v,
            self._omega, self._s, *contacts,
            abs(wrap(beta - self._mu * self._phi)),
        ]

    def meta(self) -> dict[str, Any]:
        """Parameters, settings, the compiled settings record, versions and the model file."""
        return {
            "plant": "mujoco",
            "robot": self.robot.to_dict(),
            "settings": self.settings.to_dict(),
            "compiled": settings_record(self.model),
            "mujoco_version": mujoco.__version__,
            "numpy_version": np.__version__,
            "model_file": str(self.model_file),
            "reset": {"settle_time": SETTLE_TIME},
            "failure_criteria": {"max_tilt": MAX_TILT, "max_height_error": MAX_HEIGHT_ERROR},
            "columns": list(self.columns),
        }

    # ------------------------------------------------------------------ named accessors
    def contact_state(self) -> list[float]:
        """Contact columns: lat_slip, long_slip, load, friction_use (x4 wheels), the caster loads.

        For each wheel the slip is the velocity of the wheel's material point at the contact
        (the force-weighted mean contact position; the rim point below the centre when not in
        contact): ``lat_slip`` along the axle (body y, pointing left), ``long_slip`` along the
        wheel heading as rim speed minus ground speed (> 0 when spinning). ``load`` is the
        total normal force [N], ``friction_use`` = sum |F_t| / (friction * sum F_n), in [0, 1]
        inside the friction cone, 0 without contact.

        The forces are those of the constraint solve at the current state (the one the next
        step applies), computed by the acceleration and constraint stages of ``mj_forward`` on
        a probe copy of the data so that the simulation itself is untouched. The data's own
        ``efc_force`` after ``mj_step1`` belongs to the previous step's contacts and is not
        aligned with ``data.contact`` once the contact set changes (a caster or wheel touching
        down or lifting off).
        """
        m, d = self.model, self._probe
        mujoco.mj_copyData(d, m, self.data)
        # The live data is at the position and velocity stages (mj_step1 ran): the probe
        # needs only the remaining stages of mj_forward to solve for the current forces.
        mujoco.mj_fwdActuation(m, d)
        mujoco.mj_fwdAcceleration(m, d)
        mujoco.mj_fwdConstraint(m, d)
        nw = len(names.WHEELS)
        load = [0.0] * nw
        tang = [0.0] * nw
        fric = [1.0] * nw
        cpos = [[0.0, 0.0, 0.0] for _ in range(nw)]
        caster = rear = 0.0
        force = self._force
        for i in range(d.ncon):
            con = d.contact[i]
            g1, g2 = int(con.geom[0]), int(con.geom[1])
            if self._caster_geom in (g1, g2):
                mujoco.mj_contactForce(m, d, i, force)
                caster += float(force[0])
                continue
            if self._rear_caster_geom in (g1, g2):
                mujoco.mj_contactForce(m, d, i, force)
                rear += float(force[0])
                continue
            k = self._wheel_geom.get(g1, self._wheel_geom.get(g2))
            if k is None:
                continue
            mujoco.mj_contactForce(m, d, i, force)
            fn = float(force[0])
            load[k] += fn
            tang[k] += math.hypot(float(force[1]), float(force[2]))
            fric[k] = float(con.friction[0])
            p = con.pos
            for j in range(3):
                cpos[k][j] += fn * float(p[j])
        lat, lon, use = [0.0] * nw, [0.0] * nw, [0.0] * nw
        vel = self._vel
        for k, bid in enumerate(self._wheel_body):
            c = d.xpos[bid].tolist()
            r = d.xmat[bid].tolist()
            ax, ay, az = r[1], r[4], r[7]  # wheel axle = body y axis in world
            if load[k] > 0.0:
                p = [cj / load[k] for cj in cpos[k]]
                use[k] = tang[k] / (fric[k] * load[k])
            else:
                p = [c[0], c[1], c[2] - self._r]
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, bid, vel, 0)
            w0, w1, w2, v0, v1, v2 = vel.tolist()
            dx, dy, dz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
            ux = v0 + w1 * dz - w2 * dy
            uy = v1 + w2 * dx - w0 * dz
            uz = v2 + w0 * dy - w1 * dx
            lat[k] = ux * ax + uy * ay + uz * az
            hn = math.hypot(ax, ay)  # heading = axle x up, normalised
            lon[k] = -(ux * ay - uy * ax) / hn
        return [*lat, *lon, *load, *use, caster, rear]

    def tractor_pose(self) -> tuple[float, float, float]:
        """(x, y, theta) of P and the tractor; theta continuous."""
        sd = self.data.sensordata
        return float(sd[self._s_ppos]), float(sd[self._s_ppos + 1]), self._theta

    def trailer_pose(self) -> tuple[float, float, float]:
        """(x0, y0, theta0) of Q and the trailer; theta0 continuous."""
        sd = self.data.sensordata
        return float(sd[self._s_qpos]), float(sd[self._s_qpos + 1]), self._theta0

    def trailer_speed(self) -> float:
        """v0 [m/s]: velocity of Q along the trailer heading."""
        sd = self.data.sensordata
        return (float(sd[self._s_qvel]) * math.cos(self._theta0_raw)
                + float(sd[self._s_qvel + 1]) * math.sin(self._theta0_raw))

    def hitch_angle(self) -> float:
        """phi = wrap(theta - theta0) [rad] from the bodies' world orientations."""
        return self._phi

    # ------------------------------------------------------------------ internals
    def _update(self) -> None:
        """Read the sensors once and refresh t, v, omega, phi, the angles and the checks."""
        sd = self._sensordata.tolist()
        a = self._s_pquat
        qw, qx, qy, qz = sd[a], sd[a + 1], sd[a + 2], sd[a + 3]
        theta = _atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        a = self._s_qquat
        rw, rx, ry, rz = sd[a], sd[a + 1], sd[a + 2], sd[a + 3]
        theta0 = _atan2(2.0 * (rw * rz + rx * ry), 1.0 - 2.0 * (ry * ry + rz * rz))
        a = self._s_pvel
        self._v = sd[a] * _cos(theta) + sd[a + 1] * _sin(theta)
        self._omega = sd[self._s_pang + 2]
        self._phi = _remainder(theta - theta0, _TWO_PI)
        self._theta += _remainder(theta - self._theta_raw, _TWO_PI)
        self._theta0 += _remainder(theta0 - self._theta0_raw, _TWO_PI)
        self._theta_raw = theta
        self._theta0_raw = theta0
        self._t = self.data.time
        # tipping: world z of the body z axes; off the ground: heights of P and Q
        if (qx * qx + qy * qy > self._tilt_bound or rx * rx + ry * ry > self._tilt_bound
                or abs(sd[self._s_ppos + 2] - self._r) > self._height_bound
                or abs(sd[self._s_qpos + 2] - self._r) > self._height_bound
                or not _isfinite(sum(sd))) and not self._bad:
            self._bad = self._state_message(sd)

    def _state_message(self, sd: list[float]) -> str:
        return state_failure(sd, self.data.time, self._s_pquat, self._s_qquat, self._s_ppos,
                             self._s_qpos, self._r)

    def _warning_message(self) -> str:
        counts = self._warnings.tolist()
        info = self.data.warning.lastinfo.tolist()
        parts = [f"{_WARNING_NAMES[i]} x{n} (last info {info[i]})"
                 for i, n in enumerate(counts) if n]
        return f"MuJoCo warning at t = {self.data.time:.6g} s: " + ", ".join(parts)


