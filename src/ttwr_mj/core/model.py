"""The slip-free analytic model of the TTWR (paper Section 3), derived anew.

Conventions (see ``docs/model.md`` for the derivation and every departure from the print):
P = (x, y) is the tractor axle midpoint, theta its yaw; Q = (x0, y0) the trailer axle
midpoint, theta0 its yaw; phi = theta - theta0 the hitch angle; beta = mu phi the steering
angle (Eq. 4); the link QP has direction theta0 + beta, so P = Q + a (cos, sin)(theta0 + beta).
The reduced velocities are V = (v, omega): tractor speed along its heading and yaw rate.

Kinematics (Theorem 1, Eq. 8-10, 30, with the sign of Eq. 30 corrected)::

    v0      = c(phi) v,                     c(phi) = cos(phi - beta) / cos(beta)
    omega0  = g(phi) v + h omega,           g(phi) = sin(phi) / (a (1 - mu) cos(beta)),
                                            h      = -mu / (1 - mu)
    phi_dot = (omega - v sin(phi) / (a cos(beta))) / (1 - mu)

Dynamics, from Kane's equations (equivalently the Lagrange-d'Alembert principle) with the
unconstrained kinetic energy of every body and the partial velocities of the constraints::

    Mbar(phi) V_dot + C(phi, V) = B T,        T = (T_r, T_l)

    Mbar = [[m_T + m_R c^2 + J_R g^2,  J_R g h        ],
            [J_R g h,                   J_T + J_R h^2  ]]          (= W = S^T A S, Eq. 16)
    C    = phi_dot v [m_R c c' + J_R g g',  J_R h g']
    B    = S^T E = [[1/r, 1/r], [d/(2r), -d/(2r)]]                  (Eq. 28: A_1 = B^-1)

with the effective masses and yaw inertias of tractor (T) and trailer (R) including their
wheels (translation, spin and yaw)::

    m_T = M_f + 2 M_w + 2 I_w / r^2,    J_T = I_fd + 2 I_wd + (M_w + I_w / r^2) d^2 / 2
    m_R = M_r + 2 M_w + 2 I_w / r^2,    J_R = I_rd + 2 I_wd + (M_w + I_w / r^2) d^2 / 2

The scalar functions take plain floats and use :mod:`math` (they sit on the per-step path of
the controller); pass ``lib=numpy`` to evaluate the same formulas on arrays.
"""

from __future__ import annotations

import math
from types import ModuleType
from typing import Any

import numpy as np

from ttwr_mj.core.params import RobotParams

#: |beta| beyond which a run is stopped: cos(beta) -> 0 is the model's singularity.
BETA_LIMIT = 0.5 * math.pi - 1e-3


class SingularityError(ArithmeticError):
    """|beta| reached pi/2, where the slip-free model breaks down (cos beta = 0)."""


