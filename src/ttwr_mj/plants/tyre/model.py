"""The planar rigid-body dynamics of the TTWR on four tyres (``docs/tyre.md``).

Bodies (the slip-free model's and the MuJoCo model's main bodies, ``models/README.md``
steps 4-8): the tractor with its two wheels (mass m_T = M_f + 2 M_w at P, yaw inertia
J_T = I_fd + 2 I_wd + 2 M_w (d/2)^2 about P), the trailer with its two (m_R, J_R about Q
likewise), the four wheels' spins (inertia I_w each) and a massless link. The gear coupling
beta = mu phi is holonomic: the trailer's pose is a function of q = (x, y, theta, phi),
Q = P - a (cos psi, sin psi) with psi = theta - (1 - mu) phi, theta0 = theta - phi. Lagrange's
equations in q are M(q) q'' = f(q, q') with

    M = [[m I2, B], [B^T, D]],   m = m_T + m_R,   B = m_R a [[sin psi, -g sin psi],
                                                             [-cos psi, g cos psi]],  g = 1 - mu

whose Schur complement S = D - B^T B / m does not depend on q (``docs/tyre.md``, "Bodies"),
so one 2 x 2 inverse per case solves them. The casters carry load and no tangential force:
they enter only the normal loads.

Tyres: at each wheel a deflection rho = (rho_x, rho_y) [m] relaxes under the slip velocity u
of the contact point (ground speed minus rim speed along the wheel's heading, and the speed
along its axle): rho' = -u - |V_x| rho / sigma (V_x the wheel centre's ground speed along the
heading; Pacejka's single-point transient model, no division by speed). The force is the
combined-slip brush law of the linear force z = K rho + D rho', K = (C_x, C_alpha) / sigma:
F = z g(|z|) / |z|, g(s) = s - s^2 / (3 F_m) + s^3 / (27 F_m^2) up to s = 3 F_m, then F_m =
friction x load. Beyond 3 F_m the tread slides: the deflection may not grow there (the
component of its rate along K rho is removed), so it never winds up. The damper D (zeta of
critical at standstill) damps the tread spring and leaves the steady law. The regularised
Coulomb law has no states: F = -F_m u / sqrt(|u|^2 + epsilon^2).

Every function takes floats (``lib=FLOATS``, the scalar plant's per-step path) or arrays of
cases (``lib=numpy``) with the same arithmetic, so the batched twin does the scalar plant's
arithmetic case by case.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.ground import region_of
from ttwr_mj.core.motor import Envelope
from ttwr_mj.core.params import WHEELS, GroundPatch, RobotParams
from ttwr_mj.core.trajectory import BASE_COLUMNS, SPIN_COLUMNS
from ttwr_mj.plants.tyre.params import TyreParams

#: Columns of a tyre-plant row: the base columns but the torques, then the contact block of
#: the MuJoCo plant under the same names (``ttwr_mj.plants.mujoco.contacts.CONTACT_COLUMNS``:
#: per wheel lateral and longitudinal slip, load, friction use, slip power; the caster loads;
#: the driven wheels' spins).
COLUMNS = (
    *(c for c in BASE_COLUMNS if c not in ("T_r", "T_l")),
    *(f"{q}_{w}" for q in ("lat_slip", "long_slip", "load", "friction_use", "slip_power")
      for w in WHEELS),
    "load_caster", "load_rear_caster", *SPIN_COLUMNS,
)
#: The state: pose q, its rates, the wheels' spins (in the order of ``WHEELS``), the
#: deflections rho_x then rho_y of the four tyres, and the arc length s of P.
STATE = ("x", "y", "theta", "phi", "x_dot", "y_dot", "theta_dot", "phi_dot",
         *(f"spin_{w}" for w in WHEELS), *(f"rho_x_{w}" for w in WHEELS),
         *(f"rho_y_{w}" for w in WHEELS), "s")
#: The brush law's linear force at which the whole contact slides, in units of F_m.
SLIDE = 3.0


class _Floats:
    """The functions of the float path, named as numpy names them."""

    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    sqrt = staticmethod(math.sqrt)
    abs = staticmethod(abs)
    maximum = staticmethod(max)

    @staticmethod
    def where(condition: bool, a: float, b: float) -> float:
        return a if condition else b


#: ``lib`` of the float path (math's functions, and ``where``/``maximum`` on floats).
FLOATS = _Floats()


class Ground:
    """The friction under the wheels: the floor's or that of the top patch under each
    wheel's centre (:mod:`ttwr_mj.core.ground`).

    ``table`` holds the patches' frictions then the floor's, shape (P + 1,) for one plant or
    (N, P + 1) for a batch whose cases share the patches' geometry.
    """

    def __init__(self, patches: Sequence[GroundPatch], table: Any) -> None:
        self.patches = tuple(patches)
        self.table = np.asarray(table, dtype=float)
        self.largest = float(self.table.max())

    def at(self, xs: Sequence[Any], ys: Sequence[Any], scalar: bool) -> list[Any]:
        """Friction under the four wheel centres (x_i, y_i), one value (or array) each."""
        if not self.patches:
            floor = self.table[..., -1]
            return [float(floor) if scalar else floor] * 4
        points = np.stack([np.stack([np.asarray(x) for x in xs], axis=-1),
                           np.stack([np.asarray(y) for y in ys], axis=-1)], axis=-1)
        region = region_of(self.patches, points)  # (..., 4)
        if self.table.ndim == 1:
            friction = self.table[region]
        else:
            friction = self.table[np.arange(len(self.table))[:, None], region]
        return friction.tolist() if scalar else [friction[..., i] for i in range(4)]


class TyreModel:
    """The dynamics of one TTWR on tyres (or, from :meth:`batch`, of N with array
    parameters).

    Parameters
    ----------
    robot:
        Masses, inertias and geometry (Table 2).
    tyre:
        The tyres' stiffness, relaxation length, damping, law and the static loads' data.
    """

    def __init__(self, robot: RobotParams, tyre: TyreParams) -> None:
        self.robot, self.tyre = robot, tyre
        half = 0.5 * robot.track
        wheels_yaw = 2.0 * robot.wheel_yaw_inertia + 2.0 * robot.wheel_mass * half * half
        self.m_tractor = robot.tractor_mass + 2.0 * robot.wheel_mass  # m_T [kg]
        self.m_trailer = robot.trailer_mass + 2.0 * robot.wheel_mass  # m_R [kg]
        self.j_tractor = robot.tractor_yaw_inertia + wheels_yaw  # J_T [kg m^2] about P
        self.j_trailer = robot.trailer_yaw_inertia + wheels_yaw  # J_R [kg m^2] about Q
        self.a, self.mu, self.gamma = robot.link_length, robot.mu, 1.0 - robot.mu
        self.r, self.half_track = robot.wheel_radius, half
        self.spin_inertia = robot.wheel_spin_inertia
        self.kx = tyre.longitudinal_stiffness / tyre.relaxation_length  # [N/m]
        self.ky = tyre.cornering_stiffness / tyre.relaxation_length  # [N/m]
        self.inv_sigma = 1.0 / tyre.relaxation_length
        self.zeta = tyre.damping_ratio
        self.epsilon = tyre.coulomb_speed
        self.coulomb = tyre.law == "coulomb"
        weight = self.m_tractor * tyre.gravity
        if tyre.caster_load >= weight:
            raise ParameterError(
                f"is out of range for this robot: must be < the tractor's weight "
                f"(M_f + 2 M_w) g = {weight:.6g} N", owner="TyreParams", field="caster_load",
                value=tyre.caster_load, valid=f"< {weight:.6g}")
        self.load_tractor = 0.5 * (weight - tyre.caster_load)  # N of each tractor wheel [N]
        self.load_trailer = 0.5 * self.m_trailer * tyre.gravity  # N of each trailer wheel [N]
        self.caster_load = tyre.caster_load
        self._derive()

    #: The parameters a :meth:`batch` model holds as arrays over its cases.
    BATCHED = ("m_tractor", "m_trailer", "j_tractor", "j_trailer", "a", "mu", "gamma", "r",
               "half_track", "spin_inertia", "kx", "ky", "inv_sigma", "zeta", "epsilon",
               "load_tractor", "load_trailer", "caster_load")

    def _derive(self) -> None:
        """Products of the parameters the per-step formulas use (floats or arrays)."""
        mt, mr, jt, jr, a, g = (self.m_tractor, self.m_trailer, self.j_tractor,
                                self.j_trailer, self.a, self.gamma)
        self.m_total = mt + mr
        self.m_ra = mr * a
        reduced = mr * a * a * mt / self.m_total
        s11, s12, s22 = jt + jr + reduced, -(g * reduced + jr), g * g * reduced + jr
        det = s11 * s22 - s12 * s12
        self.s_inv = (s22 / det, -s12 / det, s11 / det)  # S^-1: (11, 12, 22)
        self.loads = (self.load_tractor, self.load_tractor, self.load_trailer,
                      self.load_trailer)
        lib = np if isinstance(mt, np.ndarray) else FLOATS  # floats stay Python floats
        spin = self.r * self.r / self.spin_inertia
        # bounds of the inverse effective mass [1/kg] of a contact point, along the heading
        # and the axle (one body alone, and the spin: attaching more only lowers them)
        self.inv_mass_long = spin + lib.maximum(1.0 / mt + self.half_track ** 2 / jt,
                                                1.0 / mr + self.half_track ** 2 / jr)
        self.inv_mass_lat = lib.maximum(1.0 / mt, 1.0 / mr)
        # the tread's damping [N s/m]: zeta of critical on the spring K and those masses
        self.dx = 2.0 * self.zeta * lib.sqrt(self.kx / self.inv_mass_long)
        self.dy = 2.0 * self.zeta * lib.sqrt(self.ky / self.inv_mass_lat)

    @classmethod
    def batch(cls, robots: Sequence[RobotParams], tyres: Sequence[TyreParams]) -> TyreModel:
        """One model whose parameters are arrays (N,) over the cases (all of one law)."""
        laws = {t.law for t in tyres}
        if len(laws) > 1:
            raise ParameterError(f"BatchTyrePlant.tyres: the cases must share the law, got "
                                 f"{sorted(laws)}")
        models = [cls(r, t) for r, t in zip(robots, tyres, strict=True)]
        out = cls(robots[0], tyres[0])
        for name in cls.BATCHED:
            setattr(out, name, np.array([getattr(m, name) for m in models]))
        out._derive()
        return out

    def put(self, case: int, robot: RobotParams, tyre: TyreParams) -> None:
        """Give case ``case`` of this :meth:`batch` model the parameters of ``robot`` on
        ``tyre`` (of the batch's law; a slot of a batch refilled with another case): the
        values :meth:`batch` of them holds, bit for bit."""
        one = type(self)(robot, tyre)
        if one.coulomb != self.coulomb:
            raise ParameterError(f"BatchTyrePlant.tyres: the cases must share the law, got "
                                 f"{tyre.law!r} in a batch of the other")
        for name in self.BATCHED:
            getattr(self, name)[case] = getattr(one, name)
        self._derive()

    # -- stability of the explicit step ----------------------------------------------------
    def tyre_rate(self, largest_friction: Any) -> Any:
        """|lambda| [1/s] of the tyre's stiffest mode at standstill: the brush law's damped
        spring of sqrt(K / m_eff), or the Coulomb law's slope F_m / (epsilon m_eff)."""
        if self.coulomb:
            load = np.maximum(self.load_tractor, self.load_trailer)
            return largest_friction * load * np.maximum(self.inv_mass_long,
                                                        self.inv_mass_lat) / self.epsilon
        omega = np.sqrt(np.maximum(self.kx * self.inv_mass_long, self.ky * self.inv_mass_lat))
        # the damped spring's eigenvalues: |lambda| = omega (zeta + sqrt(zeta^2 - 1)) above
        # critical damping, omega below
        return omega * (self.zeta + np.sqrt(np.maximum(self.zeta * self.zeta - 1.0, 0.0)))

    # -- kinematics ------------------------------------------------------------------------
    def trailer_pose(self, x: Any, y: Any, theta: Any, phi: Any, lib: Any = FLOATS) -> tuple:
        """Q = (x0, y0) [m] and theta0 [rad] (the link QP has direction theta0 + mu phi)."""
        psi = theta - self.gamma * phi
        return x - self.a * lib.cos(psi), y - self.a * lib.sin(psi), theta - phi

    def wheels(self, st: Sequence[Any], lib: Any = FLOATS) -> tuple:
        """Per wheel (``WHEELS``) the centre (xs, ys) [m], the ground speed along its heading
        V_x and along its axle V_y [m/s], and the trig values the forces need."""
        x, y, th, ph, xd, yd, thd, phd = st[:8]
        c, s = lib.cos(th), lib.sin(th)
        th0 = th - ph
        c0, s0 = lib.cos(th0), lib.sin(th0)
        psi = th - self.gamma * ph
        cp, sp = lib.cos(psi), lib.sin(psi)
        psid = thd - self.gamma * phd
        th0d = thd - phd
        a, h = self.a, self.half_track
        qx, qy = x - a * cp, y - a * sp
        qxd, qyd = xd + a * sp * psid, yd - a * cp * psid
        vp, up = xd * c + yd * s, yd * c - xd * s
        vq, uq = qxd * c0 + qyd * s0, qyd * c0 - qxd * s0
        xs = (x + h * s, x - h * s, qx + h * s0, qx - h * s0)
        ys = (y - h * c, y + h * c, qy - h * c0, qy + h * c0)
        vx = (vp + h * thd, vp - h * thd, vq + h * th0d, vq - h * th0d)
        vy = (up, up, uq, uq)
        return xs, ys, vx, vy, (c, s, c0, s0, cp, sp, psid, qx, qy, vp)

    def forces(self, st: Sequence[Any], vx: Sequence[Any], vy: Sequence[Any],
               friction: Sequence[Any], lib: Any = FLOATS) -> list[tuple]:
        """Per wheel the tyre force (F_x along the heading, F_y along the axle) [N] on the
        wheel, the slip velocity (u_x, u_y) [m/s] of its contact point and the deflection
        rates (rho_x', rho_y') [m/s]."""
        r, kx, ky, inv_sigma = self.r, self.kx, self.ky, self.inv_sigma
        out = []
        for i in range(4):
            ux = vx[i] - r * st[8 + i]
            uy = vy[i]
            fm = friction[i] * self.loads[i]
            if self.coulomb:
                scale = -fm / lib.sqrt(ux * ux + uy * uy + self.epsilon * self.epsilon)
                out.append((scale * ux, scale * uy, ux, uy, 0.0 * ux, 0.0 * uy))
                continue
            rx, ry = st[12 + i], st[16 + i]
            zx, zy = kx * rx, ky * ry  # the tread spring's force
            size = lib.sqrt(zx * zx + zy * zy)
            cap = SLIDE * fm
            relax = lib.abs(vx[i]) * inv_sigma
            drx, dry = -ux - relax * rx, -uy - relax * ry
            radial = zx * kx * drx + zy * ky * dry
            cut = lib.where((size >= cap) & (radial > 0.0),
                            radial / lib.maximum(size * size, cap * cap), 0.0)
            drx, dry = drx - cut * rx, dry - cut * ry
            zx, zy = zx + self.dx * drx, zy + self.dy * dry  # and its damper's
            size = lib.sqrt(zx * zx + zy * zy)
            q = size / cap
            # g(s) / s: the brush law below full sliding, F_m / s beyond (no division by 0)
            ratio = lib.where(size >= cap, fm / lib.maximum(size, cap), 1.0 - q + q * q / 3.0)
            out.append((ratio * zx, ratio * zy, ux, uy, drx, dry))
        return out

    # -- dynamics --------------------------------------------------------------------------
    def rhs(self, st: Sequence[Any], torque_right: Any, torque_left: Any, ground: Ground,
            envelope: Envelope | None, lib: Any = FLOATS) -> list[Any]:
        """The state's rates (``STATE``) under the wheel torques T_r, T_l [N m] (through the
        drives' envelope at the wheels' spins when ``envelope`` is given)."""
        xs, ys, vx, vy, (c, s, c0, s0, cp, sp, psid, _, _, vp) = self.wheels(st, lib)
        friction = ground.at(xs, ys, lib is FLOATS)
        tyres = self.forces(st, vx, vy, friction, lib)
        (f0x, f0y, *_), (f1x, f1y, *_), (f2x, f2y, *_), (f3x, f3y, *_) = tyres
        h = self.half_track
        # generalised forces: the tractor's tyres at P, the trailer's through Q and theta0
        ftx, fty = f0x + f1x, f0y + f1y
        frx, fry = f2x + f3x, f2y + f3y
        wx, wy = frx * c0 - fry * s0, frx * s0 + fry * c0  # the trailer's, world frame
        lever = self.a * (sp * wx - cp * wy)
        m_trailer = h * (f2x - f3x)  # yaw moment of the trailer's tyres about Q
        cent = self.m_ra * psid * psid
        fx = ftx * c - fty * s + wx - cent * cp
        fy = ftx * s + fty * c + wy - cent * sp
        f_theta = h * (f0x - f1x) + lever + m_trailer
        f_phi = -self.gamma * lever - m_trailer
        coupling = self.m_ra * (sp * fx - cp * fy) / self.m_total
        b1, b2 = f_theta - coupling, f_phi + self.gamma * coupling
        i11, i12, i22 = self.s_inv
        thdd = i11 * b1 + i12 * b2
        phdd = i12 * b1 + i22 * b2
        psidd = thdd - self.gamma * phdd
        xdd = (fx - self.m_ra * sp * psidd) / self.m_total
        ydd = (fy + self.m_ra * cp * psidd) / self.m_total
        tr, tl = torque_right, torque_left
        if envelope is not None:
            env_lib = np if lib is np else math
            tr, tl = envelope.apply(tr, st[8], env_lib), envelope.apply(tl, st[9], env_lib)
        r_over = self.r / self.spin_inertia
        spins = (tr / self.spin_inertia - r_over * f0x, tl / self.spin_inertia - r_over * f1x,
                 -r_over * f2x, -r_over * f3x)
        return [st[4], st[5], st[6], st[7], xdd, ydd, thdd, phdd, *spins,
                *(t[4] for t in tyres), *(t[5] for t in tyres), vp]


def rows(model: TyreModel, ground: Ground, samples: np.ndarray) -> np.ndarray:
    """Rows (..., len(COLUMNS)) from samples (..., 1 + len(STATE)) of [t, state]: the
    trailer pose, beta = mu phi, P's speed along the heading and the tyres' slips, loads and
    forces; the model's parameters broadcast over the case axis."""
    t, *st = np.moveaxis(np.asarray(samples, dtype=float), -1, 0)
    with np.errstate(invalid="ignore", over="ignore"):  # a failed case's NaN state
        xs, ys, vx, vy, (*_, qx, qy, vp) = model.wheels(st, np)
        friction = ground.at(xs, ys, False)
        tyres = model.forces(st, vx, vy, friction, np)
        loads = [np.broadcast_to(n, t.shape) for n in model.loads]
        force = [np.hypot(f[0], f[1]) for f in tyres]
        columns = [
            t, st[0], st[1], st[2], qx, qy, st[2] - st[3], st[3], model.mu * st[3], vp,
            st[6], st[20],
            *(f[3] for f in tyres),  # lat_slip: the contact point's speed along the axle
            *(model.r * st[8 + i] - vx[i] for i in range(4)),  # long_slip: rim - ground
            *loads,
            *(force[i] / (friction[i] * loads[i]) for i in range(4)),
            *(force[i] * np.hypot(f[2], f[3]) for i, f in enumerate(tyres)),
            *(np.broadcast_to(0.5 * model.caster_load, t.shape),) * 2,
            st[8], st[9],
        ]
    return np.stack(np.broadcast_arrays(*columns), axis=-1)
