"""The slip-free model checked against what physics demands, not against the printed formulas.

The strongest check is an independent derivation: the textbook Lagrange-multiplier equations
in full coordinates (both bodies and all four wheels, unconstrained kinetic energy, six
non-holonomic constraints) solved as a DAE at random states must give the same accelerations
as the reduced model of ``ttwr_mj.model``.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.params import RobotParams

ROOT = Path(__file__).resolve().parents[2]

ROBOTS = [
    RobotParams(link_length=0.2, mu=0.0),
    RobotParams(link_length=1.0, mu=0.5),
    RobotParams(link_length=0.4, mu=-4.0),
    RobotParams(link_length=0.7, mu=0.8, wheel_mass=1.3, trailer_mass=9.0, track=0.35),
]


def random_states(rng: np.random.Generator, n: int) -> list[tuple[float, ...]]:
    """(x, y, theta, phi, v, omega) with |beta| well inside pi/2."""
    out = []
    for _ in range(n):
        out.append((rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi),
                    rng.uniform(-0.25, 0.25), rng.uniform(-1.5, 1.5), rng.uniform(-2, 2)))
    return out


class FullCoordinates:
    """Independent model: q = (x, y, theta, phi, th_r, th_l, th0_r, th0_l), Lagrange-DAE."""

    def __init__(self, robot: RobotParams) -> None:
        self.p = robot

    def points(self, q: np.ndarray) -> list[np.ndarray]:
        """Centres of mass: tractor, its right/left wheel, trailer, its right/left wheel."""
        p = self.p
        x, y, th, phi = q[:4]
        half = p.track / 2.0
        th0 = th - phi
        psi = th0 + p.mu * phi
        qx, qy = x - p.link_length * math.cos(psi), y - p.link_length * math.sin(psi)
        n, n0 = np.array([-math.sin(th), math.cos(th)]), np.array([-math.sin(th0), math.cos(th0)])
        P, Q = np.array([x, y]), np.array([qx, qy])
        return [P, P - half * n, P + half * n, Q, Q - half * n0, Q + half * n0]

    def jac(self, q: np.ndarray) -> list[np.ndarray]:
        """Analytic Jacobians d(point)/dq, each (2, 8), in the order of :meth:`points`."""
        p = self.p
        th, phi = q[2], q[3]
        half, th0 = p.track / 2.0, th - phi
        psi = th0 + p.mu * phi
        e, e0 = np.array([math.cos(th), math.sin(th)]), np.array([math.cos(th0), math.sin(th0)])
        u = p.link_length * np.array([math.sin(psi), -math.cos(psi)])  # dQ/dtheta
        jp = np.zeros((2, 8))
        jp[:, 0], jp[:, 1] = (1.0, 0.0), (0.0, 1.0)
        jq = jp.copy()
        jq[:, 2], jq[:, 3] = u, -(1.0 - p.mu) * u
        out = [jp]
        for sign in (1.0, -1.0):  # right wheel P - half n, left P + half n; dn/dtheta = -e
            j = jp.copy()
            j[:, 2] = sign * half * e
            out.append(j)
        out.append(jq)
        for sign in (1.0, -1.0):
            j = jq.copy()
            j[:, 2] += sign * half * e0
            j[:, 3] -= sign * half * e0
            out.append(j)
        return out

    def mass(self, q: np.ndarray) -> np.ndarray:
        p = self.p
        masses = [p.tractor_mass, p.wheel_mass, p.wheel_mass,
                  p.trailer_mass, p.wheel_mass, p.wheel_mass]
        m = sum(mi * j.T @ j for mi, j in zip(masses, self.jac(q), strict=True))
        yaw_t = np.zeros(8)
        yaw_t[2] = 1.0
        yaw_r = np.zeros(8)
        yaw_r[2], yaw_r[3] = 1.0, -1.0
        m += (p.tractor_yaw_inertia + 2 * p.wheel_yaw_inertia) * np.outer(yaw_t, yaw_t)
        m += (p.trailer_yaw_inertia + 2 * p.wheel_yaw_inertia) * np.outer(yaw_r, yaw_r)
        for k in range(4, 8):
            m[k, k] += p.wheel_spin_inertia
        return m

    def constraints(self, q: np.ndarray) -> np.ndarray:
        p = self.p
        th, phi = q[2], q[3]
        th0 = th - phi
        jq = self.jac(q)[3]
        e, n = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th), math.cos(th)])
        e0, n0 = np.array([math.cos(th0), math.sin(th0)]), np.array([-math.sin(th0), math.cos(th0)])
        f = np.zeros((6, 8))
        f[0, :2] = n
        for row, sign, wheel in ((1, 1.0, 4), (2, -1.0, 5)):
            f[row, :2] = e
            f[row, 2] = sign * p.track / 2
            f[row, wheel] = -p.wheel_radius
        f[3] = n0 @ jq
        for row, sign, wheel in ((4, 1.0, 6), (5, -1.0, 7)):
            f[row] = e0 @ jq
            f[row, 2] += sign * p.track / 2
            f[row, 3] -= sign * p.track / 2
            f[row, wheel] = -p.wheel_radius
        return f

    def accelerations(self, state: tuple[float, ...], torques: tuple[float, float]) -> np.ndarray:
        x, y, th, phi, v, om = state
        model = SlipFreeModel(self.p)
        v0, om0, phid = model.trailer_velocity(phi, v, om)
        r, half = self.p.wheel_radius, self.p.track / 2
        q = np.array([x, y, th, phi, 0.1, 0.2, 0.3, 0.4])
        qd = np.array([v * math.cos(th), v * math.sin(th), om, phid, (v + half * om) / r,
                       (v - half * om) / r, (v0 + half * om0) / r, (v0 - half * om0) / r])
        f = self.constraints(q)
        assert np.allclose(f @ qd, 0.0, atol=1e-9), "q_dot must satisfy all six constraints"
        h = 1e-5
        dm = []
        fdot = np.zeros_like(f)
        for k in range(8):
            dq = np.zeros(8)
            dq[k] = h
            dm.append((self.mass(q + dq) - self.mass(q - dq)) / (2 * h))
            fdot += (self.constraints(q + dq) - self.constraints(q - dq)) / (2 * h) * qd[k]
        mdot = sum(dmk * qd[k] for k, dmk in enumerate(dm))
        grad = np.array([0.5 * qd @ dmk @ qd for dmk in dm])
        c = mdot @ qd - grad
        gen = np.zeros(8)
        gen[4], gen[5] = torques
        kkt = np.block([[self.mass(q), -f.T], [f, np.zeros((6, 6))]])
        sol = np.linalg.solve(kkt, np.concatenate([gen - c, -fdot @ qd]))
        qdd = sol[:8]
        v_dot = qdd[0] * math.cos(th) + qdd[1] * math.sin(th)
        return np.array([v_dot, qdd[2]])


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"a={r.link_length},mu={r.mu}")
def test_reduced_dynamics_equal_the_full_coordinate_lagrange_dae(robot: RobotParams) -> None:
    # The DAE differentiates the mass and constraint matrices by central differences
    # (h = 1e-5), whose truncation error is ~1e-9 of the terms: measured 4.2e-9 relative (to
    # max(|ref|, 0.1)); bound 2e-8 relative, 2e-9 absolute (4.7x).
    rng = np.random.default_rng(1)
    model, full = SlipFreeModel(robot), FullCoordinates(robot)
    for state in random_states(rng, 6):
        torques = (rng.uniform(-2, 2), rng.uniform(-2, 2))
        _, _, _, phi, v, om = state
        ours = np.array(model.accelerations(phi, v, om, *torques)[:2])
        ref = full.accelerations(state, torques)
        assert ours == pytest.approx(ref, rel=2e-8, abs=2e-9)


def test_reduced_mass_matrix_is_the_kinetic_energy_of_every_body() -> None:
    robot = ROBOTS[2]
    model, full = SlipFreeModel(robot), FullCoordinates(robot)
    rng = np.random.default_rng(2)
    for x, y, th, phi, v, om in random_states(rng, 5):
        v0, om0, phid = model.trailer_velocity(phi, v, om)
        r, half = robot.wheel_radius, robot.track / 2
        q = np.array([x, y, th, phi, 0, 0, 0, 0])
        qd = np.array([v * math.cos(th), v * math.sin(th), om, phid, (v + half * om) / r,
                       (v - half * om) / r, (v0 + half * om0) / r, (v0 - half * om0) / r])
        assert model.kinetic_energy(phi, v, om) == pytest.approx(
            0.5 * qd @ full.mass(q) @ qd, rel=1e-9)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"a={r.link_length},mu={r.mu}")
def test_constraint_matrix_annihilates_the_kinematics(robot: RobotParams) -> None:
    # F(q) S(q) = 0 (Section 3.2): the columns of S span the admissible velocities.
    model = SlipFreeModel(robot)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = np.array([*rng.uniform(-2, 2, 3), rng.uniform(-0.3, 0.3), *rng.uniform(-5, 5, 2)])
        assert np.abs(model.F(q) @ model.S(q)).max() < 1e-12


def test_theorem_1_trailer_moves_without_lateral_slip_along_its_heading() -> None:
    # Integrate P along q_dot = S V, rebuild Q from the geometry (P, theta, phi), and check that
    # Q's velocity is v0 along the trailer heading (Eq. 8-10, 30) and zero across it. The
    # velocity is a one-step difference of Q (dt = 1e-5 s) against the values at the step's
    # midpoint: error O(dt^2 |d3Q/dt3|), measured 2.2e-11 m/s along and 6.8e-12 m/s across;
    # bounds 1e-10 (4.5x) and 3e-11 (4.4x).
    robot = RobotParams(link_length=0.6, mu=-1.5)
    model = SlipFreeModel(robot)
    x, y, th, phi, dt = 0.0, 0.0, 0.3, 0.1, 1e-5
    checked = 0
    for step in range(2000):
        t = step * dt
        v, om = 1.0 + 0.5 * math.sin(3 * t), 0.8 * math.cos(2 * t)
        q_before = np.array(model.trailer_pose(x, y, th, phi)[:2])
        # midpoint step of the kinematics
        _, _, phid = model.trailer_velocity(phi, v, om)
        thm, phim = th + 0.5 * dt * om, phi + 0.5 * dt * phid
        v0m, _, phidm = model.trailer_velocity(phim, v, om)
        x, y = x + dt * v * math.cos(thm), y + dt * v * math.sin(thm)
        th, phi = th + dt * om, phi + dt * phidm
        q_after = np.array(model.trailer_pose(x, y, th, phi)[:2])
        if step % 400 == 0:
            vel = (q_after - q_before) / dt
            th0 = thm - phim
            assert vel @ [math.cos(th0), math.sin(th0)] == pytest.approx(v0m, abs=1e-10)
            assert vel @ [-math.sin(th0), math.cos(th0)] == pytest.approx(0.0, abs=3e-11)
            checked += 1
    assert checked == 5 and abs(phi - 0.1) > 0.004  # the hitch angle moved (by 0.005 rad)


def trailer_from_geometry(a: float, mu: float, x: float, y: float, theta: float,
                          phi: float) -> np.ndarray:
    """Q of Eq. 7 written out here: the link QP has direction theta - phi + mu phi."""
    psi = theta - phi + mu * phi
    return np.array([x - a * math.cos(psi), y - a * math.sin(psi)])


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"a={r.link_length},mu={r.mu}")
def test_theorem_1_is_the_only_trailer_motion_the_geometry_allows_without_lateral_slip(
        robot: RobotParams) -> None:
    # Independent of Eq. 8-10: move P with (v, omega) and the hitch with a trial rate p for a
    # time h, rebuild Q from the geometry alone, and find the p for which Q does not move
    # across its heading (Q's velocity is affine in p: two trials fix it). That p is phi_dot,
    # Q's velocity along the heading is v0, and omega - p is omega0. Central differences
    # (h = 1e-5) err by ~h^2 |d3Q/dt3| + eps / h: measured 3.2e-10 (phi_dot, relative to
    # max(1, |phi_dot|)), 4.1e-10 m/s (v0), 3.0e-10 (omega0); bound 1.5e-9 (3.7x to 5x).
    model = SlipFreeModel(robot)
    a, mu, h = robot.link_length, robot.mu, 1e-5
    rng = np.random.default_rng(7)
    for x, y, th, phi, v, om in random_states(rng, 8):
        def q_velocity(p: float, state=(x, y, th, phi, v, om)) -> np.ndarray:
            x, y, th, phi, v, om = state
            ends = [trailer_from_geometry(a, mu, x + e * h * v * math.cos(th),
                                          y + e * h * v * math.sin(th), th + e * h * om,
                                          phi + e * h * p) for e in (-1.0, 1.0)]
            return (ends[1] - ends[0]) / (2 * h)

        th0 = th - phi
        heading, normal = np.array([math.cos(th0), math.sin(th0)]), np.array(
            [-math.sin(th0), math.cos(th0)])
        lat0, lat1 = q_velocity(0.0) @ normal, q_velocity(1.0) @ normal
        p = -lat0 / (lat1 - lat0)
        v0, omega0, phi_dot = model.trailer_velocity(phi, v, om)
        assert phi_dot == pytest.approx(p, rel=1.5e-9, abs=1.5e-9)
        assert v0 == pytest.approx(q_velocity(p) @ heading, abs=1.5e-9)
        assert omega0 == pytest.approx(om - p, rel=1.5e-9, abs=1.5e-9)
        # Eq. 30 as printed, v0 = -cos(beta - phi) / cos(beta) v, has the opposite sign: it
        # would drive the trailer backwards behind a forward tractor (docs/model.md, #3).
        beta = mu * phi
        assert -math.cos(beta - phi) / math.cos(beta) * v == pytest.approx(-v0, rel=1e-12)


def test_torque_map_inverts_the_forward_dynamics() -> None:
    model = SlipFreeModel(ROBOTS[1])
    for phi, v, om, h1, h2 in [(0.2, 1.0, 0.3, 0.5, -0.2), (-0.4, 0.1, -1.0, -1.0, 2.0)]:
        tr, tl = model.torques(phi, v, om, h1, h2)
        dv, dom, _ = model.accelerations(phi, v, om, tr, tl)
        assert (dv, dom) == pytest.approx((h1, h2), rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"a={r.link_length},mu={r.mu}")
def test_the_torque_map_is_the_inverse_of_s_transpose_e_and_the_printed_a1_is_not(
        robot: RobotParams) -> None:
    # Eq. 28: T = A_1 (Mbar H + C) with A_1 = (S^T E)^-1, S^T E the wheel rows of S (Eq. 13)
    # transposed. The map must satisfy S^T E T = Mbar H + C (to rounding: measured 5.3e-16
    # relative, bound 2e-15). The printed A_1 = [[r/2, -r/d], [r/2, -r/d]] has two equal rows:
    # it gives T_r = T_l whatever yaw acceleration is asked for.
    model = SlipFreeModel(robot)
    r, d = robot.wheel_radius, robot.track
    printed = np.array([[r / 2, -r / d], [r / 2, -r / d]])
    rng = np.random.default_rng(5)
    for x, y, th, phi, v, om in random_states(rng, 5):
        h1, h2 = rng.uniform(-2, 2, 2)
        s_t_e = model.S(np.array([x, y, th, phi, 0.0, 0.0]))[4:6].T
        m11, m12, m22, c1, c2, _ = model.terms(phi, v, om)
        wanted = np.array([m11 * h1 + m12 * h2 + c1, m12 * h1 + m22 * h2 + c2])
        torques = np.array(model.torques(phi, v, om, h1, h2))
        np.testing.assert_allclose(s_t_e @ torques, wanted, rtol=2e-15,
                                   atol=2e-15 * np.abs(wanted).max())
        tr, tl = printed @ wanted
        assert tr == tl and abs(torques[0] - torques[1]) > 1e-3


@pytest.mark.parametrize("torques", [(0.0, 0.0), (0.4, 0.35)])
def test_energy_balance_kinetic_energy_change_equals_wheel_work(torques: tuple) -> None:
    # dK/dt = T_r theta_r_dot + T_l theta_l_dot: the constraint forces do no work. Integrated
    # with RK4 at 1 ms for 3 s, the balance closes to ~1e-9 J (integration error O(h^4)).
    from ttwr_mj.plants.analytic import AnalyticPlant

    robot = RobotParams(link_length=0.5, mu=0.4)
    plant = AnalyticPlant(robot, control_period=1e-3)
    model = plant.model
    plant.reset(0.0, 0.0, 0.0, 0.05)
    plant.state[4], plant.state[5] = 0.8, 0.6  # start moving: v, omega
    k0 = model.kinetic_energy(plant.state[3], 0.8, 0.6)
    work, tr, tl = 0.0, *torques
    r, half = robot.wheel_radius, robot.track / 2

    def power() -> float:
        _, _, _, _, v, om, _ = plant.state
        return (tr * (v + half * om) + tl * (v - half * om)) / r

    p_prev = power()
    for _ in range(3000):
        plant.advance(tr, tl)
        p_now = power()
        work += 0.5 * (p_prev + p_now) * 1e-3  # trapezoid; error O(dt^2) ~ 1e-7 J
        p_prev = p_now
    k1 = model.kinetic_energy(plant.state[3], plant.state[4], plant.state[5])
    assert plant.failure() is None
    if torques == (0.0, 0.0):
        assert k1 == pytest.approx(k0, abs=1e-9)
    else:
        assert k1 - k0 == pytest.approx(work, abs=1e-5 * max(1.0, abs(work)))
        assert abs(work) > 1.0  # the torques really did work


def test_circle_steady_state_closed_form_matches_fig_9() -> None:
    # a = 1, R = sqrt(2): mu = 0 gives the unit circle, mu = 0.5 puts Q on the tractor's circle.
    for mu, r0 in ((0.0, 1.0), (0.5, math.sqrt(2.0))):
        _, radius = SlipFreeModel(RobotParams(link_length=1.0, mu=mu)).circle_steady_state(
            math.sqrt(2.0))
        assert radius == pytest.approx(r0, abs=1e-12)


@pytest.mark.parametrize(("mu", "link", "radius"), [
    (0.0, 1.0, math.sqrt(2.0)), (0.5, 1.0, math.sqrt(2.0)), (0.0, 0.95, 1.0),
    (0.2, 0.5, 1.0), (0.2, 0.95, 1.0), (-4.0, 0.4, 1.0),
    (-10.0, 0.9, 1.0),  # three roots below pi/2: the steady state is the first
    (0.5, 1.6, 1.0),  # phi past pi/2
])
def test_circle_steady_state_puts_both_axles_on_concentric_circles(
        mu: float, link: float, radius: float) -> None:
    # The geometry, not the residual the code solves: P at (R, 0) heading +y (a left turn about
    # the origin) with the returned phi puts Q (Eq. 7) at the returned R0 from the centre with
    # its heading theta - phi tangent to that circle, so that both bodies turn about the
    # centre; and no smaller hitch angle does (the trailer settles at the first one it meets
    # growing from phi = 0). Rounding of the geometry: measured 3.3e-16; bound 1e-15 (3x).
    phi, r0 = SlipFreeModel(RobotParams(link_length=link, mu=mu)).circle_steady_state(radius)
    theta = 0.5 * math.pi

    def misalignment(p: float) -> float:  # Q . trailer heading: 0 when tangent
        q = trailer_from_geometry(link, mu, radius, 0.0, theta, p)
        return float(q @ [math.cos(theta - p), math.sin(theta - p)])

    q = trailer_from_geometry(link, mu, radius, 0.0, theta, phi)
    assert math.hypot(*q) == pytest.approx(r0, abs=1e-15)
    assert misalignment(phi) == pytest.approx(0.0, abs=1e-15)
    assert abs(mu * phi) < 0.5 * math.pi
    below = np.linspace(0.0, phi, 2001)[1:-1]
    assert all(misalignment(float(p)) * misalignment(float(below[0])) > 0 for p in below)


@pytest.mark.parametrize(("radius", "message"), [
    (0.0, r"radius = 0\.0 must be a finite number > 0"),
    (-1.0, r"radius = -1\.0 must be a finite number > 0"),
    (math.inf, r"radius = inf must be a finite number > 0"),
    (math.nan, r"radius = nan must be a finite number > 0"),
    (0.4, r"no steady hitch angle on a circle of radius 0\.4 m for a = 1\.0 m, mu = 0\.5"),
])
def test_circle_steady_state_refuses_a_circle_it_has_no_answer_for(radius, message) -> None:
    with pytest.raises(ValueError, match=message):
        SlipFreeModel(RobotParams(link_length=1.0, mu=0.5)).circle_steady_state(radius)


def test_a_batch_model_is_each_robots_model_evaluated_at_once() -> None:
    # SlipFreeModel.batch: every parameter an array over the robots, the same formulas on
    # arrays with lib=numpy; case i must be robot i's own model (measured: bit-identical; the
    # bound 1e-14 allows numpy's vectorised functions a different rounding).
    batch = SlipFreeModel.batch(ROBOTS)
    assert batch.robot is ROBOTS[0]
    rng = np.random.default_rng(6)
    states = np.array(random_states(rng, len(ROBOTS)))
    x, y, th, phi, v, om = states.T
    tr, tl = rng.uniform(-2, 2, (2, len(ROBOTS)))
    h1, h2 = rng.uniform(-2, 2, (2, len(ROBOTS)))
    arrays = [batch.trailer_pose(x, y, th, phi, np), batch.trailer_velocity(phi, v, om, np),
              batch.accelerations(phi, v, om, tr, tl, np), batch.torques(phi, v, om, h1, h2, np),
              (batch.kinetic_energy(phi, v, om, np),)]
    for i, robot in enumerate(ROBOTS):
        one = SlipFreeModel(robot)
        floats = [one.trailer_pose(x[i], y[i], th[i], phi[i]),
                  one.trailer_velocity(phi[i], v[i], om[i]),
                  one.accelerations(phi[i], v[i], om[i], tr[i], tl[i]),
                  one.torques(phi[i], v[i], om[i], h1[i], h2[i]),
                  (one.kinetic_energy(phi[i], v[i], om[i]),)]
        for got, want in zip(arrays, floats, strict=True):
            np.testing.assert_allclose([g[i] for g in got], want, rtol=1e-14, atol=1e-15)


def printed_lagrangian_mass(robot: RobotParams, phi: float) -> np.ndarray:
    """A(q) of Appendix B: the printed L = L_f + L_w, with Eq. 8 substituted into L_w."""
    p, r, d = robot, robot.wheel_radius, robot.track
    beta = p.mu * phi
    m_prime = 2 * p.wheel_mass + p.trailer_mass + 2 * p.wheel_spin_inertia / r**2
    c2 = (math.cos(phi - beta) / math.cos(beta)) ** 2
    k = ((p.wheel_mass * r * r + p.wheel_spin_inertia) * d * d / (2 * r * r)
         + 2 * p.wheel_yaw_inertia + p.trailer_yaw_inertia)
    a = np.zeros((6, 6))
    a[0, 0] = a[1, 1] = m_prime * c2 + p.tractor_mass
    a[2, 2] = k + 2 * p.wheel_yaw_inertia + p.tractor_yaw_inertia
    a[2, 3] = a[3, 2] = -k
    a[3, 3] = k
    a[4, 4] = a[5, 5] = p.wheel_mass * r * r + p.wheel_spin_inertia
    return a


def printed_u41(robot: RobotParams, phi: float, v: float) -> float:
    """u41 of Appendix B as printed: 2/cos^3(beta) m' cos(phi - beta) [mu sin(phi) -
    sin(phi - beta) cos(beta)] v^2."""
    p, r = robot, robot.wheel_radius
    beta = p.mu * phi
    m_prime = 2 * p.wheel_mass + p.trailer_mass + 2 * p.wheel_spin_inertia / r**2
    return (2 / math.cos(beta) ** 3 * m_prime * math.cos(phi - beta)
            * (p.mu * math.sin(phi) - math.sin(phi - beta) * math.cos(beta)) * v * v)


def printed_lagrangian_accelerations(
    robot: RobotParams, state: tuple, torques: tuple, u41: str = "derived"
) -> np.ndarray:
    """Eq. 14-16 applied to the printed Lagrangian, with U derived from it exactly (or, with
    ``u41="printed"``, its fourth entry as Appendix B prints it; its u11 and u21 are the
    derived ones)."""
    x, y, th, phi, v, om = state
    model = SlipFreeModel(robot)
    q, vel = np.array([x, y, th, phi, 0.0, 0.0]), np.array([v, om])
    s = model.S(q)
    qd = s @ vel
    h = 1e-6
    mass = printed_lagrangian_mass
    da = (mass(robot, phi + h) - mass(robot, phi - h)) / (2 * h)
    u = da * qd[3] @ qd  # dA/dt q_dot
    u[3] -= 0.5 * qd @ da @ qd  # - dL/dphi
    if u41 == "printed":
        u[3] = printed_u41(robot, phi, v)
    s_dot = np.zeros_like(s)
    for k in (2, 3):
        dq = np.zeros(6)
        dq[k] = h
        s_dot += (model.S(q + dq) - model.S(q - dq)) / (2 * h) * qd[k]
    e = np.zeros((6, 2))
    e[4, 0] = e[5, 1] = 1.0
    a = printed_lagrangian_mass(robot, phi)
    w = s.T @ a @ s
    return np.linalg.solve(w, s.T @ (e @ np.array(torques) - a @ s_dot @ vel - u))


def test_substituting_eq_8_into_the_lagrangian_gives_wrong_dynamics_unless_mu_is_half() -> None:
    # Finding (docs/model.md): L_w of Section 3.3 substitutes the non-holonomic relation Eq. 8
    # (v0 = c(phi) v) into the kinetic energy before applying Euler-Lagrange. Its dL/dphi then
    # acts as a spurious torque on phi. W = S^T A S is right (same energy on the constraint
    # manifold) but the accelerations differ from the full-coordinate DAE -- except for
    # mu = 1/2, where c(phi) = 1 and the substitution is harmless.
    rng = np.random.default_rng(4)
    for robot in (ROBOTS[0], ROBOTS[2]):
        full = FullCoordinates(robot)
        state = (0.3, 0.2, rng.uniform(-3, 3), 0.2, 1.0, 0.5)
        printed = printed_lagrangian_accelerations(robot, state, (0.3, -0.1))
        assert np.abs(printed - full.accelerations(state, (0.3, -0.1))).max() > 0.1
    half = RobotParams(link_length=1.0, mu=0.5)
    state = (0.3, 0.2, 1.0, 0.2, 1.0, 0.5)
    # the finite differences of both: measured 1.8e-10 relative here; bound 1e-9 (5.7x)
    assert printed_lagrangian_accelerations(half, state, (0.3, -0.1)) == pytest.approx(
        FullCoordinates(half).accelerations(state, (0.3, -0.1)), rel=1e-9)


def test_model_md_quotes_the_printed_dynamics_computed_here() -> None:
    # docs/model.md, departure #4-5, quotes omega_dot at one state (mu = 0, a = 0.2 m,
    # phi = 0.2 rad, v = 1 m/s, omega = 0.5 rad/s, T = (0.3, -0.1) N m) for the printed
    # Lagrangian with U derived from it, for the printed u41, for the DAE and for ours.
    robot, state, torques = ROBOTS[0], (0.3, 0.2, 1.0, 0.2, 1.0, 0.5), (0.3, -0.1)
    derived = printed_lagrangian_accelerations(robot, state, torques)[1]
    printed = printed_lagrangian_accelerations(robot, state, torques, u41="printed")[1]
    dae = FullCoordinates(robot).accelerations(state, torques)[1]
    ours = SlipFreeModel(robot).accelerations(*state[3:], *torques)[1]
    assert ours == pytest.approx(dae, rel=2e-8)
    # the printed u41 is -2 times the one derived from the printed L (#5)
    u_derived = -(printed_lagrangian_mass(robot, 0.2 + 1e-6)
                  - printed_lagrangian_mass(robot, 0.2 - 1e-6))[0, 0] / 2e-6 * 0.5
    assert printed_u41(robot, 0.2, 1.0) == pytest.approx(-2 * u_derived, rel=1e-8)
    row = next(line for line in (ROOT / "docs" / "model.md").read_text().splitlines()
               if line.startswith("| 4 |"))
    for value in (f"{derived:.1f}", f"{printed:.1f}", f"{dae:.2f}"):
        assert f"= {value} rad/s²" in row or f" {value} " in row, (value, row)


def test_circle_steady_state_beyond_a_right_hitch_angle() -> None:
    # mu = 1/2 keeps Q on the tractor's circle for any a < 2R, even when phi = 2 beta passes
    # pi/2 (here a = 1.6 m on R = 1 m: beta = asin(a / 2R) = 0.927 rad, phi = 1.85 rad).
    phi, r0 = SlipFreeModel(RobotParams(link_length=1.6, mu=0.5)).circle_steady_state(1.0)
    assert r0 == pytest.approx(1.0, abs=1e-12)
    assert phi == pytest.approx(2 * math.asin(0.8), abs=1e-12)


@pytest.mark.parametrize("mu", [0.0, 0.5, -4.0, 0.8])
def test_the_hitch_rate_is_the_derivative_of_the_hitch_equation(mu: float) -> None:
    # hitch_rate is d(phi_dot)/d(phi) at fixed (v, omega), derived by hand; the reference is a
    # central difference of phi_dot = S(q)[3] . (v, omega) (Eq. 13) at h = 1e-5 rad, whose
    # truncation (h^2) and cancellation errors measured 1.2e-8 relative at worst over these
    # cases; bound 1e-7 (8.5x). A sign or a factor cos(beta) wrong moves it by 10 % or more.
    model = SlipFreeModel(RobotParams(mu=mu, link_length=0.4))
    v, omega, h = -1.7, 0.6, 1e-5

    def phi_dot(phi: float) -> float:
        return float(model.S(np.array([0.0, 0.0, 0.3, phi, 0.0, 0.0]))[3] @ [v, omega])

    for phi in (-0.3, 0.0, 0.2, 0.7 / max(1.0, abs(mu))):
        numeric = (phi_dot(phi + h) - phi_dot(phi - h)) / (2 * h)
        assert model.hitch_rate(phi, v) == pytest.approx(numeric, rel=1e-7), phi
    # the same on arrays
    phis = np.array([-0.3, 0.2])
    np.testing.assert_allclose(model.hitch_rate(phis, v, lib=np), [
        model.hitch_rate(float(p), v) for p in phis], rtol=1e-15)
