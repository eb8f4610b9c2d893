"""The slip-free model of a tractor pulling a chain of N >= 1 gear-steered trailers.

Derived in ``docs/model.md`` (section 9). The robot is a
:class:`~ttwr_mj.core.topology.Topology`: the tractor's axle midpoint P = (x, y) and yaw theta,
then trailer k = 0 .. N-1 with its axle midpoint Q_k, yaw theta_k, link a_k and gear mu_k.
Trailer k is hitched at the axle midpoint of the body ahead (P for k = 0, Q_{k-1} after); its
hitch angle is phi_k = theta_{k-1} - theta_k (theta_{-1} = theta), its steering angle
beta_k = mu_k phi_k (Eq. 4), and the link from Q_k to the hitch point has direction
theta_k + beta_k (Eq. 7). The state is (x, y, theta, phi_0 .. phi_{N-1}, v, omega): the
reduced velocities V = (v, omega) of the tractor stay the two degrees of freedom for any N.

Kinematics, hitch by hitch (Theorem 1 with the body ahead in place of the tractor: its axle
midpoint moves along its heading at u_{k-1} while it turns at w_{k-1}; (u_{-1}, w_{-1}) = V)::

    u_k     = c_k u_{k-1},                c_k = cos(phi_k - beta_k) / cos(beta_k)
    w_k     = g_k u_{k-1} + h_k w_{k-1},  g_k = sin(phi_k) / (a_k (1 - mu_k) cos(beta_k)),
                                          h_k = -mu_k / (1 - mu_k)
    phi_k'  = (w_{k-1} - u_{k-1} sin(phi_k) / (a_k cos(beta_k))) / (1 - mu_k)

so each body's (u_b, w_b) = J_b(phi) V, J_b the product of the hitch maps
H_k = [[c_k, 0], [g_k, h_k]] before it, and d/dt (u_b, w_b) = J_b V' + b_b with
b_k = H_k' phi_k' (u_{k-1}, w_{k-1}) + H_k b_{k-1} (b_{-1} = 0, H_k' = [[c_k', 0], [g_k', 0]]).

Dynamics by Kane's method, the partial velocities of body b being J_b::

    Mbar(phi) V' + C(phi, V) = B T,   Mbar = sum_b J_b^T D_b J_b,   C = sum_b J_b^T D_b b_b

with D_b = diag(m_b, J_b) the effective mass and yaw inertia of body b and its two wheels
(translation, spin and yaw: ``docs/model.md`` section 3, each with its own axle's wheels and
track) and B = [[1/r, 1/r], [d/(2r), -d/(2r)]] of the tractor's driven axle (Eq. 28). For
N = 1 every term is :class:`ttwr_mj.core.model.SlipFreeModel`'s, summed in another order.

The functions take plain floats and use :mod:`math`; the hitch angles are a sequence of N.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from types import ModuleType

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.model import BETA_LIMIT, SingularityError, steady_hitch
from ttwr_mj.core.topology import Topology, Tractor, Trailer

__all__ = ["ChainModel", "circle_radii"]


def _effective(body: Tractor | Trailer) -> tuple[float, float]:
    """(m_b [kg], J_b [kg m^2]): the body with its two wheels, translating, spinning and
    yawing with it (``docs/model.md`` section 3)."""
    w, r, d = body.wheel, body.wheel.radius, body.track
    wheel_eff = w.mass + w.spin_inertia / r**2  # M_w + I_w / r^2
    yaw_wheels = 2.0 * w.yaw_inertia + wheel_eff * d * d / 2.0
    return body.mass + 2.0 * wheel_eff, body.yaw_inertia + yaw_wheels


class ChainModel:
    """Reduced slip-free dynamics of a tractor and the chain of trailers of ``topology``.

    Parameters
    ----------
    topology:
        The tractor and its N >= 1 trailers (:class:`~ttwr_mj.core.topology.Topology`;
        :attr:`ttwr_mj.core.params.RobotParams.topology` is the one-trailer robot).
    """

    def __init__(self, topology: Topology) -> None:
        if not isinstance(topology, Topology):
            raise ParameterError("is not a Topology", owner="ChainModel", field="topology",
                                 value=topology, valid="a Topology")
        self.topology = topology
        self.n = len(topology.trailers)
        self.m_tractor, self.j_tractor = _effective(topology.tractor)
        trailers = topology.trailers
        self.m_trailers, self.j_trailers = map(tuple, zip(*map(_effective, trailers),
                                                          strict=True))
        self.a = tuple(t.link_length for t in trailers)
        self.mu = tuple(t.mu for t in trailers)
        self.one_minus_mu = tuple(1.0 - t.mu for t in trailers)
        self.h = tuple(-t.mu / (1.0 - t.mu) for t in trailers)
        self.r, self.d = topology.tractor.wheel.radius, topology.tractor.track

    def _check(self, phis: Sequence[float]) -> None:
        if len(phis) != self.n:
            raise ParameterError(f"must hold one hitch angle per trailer ({self.n})",
                                 owner="ChainModel", field="phis", value=tuple(phis),
                                 valid=f"{self.n} angles")

    # -- kinematics ---------------------------------------------------------------------------
    def poses(self, x: float, y: float, theta: float, phis: Sequence[float]
              ) -> list[tuple[float, float, float]]:
        """Every trailer's pose (x_k [m], y_k [m], theta_k [rad]), trailer 0 first: Q_k is
        the hitch point less a_k along theta_k + beta_k (Eq. 7)."""
        self._check(phis)
        out = []
        for a, mu, phi in zip(self.a, self.mu, phis, strict=True):
            theta = theta - phi
            psi = theta + mu * phi  # direction of the link from Q_k to the hitch point
            x, y = x - a * math.cos(psi), y - a * math.sin(psi)
            out.append((x, y, theta))
        return out

    def velocities(self, phis: Sequence[float], v: float, omega: float
                   ) -> tuple[list[tuple[float, float]], list[float]]:
        """Every trailer's (u_k [m/s], w_k [rad/s]) (its speed along its heading and its yaw
        rate) and every hitch rate phi_k' [rad/s], trailer 0 first."""
        self._check(phis)
        speeds, rates = [], []
        u, w = v, omega
        for a, mu, om, h, phi in zip(self.a, self.mu, self.one_minus_mu, self.h, phis,
                                     strict=True):
            cb, sp = math.cos(mu * phi), math.sin(phi)
            rates.append((w - u * sp / (a * cb)) / om)
            u, w = math.cos(phi - mu * phi) / cb * u, sp / (a * om * cb) * u + h * w
            speeds.append((u, w))
        return speeds, rates

    def hitch_rates(self, phis: Sequence[float], v: float, omega: float) -> list[float]:
        """d(phi_k')/d(phi_k) [1/s] at fixed V and fixed hitches ahead, for every hitch:
        -u_{k-1} g_k'(phi_k), the eigenvalues of the hitch modes (the hitch equations are
        lower-triangular in the hitch angles; ``SlipFreeModel.hitch_rate`` for k = 0)."""
        speeds, _ = self.velocities(phis, v, omega)
        out = []
        for k, (a, mu, om, phi) in enumerate(zip(self.a, self.mu, self.one_minus_mu, phis,
                                                 strict=True)):
            u = v if k == 0 else speeds[k - 1][0]
            beta = mu * phi
            cb = math.cos(beta)
            g_p = (math.cos(phi) * cb + mu * math.sin(phi) * math.sin(beta)) \
                / (a * om * cb * cb)
            out.append(-u * g_p)
        return out

    def body_rates(self, phis: Sequence[float], v: float, omega: float, v_dot: float,
                   omega_dot: float) -> list[tuple[float, float, float, float]]:
        """Every trailer's (u_k [m/s], w_k [rad/s], u_k' [m/s^2], w_k' [rad/s^2]), trailer 0
        first, under the tractor's accelerations (v', omega'): the hitch maps down the chain
        (module notes), u_k' = c_k' phi_k' u_{k-1} + c_k u_{k-1}' and
        w_k' = g_k' phi_k' u_{k-1} + g_k u_{k-1}' + h_k w_{k-1}', c_k', g_k' in closed form
        (as :meth:`terms` has them)."""
        self._check(phis)
        out = []
        u, w, du, dw = v, omega, v_dot, omega_dot
        for k, phi in enumerate(phis):
            mu, a, om, h = self.mu[k], self.a[k], self.one_minus_mu[k], self.h[k]
            beta = mu * phi
            sb, cb = math.sin(beta), math.cos(beta)
            sp, cp = math.sin(phi), math.cos(phi)
            c = (cp * cb + sp * sb) / cb
            c_p = (mu * sp - (sp * cb - cp * sb) * cb) / (cb * cb)
            g = sp / (a * om * cb)
            g_p = (cp * cb + mu * sp * sb) / (a * om * cb * cb)
            rate = (w - u * sp / (a * cb)) / om
            u, w, du, dw = (c * u, g * u + h * w, c_p * rate * u + c * du,
                            g_p * rate * u + g * du + h * dw)
            out.append((u, w, du, dw))
        return out

    # -- dynamics -----------------------------------------------------------------------------
    def terms(self, phis: Sequence[float], v: float, omega: float) -> tuple:
        """Mass matrix entries and velocity terms of the reduced dynamics.

        Returns ``(m11, m12, m22, c1, c2, phi_dots)``: Mbar = [[m11, m12], [m12, m22]] [kg,
        kg m, kg m^2], C = (c1 [N], c2 [N m]) and the hitch rates [rad/s] (a list of N).
        """
        self._check(phis)
        m11, m12, m22, c1, c2 = self.m_tractor, 0.0, self.j_tractor, 0.0, 0.0
        u, w = v, omega  # the body ahead's speed and yaw rate
        ju, jw = (1.0, 0.0), (0.0, 1.0)  # their rows of J_b: d(u, w) / d(v, omega)
        bu, bw = 0.0, 0.0  # J_b' V, the part of d(u, w)/dt not from V'
        rates = []
        for k, phi in enumerate(phis):
            mu, a, om, h = self.mu[k], self.a[k], self.one_minus_mu[k], self.h[k]
            beta = mu * phi
            sb, cb = math.sin(beta), math.cos(beta)
            sp, cp = math.sin(phi), math.cos(phi)
            sd, cd = sp * cb - cp * sb, cp * cb + sp * sb  # sin, cos of phi - beta
            cb2 = cb * cb
            c = cd / cb
            c_p = (mu * sp - sd * cb) / cb2  # dc/dphi
            a_om = a * om
            g = sp / (a_om * cb)
            g_p = (cp * cb + mu * sp * sb) / (a_om * cb2)  # dg/dphi
            rate = (w - u * sp / (a * cb)) / om
            rates.append(rate)
            pu = rate * u
            bu, bw = c_p * pu + c * bu, g_p * pu + g * bu + h * bw
            ju, jw = (c * ju[0], c * ju[1]), (g * ju[0] + h * jw[0], g * ju[1] + h * jw[1])
            u, w = c * u, g * u + h * w
            mr, jr = self.m_trailers[k], self.j_trailers[k]
            m11 = m11 + mr * ju[0] * ju[0] + jr * jw[0] * jw[0]
            m12 = m12 + mr * ju[0] * ju[1] + jr * jw[0] * jw[1]
            m22 = m22 + mr * ju[1] * ju[1] + jr * jw[1] * jw[1]
            c1 = c1 + mr * ju[0] * bu + jr * jw[0] * bw
            c2 = c2 + mr * ju[1] * bu + jr * jw[1] * bw
        return m11, m12, m22, c1, c2, rates

    def accelerations(self, phis: Sequence[float], v: float, omega: float,
                      torque_right: float, torque_left: float) -> tuple:
        """Forward dynamics: (v' [m/s^2], omega' [rad/s^2], phi_dots [rad/s], a list of N)."""
        m11, m12, m22, c1, c2, rates = self.terms(phis, v, omega)
        f1 = (torque_right + torque_left) / self.r - c1
        f2 = self.d * (torque_right - torque_left) / (2.0 * self.r) - c2
        det = m11 * m22 - m12 * m12
        return (m22 * f1 - m12 * f2) / det, (m11 * f2 - m12 * f1) / det, rates

    def torques(self, phis: Sequence[float], v: float, omega: float, h1: float, h2: float,
                lib: ModuleType = math) -> tuple[float, float]:
        """Torque map (Eq. 28): wheel torques (T_r, T_l) [N m] that give V' = (h1, h2);
        floats (``lib`` is :mod:`math`: the signature of
        :meth:`ttwr_mj.core.model.SlipFreeModel.torques`)."""
        if lib is not math:
            raise ParameterError("the torque map of a chain takes one case (floats)",
                                 owner="ChainModel.torques", field="lib", value=lib,
                                 valid="math")
        m11, m12, m22, c1, c2, _ = self.terms(phis, v, omega)
        f1 = m11 * h1 + m12 * h2 + c1
        f2 = m12 * h1 + m22 * h2 + c2
        half = 0.5 * self.r * f1
        turn = self.r * f2 / self.d
        return half + turn, half - turn

    def kinetic_energy(self, phis: Sequence[float], v: float, omega: float) -> float:
        """Kinetic energy [J] of all bodies and wheels on the constraint manifold:
        V^T Mbar V / 2."""
        m11, m12, m22, *_ = self.terms(phis, v, omega)
        return 0.5 * (m11 * v * v + 2.0 * m12 * v * omega + m22 * omega * omega)

    def derivative(self, state: Sequence[float], torque_right: float, torque_left: float
                   ) -> list[float]:
        """d/dt of the state (x, y, theta, phi_0 .. phi_{N-1}, v, omega) under the torques.

        Raises
        ------
        SingularityError
            Where |beta_k| reaches :data:`~ttwr_mj.core.model.BETA_LIMIT` at any hitch.
        """
        if len(state) != self.n + 5:
            raise ParameterError(f"must be (x, y, theta, {self.n} hitch angles, v, omega)",
                                 owner="ChainModel", field="state", value=tuple(state),
                                 valid=f"{self.n + 5} numbers")
        theta, phis, v, omega = state[2], state[3:3 + self.n], state[-2], state[-1]
        for k, (mu, phi) in enumerate(zip(self.mu, phis, strict=True)):
            if abs(mu * phi) >= BETA_LIMIT:
                raise SingularityError(f"beta_{k} reached the singularity pi/2")
        dv, dom, rates = self.accelerations(phis, v, omega, torque_right, torque_left)
        return [v * math.cos(theta), v * math.sin(theta), omega, *rates, dv, dom]


def circle_radii(topology: Topology, radius: float) -> tuple[list[float], list[float]]:
    """Steady hitch angles phi_k [rad] and trailer radii R_k [m] behind a tractor whose P
    runs on a circle of ``radius`` R [m] turning left (``docs/model.md``, section 10).

    The recursion down the chain: trailer k's hitch point is the axle midpoint of the body
    ahead, which runs on the circle R_{k-1} (R_{-1} = R) along its heading, so trailer k
    settles at sin(phi_k) / cos(mu_k phi_k) = a_k / R_{k-1} on the circle
    R_k = R_{k-1} cos(phi_k - beta_k) / cos(beta_k) (:func:`ttwr_mj.core.model.steady_hitch`).
    """
    phis, radii = [], []
    for k, trailer in enumerate(topology.trailers):
        try:
            phi, radius = steady_hitch(trailer.link_length, trailer.mu, radius)
        except ValueError as exc:
            raise ValueError(f"trailer {k}: {exc}") from exc
        phis.append(phi)
        radii.append(radius)
    return phis, radii