class SlipFreeModel:
    """Reduced slip-free dynamics of the TTWR for one set of robot parameters.

    Parameters
    ----------
    robot:
        Masses, inertias and geometry (Table 2), link length ``a`` and ``mu``.
    """

    def __init__(self, robot: RobotParams) -> None:
        self.robot = robot
        r, d = robot.wheel_radius, robot.track
        wheel_eff = robot.wheel_mass + robot.wheel_spin_inertia / r**2  # M_w + I_w / r^2
        self.m_tractor = robot.tractor_mass + 2.0 * wheel_eff  # m_T [kg]
        self.m_trailer = robot.trailer_mass + 2.0 * wheel_eff  # m_R [kg]
        yaw_wheels = 2.0 * robot.wheel_yaw_inertia + wheel_eff * d * d / 2.0
        self.j_tractor = robot.tractor_yaw_inertia + yaw_wheels  # J_T [kg m^2]
        self.j_trailer = robot.trailer_yaw_inertia + yaw_wheels  # J_R [kg m^2]
        self.a = robot.link_length
        self.mu = robot.mu
        self.one_minus_mu = 1.0 - robot.mu
        self.h = -robot.mu / (1.0 - robot.mu)
        self.r = r
        self.d = d
        self._derive()

    #: The parameters a :meth:`batch` model holds as arrays over its cases.
    BATCHED = ("m_tractor", "m_trailer", "j_tractor", "j_trailer", "a", "mu", "one_minus_mu",
               "h", "r", "d")

    def _derive(self) -> None:
        """Products of the parameters that the per-step formulas use (floats or arrays)."""
        self.a_one_minus_mu = self.a * self.one_minus_mu  # a (1 - mu) [m]
        self.m22 = self.j_tractor + self.j_trailer * self.h * self.h  # Mbar[1, 1] [kg m^2]

    @classmethod
    def batch(cls, robots: list[RobotParams]) -> SlipFreeModel:
        """One model whose parameters are arrays over ``robots`` (shape (N,)): every formula
        is elementwise, so with ``lib=numpy`` it evaluates N robots at once. ``robot`` is the
        first of them; :meth:`circle_steady_state`, :meth:`S` and :meth:`F` are scalar-only."""
        models = [cls(r) for r in robots]
        out = cls(robots[0])
        for name in cls.BATCHED:
            setattr(out, name, np.array([getattr(m, name) for m in models]))
        out._derive()
        return out

    def put(self, case: int, robot: RobotParams) -> None:
        """Give case ``case`` of this :meth:`batch` model the parameters of ``robot`` (a slot
        of a batch refilled with another case): the values :meth:`batch` of that robot
        holds, bit for bit."""
        one = type(self)(robot)
        for name in self.BATCHED:
            getattr(self, name)[case] = getattr(one, name)
        self._derive()

    # -- kinematics ---------------------------------------------------------------------------
    def trailer_pose(
        self, x: Any, y: Any, theta: Any, phi: Any, lib: ModuleType = math
    ) -> tuple[Any, Any, Any]:
        """Q = (x0, y0) [m] and trailer yaw theta0 [rad] from the tractor pose and phi."""
        theta0 = theta - phi
        psi = theta0 + self.mu * phi  # direction of QP
        return x - self.a * lib.cos(psi), y - self.a * lib.sin(psi), theta0

    def trailer_velocity(self, phi: Any, v: Any, omega: Any, lib: ModuleType = math) -> tuple:
        """Theorem 1 / Eq. 30: trailer speed v0 [m/s], yaw rate omega0 and phi_dot [rad/s]."""
        beta = self.mu * phi
        cb = lib.cos(beta)
        c = lib.cos(phi - beta) / cb
        g = lib.sin(phi) / (self.a * self.one_minus_mu * cb)
        v0 = c * v
        omega0 = g * v + self.h * omega
        return v0, omega0, omega - omega0

    def hitch_rate(self, phi: Any, v: Any, lib: ModuleType = math) -> Any:
        """d(phi_dot)/d(phi) [1/s] at fixed v, omega: the eigenvalue of the hitch mode,
        -v g'(phi) with g(phi) = sin(phi) / (a (1 - mu) cos(beta)) (Eq. 10). Negative while the
        trailer settles behind a tractor driving forward; its magnitude is the stiffness an
        explicit integrator must resolve."""
        beta = self.mu * phi
        cb = lib.cos(beta)
        g_p = (lib.cos(phi) * cb + self.mu * lib.sin(phi) * lib.sin(beta)) \
            / (self.a_one_minus_mu * cb * cb)
        return -v * g_p

    def S(self, q: np.ndarray) -> np.ndarray:
        """Eq. 13: q_dot = S(q) V for q = (x, y, theta, phi, theta_r, theta_l); shape (6, 2)."""
        _, _, theta, phi, _, _ = q
        a, om, r, d = self.a, self.one_minus_mu, self.r, self.d
        cb = math.cos(self.mu * phi)
        return np.array([
            [math.cos(theta), 0.0],
            [math.sin(theta), 0.0],
            [0.0, 1.0],
            [-math.sin(phi) / (a * om * cb), 1.0 / om],
            [1.0 / r, d / (2.0 * r)],
            [1.0 / r, -d / (2.0 * r)],
        ])

    def F(self, q: np.ndarray) -> np.ndarray:
        """Eq. 11-12: the constraint matrix, F(q) q_dot = 0; shape (4, 6)."""
        _, _, theta, phi, _, _ = q
        a, om, r, d = self.a, self.one_minus_mu, self.r, self.d
        ct, st, sp = math.cos(theta), math.sin(theta), math.sin(phi)
        cb = math.cos(self.mu * phi)
        return np.array([
            [-st, ct, 0.0, 0.0, 0.0, 0.0],
            [ct, st, d / 2.0, 0.0, -r, 0.0],
            [ct, st, -d / 2.0, 0.0, 0.0, -r],
            [ct * sp, st * sp, -a * cb, a * om * cb, 0.0, 0.0],
        ])

    # -- dynamics -----------------------------------------------------------------------------
    def terms(self, phi: Any, v: Any, omega: Any, lib: ModuleType = math) -> tuple:
        """Mass matrix entries and velocity terms of the reduced dynamics.

        Returns ``(m11, m12, m22, c1, c2, phi_dot)``: Mbar = [[m11, m12], [m12, m22]] [kg,
        kg m, kg m^2] and C = (c1 [N], c2 [N m]); floats or arrays like ``phi``.
        """
        mu, a, om, h = self.mu, self.a, self.one_minus_mu, self.h
        sin, cos = lib.sin, lib.cos
        beta = mu * phi
        sb, cb = sin(beta), cos(beta)
        sp, cp = sin(phi), cos(phi)
        sd, cd = sp * cb - cp * sb, cp * cb + sp * sb  # sin, cos of phi - beta
        cb2 = cb * cb
        c = cd / cb
        c_p = (mu * sp - sd * cb) / cb2  # dc/dphi
        a_om = self.a_one_minus_mu
        g = sp / (a_om * cb)
        g_p = (cp * cb + mu * sp * sb) / (a_om * cb2)  # dg/dphi
        mr, jr = self.m_trailer, self.j_trailer
        m11 = self.m_tractor + mr * c * c + jr * g * g
        m12 = jr * g * h
        m22 = self.m22
        phi_dot = (omega - v * sp / (a * cb)) / om
        pv = phi_dot * v
        c1 = pv * (mr * c * c_p + jr * g * g_p)
        c2 = pv * jr * h * g_p
        return m11, m12, m22, c1, c2, phi_dot

    def accelerations(
        self, phi: Any, v: Any, omega: Any, torque_right: Any, torque_left: Any,
        lib: ModuleType = math,
    ) -> tuple:
        """Forward dynamics (Eq. 16): (v_dot [m/s^2], omega_dot [rad/s^2], phi_dot [rad/s])."""
        m11, m12, m22, c1, c2, phi_dot = self.terms(phi, v, omega, lib)
        f1 = (torque_right + torque_left) / self.r - c1
        f2 = self.d * (torque_right - torque_left) / (2.0 * self.r) - c2
        det = m11 * m22 - m12 * m12
        return (m22 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det, phi_dot

    def torques(
        self, phi: Any, v: Any, omega: Any, h1: Any, h2: Any, lib: ModuleType = math
    ) -> tuple:
        """Torque map (Eq. 28): wheel torques (T_r, T_l) [N m] that give V_dot = (h1, h2)."""
        m11, m12, m22, c1, c2, _ = self.terms(phi, v, omega, lib)
        f1 = m11 * h1 + m12 * h2 + c1
        f2 = m12 * h1 + m22 * h2 + c2
        half = 0.5 * self.r * f1
        turn = self.r * f2 / self.d
        return half + turn, half - turn

    def kinetic_energy(self, phi: Any, v: Any, omega: Any, lib: ModuleType = math) -> Any:
        """Kinetic energy [J] of all bodies on the constraint manifold: V^T Mbar V / 2."""
        m11, m12, m22, *_ = self.terms(phi, v, omega, lib)
        return 0.5 * (m11 * v * v + 2.0 * m12 * v * omega + m22 * omega * omega)

    # -- steady state on a circle -------------------------------------------------------------
    def circle_steady_state(self, radius: float) -> tuple[float, float]:
        """Steady hitch angle phi [rad] and trailer radius R0 [m] for P on a circle
        (:func:`steady_hitch` with this robot's a and mu)."""
        return steady_hitch(self.a, self.mu, radius)


def steady_hitch(a: float, mu: float, radius: float) -> tuple[float, float]:
    """Steady hitch angle phi [rad] and trailer radius R0 [m] behind a hitch point on a circle.

    A hitch point moving along its body's heading on a circle of radius R turning left at
    constant speed leaves its trailer (link a [m], gear mu) with phi_dot = 0 when
    sin(phi) / cos(mu phi) = a / R (Eq. 10 with omega = v / R). Both bodies then turn at the
    same rate about the centre, so R0 / R = v0 / v = cos(phi - beta) / cos(beta) (Eq. 8), i.e.
    R0 = a cos(phi - beta) / sin(phi). The hitch point is P for the first trailer and the
    axle midpoint of the trailer ahead down a chain (``docs/model.md``, sections 7 and 10).
    """
    from scipy.optimize import brentq

    if radius <= 0.0 or not math.isfinite(radius):
        raise ValueError(f"radius = {radius!r} must be a finite number > 0")

    def residual(phi: float) -> float:
        return math.sin(phi) - a / radius * math.cos(mu * phi)

    # residual(0) < 0; the first root lies where sin(phi) grows past a/R cos(mu phi),
    # below pi (jackknife) and below the singularity |mu phi| = pi/2.
    upper = min(math.pi / 2.0, BETA_LIMIT / abs(mu)) if mu else math.pi / 2.0
    if residual(upper) <= 0.0 and mu:
        upper = min(math.pi, BETA_LIMIT / abs(mu))
    if residual(upper) <= 0.0:
        raise ValueError(
            f"no steady hitch angle on a circle of radius {radius!r} m for a = {a!r} m, "
            f"mu = {mu!r}: the trailer cannot settle (a / R too large)"
        )
    phi = brentq(residual, 0.0, upper, xtol=1e-15, rtol=1e-15)
    beta = mu * phi
    return phi, a * math.cos(phi - beta) / math.sin(phi)
