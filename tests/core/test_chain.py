"""The slip-free model of a chain of trailers checked against an independent derivation.

The reference is the textbook one: full coordinates (the tractor's pose, every hitch angle
and every wheel's spin), the unconstrained kinetic energy of every body and wheel, the
3 + 3N non-holonomic constraints (no lateral slip of each axle, rolling of each wheel), and
Lagrange's equations with multipliers, solved as a KKT system at random states. Nothing in
it shares code or formulas with ``ttwr_mj.core.chain``: its Jacobians are complex-step
derivatives of the geometry, its velocities the null space of its own constraints.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.chain import ChainModel, circle_radii
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.model import SingularityError, SlipFreeModel
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.topology import Topology, Trailer, Wheel
from ttwr_mj.plants.analytic import rk4_step

BASE = RobotParams().topology
WHEELS = (BASE.tractor.wheel,
          Wheel(mass=1.3, radius=0.08, spin_inertia=0.004, yaw_inertia=0.003),
          Wheel(mass=2.5, radius=0.12, spin_inertia=0.02, yaw_inertia=0.006))
#: Trailers of every kind of gear (mu = 0, 1/2, < 0, > 1/2), mass, wheel and track.
TRAILERS = (
    Trailer(link_length=0.5, mu=0.0, mass=6.0, yaw_inertia=0.02, wheel=WHEELS[0], track=0.2),
    Trailer(link_length=0.8, mu=0.5, mass=4.0, yaw_inertia=0.05, wheel=WHEELS[1], track=0.3),
    Trailer(link_length=0.4, mu=-2.0, mass=9.0, yaw_inertia=0.03, wheel=WHEELS[2], track=0.25),
    Trailer(link_length=0.7, mu=0.8, mass=3.0, yaw_inertia=0.01, wheel=WHEELS[1], track=0.35),
)


def chain(n: int) -> Topology:
    """A tractor of other wheels and track than Table 2's and the first n of TRAILERS."""
    return Topology(tractor=replace(BASE.tractor, mass=7.0, wheel=WHEELS[2], track=0.28),
                    trailers=TRAILERS[:n])


class FullCoordinates:
    """q = (x, y, theta, phi_0 .. phi_{N-1}, spin of each wheel: tractor right, left, then each
    trailer's); Lagrange's equations with multipliers for every constraint."""

    def __init__(self, top: Topology) -> None:
        self.top, self.n = top, len(top.trailers)
        self.bodies = (top.tractor, *top.trailers)
        self.size = 3 + self.n + 2 * (self.n + 1)

    def yaw_rows(self) -> list[np.ndarray]:
        """d(yaw of body b)/dq: theta_b = theta - phi_0 - ... - phi_{b-1}."""
        rows = []
        for b in range(self.n + 1):
            row = np.zeros(self.size)
            row[2] = 1.0
            row[3:3 + b] = -1.0
            rows.append(row)
        return rows

    def points(self, q: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(axle midpoint, right wheel, left wheel) of every body, from Eq. 7 link by link
        (works on complex q, for complex-step derivatives)."""
        x, y, th = q[0], q[1], q[2]
        out = []
        mid = np.array([x, y])
        for b, body in enumerate(self.bodies):
            if b:
                phi, trailer = q[2 + b], body
                th = th - phi
                psi = th + trailer.mu * phi
                mid = mid - trailer.link_length * np.array([np.cos(psi), np.sin(psi)])
            normal = np.array([-np.sin(th), np.cos(th)])
            half = body.track / 2.0
            out.append((mid, mid - half * normal, mid + half * normal))
        return out

    def jacobians(self, q: np.ndarray) -> list[tuple[np.ndarray, ...]]:
        """Complex-step d(point)/dq of every point of :meth:`points` (exact to rounding)."""
        step = 1e-30
        cols = []
        for j in range(self.size):
            dq = q.astype(complex)
            dq[j] += 1j * step
            cols.append([[p.imag / step for p in pts] for pts in self.points(dq)])
        return [tuple(np.stack([cols[j][b][i] for j in range(self.size)], axis=1)
                      for i in range(3)) for b in range(self.n + 1)]

    def mass(self, q: np.ndarray) -> np.ndarray:
        m = np.zeros((self.size, self.size))
        for b, (body, jac, yaw) in enumerate(zip(self.bodies, self.jacobians(q),
                                                 self.yaw_rows(), strict=True)):
            w = body.wheel
            m += body.mass * jac[0].T @ jac[0] + w.mass * (jac[1].T @ jac[1] + jac[2].T @ jac[2])
            m += (body.yaw_inertia + 2.0 * w.yaw_inertia) * np.outer(yaw, yaw)
            for side in range(2):
                k = 3 + self.n + 2 * b + side
                m[k, k] += w.spin_inertia
        return m

    def constraints(self, q: np.ndarray) -> np.ndarray:
        """3 rows per axle: no lateral slip of its midpoint, rolling of its right and left
        wheel (the wheel centre's speed along the heading is r times its spin rate)."""
        rows = []
        th = q[2]
        for b, (body, jac) in enumerate(zip(self.bodies, self.jacobians(q), strict=True)):
            if b:
                th = th - q[2 + b]
            e, n = np.array([math.cos(th), math.sin(th)]), np.array([-math.sin(th),
                                                                     math.cos(th)])
            rows.append(n @ jac[0])
            for side in range(2):
                row = e @ jac[1 + side]
                row[3 + self.n + 2 * b + side] -= body.wheel.radius
                rows.append(row)
        return np.array(rows)

    def velocity(self, q: np.ndarray, v: float, omega: float) -> np.ndarray:
        """The q_dot with the tractor's (v, omega) that satisfies every constraint (the null
        space of F with x_dot, y_dot, theta_dot given)."""
        f = self.constraints(q)
        known = np.array([v * math.cos(q[2]), v * math.sin(q[2]), omega])
        rest, *_ = np.linalg.lstsq(f[:, 3:], -f[:, :3] @ known, rcond=None)
        qd = np.concatenate([known, rest])
        assert np.abs(f @ qd).max() < 1e-12 * max(1.0, np.abs(qd).max())
        return qd

    def accelerations(self, q: np.ndarray, v: float, omega: float,
                      torques: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
        """(v_dot, omega_dot) and q_dot. M q_dd + M_dot q_d - dT/dq = E T + F^T lambda,
        F q_dd + F_dot q_d = 0; M_dot, F_dot and dT/dq by central differences (h = 1e-5)."""
        qd = self.velocity(q, v, omega)
        h = 1e-5
        m_dot = (self.mass(q + h * qd) - self.mass(q - h * qd)) / (2 * h)
        f_dot = (self.constraints(q + h * qd) - self.constraints(q - h * qd)) / (2 * h)
        grad = np.zeros(self.size)
        for j in range(self.size):
            dq = np.zeros(self.size)
            dq[j] = h
            grad[j] = 0.5 * qd @ (self.mass(q + dq) - self.mass(q - dq)) @ qd / (2 * h)
        gen = np.zeros(self.size)
        gen[3 + self.n], gen[4 + self.n] = torques  # the tractor's wheels
        f, m = self.constraints(q), self.mass(q)
        rows = f.shape[0]
        kkt = np.block([[m, -f.T], [f, np.zeros((rows, rows))]])
        sol = np.linalg.solve(kkt, np.concatenate([gen - m_dot @ qd + grad, -f_dot @ qd]))
        qdd, th = sol[:self.size], q[2]
        return np.array([qdd[0] * math.cos(th) + qdd[1] * math.sin(th), qdd[2]]), qd


def random_state(rng: np.random.Generator, n: int) -> tuple:
    """(x, y, theta, phis, v, omega) with every |beta_k| well inside pi/2."""
    return (rng.uniform(-2, 2), rng.uniform(-2, 2), rng.uniform(-math.pi, math.pi),
            list(rng.uniform(-0.35, 0.35, n)), rng.uniform(-1.5, 1.5), rng.uniform(-2, 2))


@pytest.mark.parametrize("n", [2, 3, 4])
def test_chain_dynamics_equal_the_full_coordinate_lagrange_dae(n: int) -> None:
    # The DAE's central differences (h = 1e-5) err by ~h^2 |third derivatives| + eps / h of
    # its terms, as in the one-trailer test (tests/core/test_model.py, measured 4.2e-9 there):
    # measured here 2.0e-9 relative to max(|ref|, 1) at worst over N = 2, 3, 4; bound 2e-8
    # (10x). The hitch rates and wheel spins are the null space of the DAE's own constraints
    # (lstsq, exact to rounding): measured 9.1e-14 rad/s and 7.4e-15 m/s; bound 1e-12.
    top = chain(n)
    model, full = ChainModel(top), FullCoordinates(top)
    rng = np.random.default_rng(10 + n)
    worst = 0.0
    for _ in range(4):
        x, y, th, phis, v, om = random_state(rng, n)
        torques = (rng.uniform(-2, 2), rng.uniform(-2, 2))
        q = np.array([x, y, th, *phis, *rng.uniform(-3, 3, 2 * n + 2)])
        ref, qd = full.accelerations(q, v, om, torques)
        dv, dom, rates = model.accelerations(phis, v, om, *torques)
        np.testing.assert_allclose(rates, qd[3:3 + n], rtol=1e-12, atol=1e-12)
        err = np.abs(np.array([dv, dom]) - ref) / np.maximum(np.abs(ref), 1.0)
        worst = max(worst, err.max())
        # the wheels' spin rates of the DAE are the rolling speeds of the model's bodies
        speeds, _ = model.velocities(phis, v, om)
        for k, (u, w) in enumerate(speeds):
            body = top.trailers[k]
            spin = qd[5 + n + 2 * k: 7 + n + 2 * k]
            half = body.track / 2
            np.testing.assert_allclose(spin * body.wheel.radius, [u + half * w, u - half * w],
                                       rtol=1e-12, atol=1e-12)
    assert worst < 2e-8


@pytest.mark.parametrize("n", [1, 3])
def test_chain_kinetic_energy_is_that_of_every_body_in_full_coordinates(n: int) -> None:
    # Both are exact to rounding (complex-step Jacobians): measured 4.1e-15 relative; bound
    # 1e-13. The axle midpoints of the geometry are the poses: measured bit for bit.
    top = chain(n)
    model, full = ChainModel(top), FullCoordinates(top)
    rng = np.random.default_rng(20)
    for _ in range(4):
        x, y, th, phis, v, om = random_state(rng, n)
        q = np.array([x, y, th, *phis, *np.zeros(2 * n + 2)])
        qd = full.velocity(q, v, om)
        assert model.kinetic_energy(phis, v, om) == pytest.approx(
            0.5 * qd @ full.mass(q) @ qd, rel=1e-13)
        poses = model.poses(x, y, th, phis)
        for (mid, _, _), pose in zip(full.points(q)[1:], poses, strict=True):
            np.testing.assert_allclose(mid, pose[:2], rtol=0, atol=1e-15)


ROBOTS = [
    RobotParams(link_length=0.2, mu=0.0),
    RobotParams(link_length=1.0, mu=0.5),
    RobotParams(link_length=0.4, mu=-4.0),
    RobotParams(link_length=0.7, mu=0.8, wheel_mass=1.3, trailer_mass=9.0, track=0.35),
]


@pytest.mark.parametrize("robot", ROBOTS, ids=lambda r: f"a={r.link_length},mu={r.mu}")
def test_one_trailer_chain_is_the_slip_free_model_to_rounding(robot: RobotParams) -> None:
    # The chain's sums over the bodies are SlipFreeModel's terms in another order: the poses,
    # speeds, hitch rates, mass matrix and energy are the same operations (measured: bit for
    # bit), the velocity terms C (and so the accelerations and torques) are rounded
    # differently, and the 2 x 2 solve amplifies that by its condition: measured 8.6e-16
    # relative to max(|value|, 1) at worst (mu = 0.8); bound 16 ulp (3.6e-15, 4x).
    one, ours = SlipFreeModel(robot), ChainModel(robot.topology)
    rng = np.random.default_rng(30)
    worst = 0.0
    for _ in range(50):
        x, y, th, phis, v, om = random_state(rng, 1)
        phi = phis[0]
        tr, tl, h1, h2 = rng.uniform(-2, 2, 4)
        assert ours.poses(x, y, th, phis) == [one.trailer_pose(x, y, th, phi)]
        ((v0, om0),), (rate,) = ours.velocities(phis, v, om)
        m11, m12, m22, c1, c2, rates = ours.terms(phis, v, om)
        assert (m11, m12, m22, rates[0]) == tuple(one.terms(phi, v, om)[i] for i in (0, 1, 2, 5))
        assert ours.kinetic_energy(phis, v, om) == one.kinetic_energy(phi, v, om)
        assert (v0, om0, rate) == (*one.trailer_velocity(phi, v, om)[:2], rates[0])
        pairs = [(c1, one.terms(phi, v, om)[3]), (c2, one.terms(phi, v, om)[4]),
                 (rate, one.trailer_velocity(phi, v, om)[2]),
                 *zip(ours.accelerations(phis, v, om, tr, tl)[:2],
                      one.accelerations(phi, v, om, tr, tl)[:2], strict=True),
                 *zip(ours.torques(phis, v, om, h1, h2), one.torques(phi, v, om, h1, h2),
                      strict=True)]
        for got, want in pairs:
            worst = max(worst, abs(got - want) / max(abs(want), 1.0))
    assert worst <= 16 * np.finfo(float).eps


def test_torque_map_inverts_the_chain_dynamics() -> None:
    # Exact algebra both ways: measured 5.7e-15; bound 1e-13.
    model = ChainModel(chain(4))
    rng = np.random.default_rng(40)
    for _ in range(5):
        _, _, _, phis, v, om = random_state(rng, 4)
        h1, h2 = rng.uniform(-2, 2, 2)
        dv, dom, _ = model.accelerations(phis, v, om, *model.torques(phis, v, om, h1, h2))
        assert (dv, dom) == pytest.approx((h1, h2), rel=1e-13, abs=1e-13)


@pytest.mark.parametrize("n", [2, 4])
def test_chain_power_of_the_wheel_torques_is_the_rate_of_kinetic_energy(n: int) -> None:
    # Pointwise: dK/dt along the dynamics equals T_r theta_r' + T_l theta_l' = T . B^T V. The
    # reference dK/dt is the directional derivative of K along the state's derivative, by the
    # fourth-order central difference at h = 3e-4 (error ~h^4 K^(5) + eps K / h: it falls as
    # h^4 from h = 1e-2 to 1e-3, and eps K / h ~ 3e-11 W): measured 7.6e-11 W; bound 5e-10 W (6.6x).
    model = ChainModel(chain(n))
    r, half = model.r, model.d / 2
    rng = np.random.default_rng(50 + n)
    h = 3e-4
    worst = 0.0
    for _ in range(5):
        x, y, th, phis, v, om = random_state(rng, n)
        tr, tl = rng.uniform(-2, 2, 2)
        state = [x, y, th, *phis, v, om]
        rate = model.derivative(state, tr, tl)

        def energy(e: float, state=state, rate=rate) -> float:
            s = [a + e * h * b for a, b in zip(state, rate, strict=True)]
            return model.kinetic_energy(s[3:3 + n], s[-2], s[-1])

        k_dot = (8 * (energy(1.0) - energy(-1.0)) - (energy(2.0) - energy(-2.0))) / (12 * h)
        power = (tr * (v + half * om) + tl * (v - half * om)) / r
        worst = max(worst, abs(k_dot - power))
        assert abs(power) > 0.1
    assert worst < 5e-10


def run(model: ChainModel, state: list[float], torques, t_end: float, dt: float
        ) -> list[list[float]]:
    """RK4 (the analytic plant's step) of the chain's state at time step dt under
    torques(t, state), every state kept."""
    out = [state]
    for i in range(round(t_end / dt)):
        tr, tl = torques(i * dt, state)
        state = rk4_step(lambda s, tr=tr, tl=tl: model.derivative(s, tr, tl), state, dt)
        out.append(state)
    return out


def test_chain_energy_balance_and_no_slip_along_an_integrated_run() -> None:
    # Three trailers, wheel torques that vary in time, 3 s at dt = 1 ms (RK4, the torques held
    # over each step as the plant holds them).
    # Energy: K(t_end) - K(0) equals the wheel work; the work's trapezoid errs O(dt^2 P''),
    # measured 3.0e-9 J on 14.7 J; bound 3e-8 J (10x). With no torque K stays constant: RK4's
    # global error, measured 1.4e-13 J; bound 2e-12 J (14x).
    # No slip: each trailer's axle midpoint, rebuilt from the pose geometry at every step,
    # moves along its heading at u_k: the central difference of Q_k over +-dt errs by
    # dt^2 |Q_k'''| / 6, measured 1.2e-7 m/s across (lateral) and 1.3e-7 m/s along;
    # bound 1e-6 m/s (7.8x).
    top = chain(3)
    model = ChainModel(top)
    r, half, dt = model.r, model.d / 2, 1e-3

    def wave(t: float, state: list[float]) -> tuple[float, float]:
        return 0.3 + 0.05 * math.sin(2 * t), 0.3 + 0.05 * math.cos(3 * t)

    start = [0.0, 0.0, 0.3, 0.1, -0.05, 0.08, 0.8, 0.4]
    states = run(model, start, wave, 3.0, dt)
    work = 0.0
    for i in range(len(states) - 1):
        tr, tl = wave(i * dt, states[i])
        for s, w in ((states[i], 0.5), (states[i + 1], 0.5)):
            work += w * dt * (tr * (s[-2] + half * s[-1]) + tl * (s[-2] - half * s[-1])) / r
    k = [model.kinetic_energy(s[3:6], s[-2], s[-1]) for s in (states[0], states[-1])]
    assert abs(work) > 1.0  # the torques did work
    assert k[1] - k[0] == pytest.approx(work, abs=3e-8)
    coast = run(model, start, lambda t, s: (0.0, 0.0), 3.0, dt)
    lat = along = 0.0
    assert model.kinetic_energy(coast[-1][3:6], *coast[-1][-2:]) == pytest.approx(k[0],
                                                                                 abs=2e-12)
    assert max(abs(s[3 + j]) for s in states for j in range(3)) > 0.05  # the hitches moved
    for i in range(1, len(states) - 1, 50):
        before, now, after = (model.poses(s[0], s[1], s[2], s[3:6])
                              for s in states[i - 1:i + 2])
        speeds, _ = model.velocities(states[i][3:6], states[i][-2], states[i][-1])
        for k_, (b, p, a) in enumerate(zip(before, now, after, strict=True)):
            vel = (np.array(a[:2]) - np.array(b[:2])) / (2 * dt)
            th = p[2]
            lat = max(lat, abs(vel @ [-math.sin(th), math.cos(th)]))
            along = max(along, abs(vel @ [math.cos(th), math.sin(th)] - speeds[k_][0]))
    assert lat < 1e-6 and along < 1e-6


def test_bad_input_is_refused_naming_the_field() -> None:
    model = ChainModel(chain(2))
    with pytest.raises(ParameterError, match=r"ChainModel\.phis = \(0\.1,\) must hold one "
                                             r"hitch angle per trailer \(2\)"):
        model.terms([0.1], 0.0, 0.0)
    with pytest.raises(ParameterError, match=r"ChainModel\.state = .* must be \(x, y, theta, "
                                             r"2 hitch angles, v, omega\)"):
        model.derivative([0.0] * 6, 0.0, 0.0)
    with pytest.raises(ParameterError, match=r"ChainModel\.topology = .* is not a Topology"):
        ChainModel(RobotParams())
    # |beta_1| = |mu_1 phi_1| at pi/2: the second hitch is singular
    with pytest.raises(SingularityError, match="beta_1 reached the singularity"):
        model.derivative([0.0, 0.0, 0.0, 0.0, math.pi, 0.5, 0.0], 0.0, 0.0)


# -- steady circles (docs/model.md, section 10) ----------------------------------------------


def test_circle_radii_of_one_trailer_are_the_slip_free_models_and_the_circle_presets() -> None:
    # N = 1 is section 7: the same root, bit for bit; the circle preset (a = 1 m, mu = 1/2,
    # R = sqrt 2 m) puts the trailer on sqrt 2 = 1.414 m, the radius results/validate records
    # for the analytic run (the mean over its last lap, within the spread it records).
    import json
    from pathlib import Path

    from ttwr_mj.sim.config import preset

    for robot in ROBOTS:
        for radius in (1.0, 2.5):
            phis, radii = circle_radii(robot.topology, radius)
            assert (phis[0], radii[0]) == SlipFreeModel(robot).circle_steady_state(radius)
    circle = preset("circle")
    phis, radii = circle_radii(circle.robot.topology, circle.path.radius)
    assert radii[0] == pytest.approx(math.sqrt(2.0), abs=1e-15)
    summary = Path(__file__).resolve().parents[2] / "results" / "validate" / "summary.json"
    run = json.loads(summary.read_text())["circle"]["analytic"]["circle"]
    assert abs(run["trailer_radius_m"] - radii[0]) < run["trailer_radius_spread_m"]
    assert f"{radii[0]:.4g}" == "1.414"
    assert phis[0] == pytest.approx(run["hitch_angle_rad"], abs=1e-6)


def steady_chain(trailers: tuple[Trailer, ...]) -> Topology:
    return Topology(tractor=BASE.tractor, trailers=trailers)


@pytest.mark.parametrize("trailers", [TRAILERS[:2], TRAILERS[:4], TRAILERS[::-1]],
                         ids=["N=2", "N=4", "N=4 reversed"])
@pytest.mark.parametrize("radius", [1.2, 3.0])
def test_circle_radii_put_every_axle_on_its_circle(trailers, radius: float) -> None:
    # Geometry only: P at (R, 0) heading +y (a left turn about the origin) and the chain at
    # the returned hitch angles (Eq. 7, ChainModel.poses) put every Q_k at R_k from the
    # centre with its heading tangent there, as a rigid turn of the whole chain about the
    # centre needs. Rounding of the geometry: measured 3.1e-15 m; bound 1e-14 m (3x).
    top = steady_chain(trailers)
    phis, radii = circle_radii(top, radius)
    poses = ChainModel(top).poses(radius, 0.0, 0.5 * math.pi, phis)
    for (x, y, th), r_k in zip(poses, radii, strict=True):
        assert math.hypot(x, y) == pytest.approx(r_k, abs=1e-14)
        assert x * math.cos(th) + y * math.sin(th) == pytest.approx(0.0, abs=1e-14)
    # the recursion moves the radius at every hitch whose gear is not 1/2
    for k, trailer in enumerate(trailers):
        ahead = radius if k == 0 else radii[k - 1]
        assert (abs(radii[k] - ahead) < 1e-12) == (trailer.mu == 0.5)


def test_a_chain_at_mu_half_shares_the_tractors_circle() -> None:
    # Every mu_k = 1/2 and every a_k < 2R: each trailer on R (rounding, measured 2.2e-16 m;
    # bound 1e-13), at phi_k = 2 asin(a_k / 2R) (brentq's 1e-15: measured 2.0e-15 relative);
    # a link of 2R or more has no steady angle, and the error names its trailer.
    links = (0.3, 1.9, 1.2, 0.05, 1.99)
    top = steady_chain(tuple(replace(TRAILERS[1], link_length=a) for a in links))
    phis, radii = circle_radii(top, 1.0)
    np.testing.assert_allclose(radii, 1.0, rtol=0, atol=1e-13)
    np.testing.assert_allclose(phis, [2 * math.asin(a / 2) for a in links], rtol=1e-13)
    long = replace(top, trailers=(*top.trailers[:2], replace(TRAILERS[1], link_length=2.0)))
    with pytest.raises(ValueError, match=r"trailer 2: no steady hitch angle on a circle of "
                                         r"radius 0\.99+8 m for a = 2\.0 m, mu = 0\.5"):
        circle_radii(long, 1.0)
    # one gear off 1/2 moves that trailer and every one after it off the circle
    off = replace(top, trailers=(top.trailers[0], replace(top.trailers[2], mu=0.45),
                                 *top.trailers[2:4]))
    _, radii = circle_radii(off, 1.0)
    assert abs(radii[0] - 1.0) < 1e-13 and all(abs(r - 1.0) > 1e-3 for r in radii[1:])


@pytest.mark.parametrize("trailers", [(TRAILERS[0], TRAILERS[3]), TRAILERS[:3]],
                         ids=["N=2", "N=3"])
def test_the_chain_model_settles_on_the_recursions_circles(trailers) -> None:
    # The chain's dynamics with the torque map holding V' = 0 (continuous feedback inside the
    # RK4 stages): the tractor runs on the circle R = v / omega about the origin, the hitches
    # start straight and settle (the slowest hitch mode decays at ~2 /s at v = 3 m/s). After
    # 15 s at dt = 10 ms each Q_k's distance from the centre is the recursion's R_k to RK4's
    # error: measured 6.8e-11 m at worst (N = 2 and 3), the tractor's own radius off by
    # 6.6e-11 m; both fall 16x at dt = 5 ms (the error is RK4's, h^4; the transient is gone
    # by 10 s). Bound 5e-10 m (7x).
    top = steady_chain(trailers)
    model, n = ChainModel(top), len(trailers)
    radius, speed, dt = 2.0, 3.0, 0.01
    _, radii = circle_radii(top, radius)

    def rhs(s: list[float]) -> list[float]:
        return model.derivative(s, *model.torques(s[3:3 + n], s[-2], s[-1], 0.0, 0.0))

    state = [radius, 0.0, 0.5 * math.pi, *[0.0] * n, speed, speed / radius]
    for _ in range(1500):
        state = rk4_step(rhs, state, dt)
    poses = model.poses(state[0], state[1], state[2], state[3:3 + n])
    assert math.hypot(state[0], state[1]) == pytest.approx(radius, abs=5e-10)
    got = [math.hypot(x, y) for x, y, _ in poses]
    np.testing.assert_allclose(got, radii, rtol=0, atol=5e-10)
    assert all(abs(r - radius) > 1e-2 for r in radii)  # every trailer off the tractor's circle


def test_hitch_rates_are_the_diagonal_of_the_lower_triangular_hitch_equations() -> None:
    # N = 1: SlipFreeModel.hitch_rate, the same operations (bit for bit). N = 4: central
    # differences (h = 1e-6) of the hitch rates at fixed V: d(phi_j')/d(phi_k) = 0 for j < k
    # exactly (a hitch does not see those behind it), and the diagonal is hitch_rates to the
    # differences' h^2 + eps / h: measured 9.5e-11 relative to max(|rate|, 1); bound 1e-9.
    for robot in ROBOTS:
        assert ChainModel(robot.topology).hitch_rates([0.2], -1.3, 0.4) == [
            SlipFreeModel(robot).hitch_rate(0.2, -1.3)]
    model = ChainModel(chain(4))
    rng = np.random.default_rng(60)
    h = 1e-6
    for _ in range(3):
        _, _, _, phis, v, om = random_state(rng, 4)
        rates = model.hitch_rates(phis, v, om)
        for k in range(4):
            up = model.velocities([p + h * (j == k) for j, p in enumerate(phis)], v, om)[1]
            down = model.velocities([p - h * (j == k) for j, p in enumerate(phis)], v, om)[1]
            column = [(a - b) / (2 * h) for a, b in zip(up, down, strict=True)]
            assert column[:k] == [0.0] * k
            assert column[k] == pytest.approx(rates[k], rel=1e-9, abs=1e-9)
