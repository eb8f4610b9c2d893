"""The paper's closed-loop claims on the slip-free analytic plant, reproduced as numbers
(with the paper's ideal torque sources where a claim rests on unbounded torque)."""

from __future__ import annotations

import importlib.util
import math
from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.core.curves import Circle
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import cross_track, deviation, path_metrics, speed_error
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.motor import Envelope
from ttwr_mj.core.paper_controller import PaperController, Preview, lqr_gain
from ttwr_mj.core.params import MotorParams, PaperGains, RobotParams
from ttwr_mj.core.profiles import RampCruise, RestToRest, SpeedProfile
from ttwr_mj.core.trajectory import FAILURES, Status
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_scenario


def ideal(name: str):
    """The paper's scenario with its unlimited torque sources."""
    return replace(preset(name), actuator="ideal")


def tractor_max(scenario, traj=None) -> float:
    traj = run_scenario(scenario) if traj is None else traj
    assert traj.status not in FAILURES, traj.message  # lost (static, d1) is a result
    return float(cross_track(scenario.path, traj.tractor_xy()).max())


def test_lqr_gain_solves_the_riccati_equation_of_the_double_integrator() -> None:
    # Closed form for A = [[0,1],[0,0]], B = [0,1]^T:
    # K = [sqrt(q_s/w), sqrt(q_v/w + 2 sqrt(q_s/w))]. Both to rounding: measured 1.3e-15
    # relative (K) and 1.2e-14 (the Riccati residual); bounds 1e-14 (7.5x, a few ulp of
    # another LAPACK) and 5e-14 (4.3x).
    p = PaperGains(q_s=4.0, q_v=9.0, w_c=0.5)
    k, ric = lqr_gain(p)
    ks = math.sqrt(p.q_s / p.w_c)
    assert k.ravel() == pytest.approx([ks, math.sqrt(p.q_v / p.w_c + 2 * ks)], rel=1e-14)
    a, b = np.array([[0, 1], [0, 0.0]]), np.array([[0], [1.0]])
    residual = -ric @ a - a.T @ ric + ric @ b @ b.T @ ric / p.w_c - np.diag([p.q_s, p.q_v])
    assert np.abs(residual).max() < 5e-14


def test_lqr_gain_is_python_controls_lqr() -> None:
    # the gain solves the Riccati equation by the two calls python-control's lqr makes without
    # slycot, so the two agree bit for bit (measured on 203 weightings, the presets' and random
    # ones); with slycot installed python-control takes another solver, and the closed-form
    # test above holds the gain to rounding instead
    control = pytest.importorskip("control")
    if importlib.util.find_spec("slycot") is not None:
        pytest.skip("python-control solves the Riccati equation with slycot here")
    rng = np.random.default_rng(3)
    for q_s, q_v, w_c in [(1.0, 1.0, 1.0), *rng.uniform(0.01, 100.0, (20, 3)).tolist()]:
        k, ric = lqr_gain(PaperGains(q_s=q_s, q_v=q_v, w_c=w_c))
        k_ref, ric_ref, _ = control.lqr(np.array([[0.0, 1.0], [0.0, 0.0]]),
                                        np.array([[0.0], [1.0]]), np.diag([q_s, q_v]),
                                        np.array([[w_c]]))
        assert np.array_equal(k, k_ref) and np.array_equal(ric, ric_ref)


def test_cycloid_dynamic_target_keeps_the_tractor_on_the_path() -> None:
    # Fig. 3-4 on the slip-free plant. Measured tractor errors: 2.30e-5 m undisturbed,
    # 2.09e-3 m under d1, 2.30e-5 m under d2; bounds 1e-4 (4.3x), 8e-3 (3.8x), 1e-4 (4.3x).
    cycloid = ideal("cycloid")
    undisturbed = run_scenario(cycloid)
    assert tractor_max(cycloid, undisturbed) < 1e-4
    d1 = run_scenario(replace(cycloid, disturbance="d1"))
    dynamic_d1 = tractor_max(cycloid, d1)
    assert dynamic_d1 < 8e-3
    d2 = replace(cycloid, disturbance="d2")
    disturbed = run_scenario(d2)
    assert tractor_max(d2, disturbed) < 1e-4
    # d2 acted: it moves the arc length and the speed, not the path. Measured: the speed
    # error grows from 0.0122 to 0.0733 m/s (6x) and s(t) moves by up to 0.225 m.
    speed = cycloid.speed_target
    assert np.abs(speed_error(speed, disturbed)).max() > 3 * np.abs(
        speed_error(speed, undisturbed)).max()
    n = min(len(disturbed), len(undisturbed))
    assert np.abs(disturbed["s"][:n] - undisturbed["s"][:n]).max() > 0.1
    # ... while the static target under d1 leaves the path at least ten times further while
    # its odometry covers the path (measured 3.12 m, 1490 times the dynamic target's error;
    # far from its goal it then races on until the slip-free plant's hitch mode outruns the
    # integration step: a failure, whose samples before it are the run's)
    static = run_scenario(replace(cycloid, target="static", disturbance="d1"))
    covering = static["s"] <= cycloid.path.length
    static_d1 = float(cross_track(cycloid.path, static.tractor_xy()[covering]).max())
    assert static_d1 > 10 * dynamic_d1


def test_d1_makes_the_speed_error_grow_but_not_the_curvature_error() -> None:
    # Section 6.1: with d1 "both the yaw rate error and the tangential speed error become
    # arbitrarily large", while the ratio omega / v still follows k(s) (Eq. 31). Measured: a
    # speed error of 26.9 m/s (against 0.012 m/s undisturbed) and a curvature error of
    # 0.0071 1/m on a path whose |k| is 0.25-0.65 1/m; bounds > 10 m/s and < 0.025 1/m (3.5x).
    sc = replace(ideal("cycloid"), disturbance="d1")
    traj = run_scenario(sc)
    m = path_metrics(sc.path, traj, sc.speed_target)
    assert m["speed_error_max_mps"] > 10.0
    assert m["curvature_error_max_per_m"] < 0.025


@pytest.mark.parametrize(("mu", "radius"), [(0.0, 1.0), (0.5, math.sqrt(2.0))])
def test_circle_steady_trailer_radius_matches_fig_9(mu: float, radius: float) -> None:
    sc = replace(preset("circle"), robot=RobotParams(link_length=1.0, mu=mu))
    traj = run_scenario(sc)
    steady = path_metrics(sc.path, traj)["circle"]
    # The last lap's mean keeps what is left of the transient from phi(0) = 0 and the RK4
    # error: measured 3.2e-7 m and 3.2e-7 rad (mu = 0), 3.5e-10 m (mu = 1/2); bound 1e-6
    # (3.1x of the larger).
    assert steady["trailer_radius_m"] == pytest.approx(radius, abs=1e-6)
    phi_ss, r0 = SlipFreeModel(sc.robot).circle_steady_state(math.sqrt(2.0))
    assert steady["trailer_radius_m"] == pytest.approx(r0, abs=1e-6)
    assert steady["hitch_angle_rad"] == pytest.approx(phi_ss, abs=1e-6)


def test_run_ends_at_the_end_of_the_path_or_at_t_end() -> None:
    sc = preset("circle")
    traj = run_scenario(sc)
    assert traj["s"][-1] >= sc.path.length - 1e-9
    assert traj["t"][-1] < sc.duration
    short = run_scenario(replace(sc, t_end=3.0))
    assert short["t"][-1] == pytest.approx(3.0, abs=1e-9)
    assert short["s"][-1] < sc.path.length


def test_speed_scale_covers_the_same_path_faster() -> None:
    # (ideal torques: at twice the speed the cycloid's start asks 7.2 N m of a 2.55 N m drive)
    base, fast = ideal("cycloid"), replace(ideal("cycloid"), speed_scale=2.0)
    slow_traj, fast_traj = run_scenario(base), run_scenario(fast)
    # the LQR lags more at double speed: the top speed is 1.3 % short of twice (bound 2 %)
    assert fast_traj["v"].max() == pytest.approx(2 * slow_traj["v"].max(), rel=0.02)
    # the clocks sum 10^4 control periods: 1.1e-14 apart (bound 1e-12, the rounding of the sum)
    assert fast_traj["t"][-1] == pytest.approx(slow_traj["t"][-1] / 2, rel=1e-12)
    # The targets cover the same arc length; the LQR (gains fixed in time) lags a little more
    # at double speed, so the fast run ends a few centimetres shorter (measured 2.6 cm against
    # 0.6 cm at speed scale 1; bound 5 cm).
    assert fast.speed_target(fast.duration)[2] == pytest.approx(
        base.speed_target(base.duration)[2], rel=1e-12)
    assert base.path.length - fast_traj["s"][-1] < 0.05


def test_beta_reaching_pi_over_2_stops_the_run_with_a_flag_and_no_nans() -> None:
    # A circle too tight for the link (R = 0.4 m < a = 1 m): no steady hitch angle exists,
    # phi grows until beta = phi / 2 reaches pi/2.
    sc = replace(preset("circle"), path=Circle(radius=0.4, laps=2.0))
    traj = run_scenario(sc)
    assert traj.status == Status.JACKKNIFED
    assert "pi/2" in traj.message
    assert len(traj) > 10
    assert all(np.isfinite(traj[c]).all() for c in traj.columns)
    assert np.abs(traj["beta"]).max() > 1.4


def test_controller_on_arrays_equals_the_controller_on_floats() -> None:
    # The vectorised path (many cases at once) computes the same torques as the scalar one.
    sc = preset("polynomial")
    ctrl = PaperController(SlipFreeModel(sc.robot), sc.path, sc.speed_target, sc.gains)
    rng = np.random.default_rng(0)
    states = [(rng.uniform(0, 5), rng.uniform(0, 1), rng.uniform(-1, 1), rng.uniform(-0.5, 0.5))
              for _ in range(4)]
    scalar = []
    for s, v, om, phi in states:
        ctrl.reset()
        scalar.append([ctrl.torques(t, s + 0.1 * t, v, om, phi) for t in (0.0, 0.5, 1.0)])
    ctrl.reset()
    arr = np.array(states).T
    vector = [ctrl.torques(t, arr[0] + 0.1 * t, arr[1], arr[2], arr[3])
              for t in (0.0, 0.5, 1.0)]
    # measured: bit-identical (the smallest torque is 0.044 N m); the bound 1e-12 allows
    # np.interp a different rounding than the scalar table lookup
    for i in range(4):
        for j in range(3):
            assert scalar[i][j][0] == pytest.approx(vector[j][0][i], rel=1e-12)
            assert scalar[i][j][1] == pytest.approx(vector[j][1][i], rel=1e-12)


@pytest.mark.parametrize(("name", "bound"), [
    ("cycloid", 1e-4), ("polynomial", 7e-4), ("circle", 5e-6)])
def test_a_2_ms_control_period_changes_no_result(name: str, bound: float) -> None:
    # The default control period is two physics steps (docs/choices.md); against 1 ms the
    # torques are held twice as long. Measured largest deviations (tractor / trailer):
    # cycloid 1.9e-5 / 1.9e-5 m, polynomial 2.2e-4 / 2.1e-4 m, circle 1.0e-6 / 1.1e-6 m;
    # bounds 1e-4 (5.3x), 7e-4 (3.1x), 5e-6 (4.6x).
    sc = preset(name)
    assert sc.control_period == 2e-3
    fine = replace(sc, control_period=1e-3).with_settings("mujoco", control_substeps=1)
    dev = deviation(run_scenario(sc), run_scenario(fine))
    assert dev["tractor_max_m"] < bound
    assert dev["trailer_max_m"] < bound


# ------------------------------------------------------------------ the control law itself
class PaperLaw:
    """Eq. 17-28 and 37 written out from the paper, step by step, for one robot: the
    reference the controller is checked against (curvature from the exact curve, not the
    controller's table)."""

    def __init__(self, sc, disturbance: str, target: str) -> None:
        self.sc, self.disturbance, self.target = sc, disturbance, target
        self.model = SlipFreeModel(sc.robot)
        _, self.p = lqr_gain(sc.gains)
        self.e0 = None
        self.drift, self.d_s, self.t_prev = 0.0, 0.0, 0.0

    def __call__(self, ctrl: PaperController, t, s, v, omega, phi):
        g, path = self.sc.gains, self.sc.path
        vt, dvt, st = self.sc.speed_target(t)
        if self.e0 is not None:
            self.drift += self.d_s * (t - self.t_prev)  # d/dt s_c = v + d_s (Eq. 37)
        self.t_prev = t
        ds_err, dv_err = s - (st - self.drift), v - vt
        b1 = ctrl.preview.at(t)
        h1 = -(self.p[1, 0] * ds_err + self.p[1, 1] * dv_err + b1) / g.w_c  # Eq. 24
        d_v = 0.0
        if self.disturbance == "d1":
            self.d_s, d_v = 5.0 * ds_err, 10.5 * dv_err
        elif self.disturbance == "d2":
            self.d_s, d_v = 0.2 * math.sin(t), 0.4 * math.cos(t)
        accel = h1 + d_v
        if self.target == "dynamic":  # Eq. 17: omega~ = k(s) v
            k, dk = float(path.curvature(s)), float(path.curvature_rate(s))
            w_t, dw_t = k * v, dk * v * v + k * accel
        else:  # Eq. 35: omega~ = k(s~) v~
            k, dk = float(path.curvature(st)), float(path.curvature_rate(st))
            w_t, dw_t = k * vt, dk * vt * vt + k * dvt
        e = omega - w_t
        if self.e0 is None:
            self.e0 = e
        surface = self.surface(e, w_t)
        sign = math.copysign(1.0, surface) if surface != 0.0 else 0.0
        h2 = dw_t - g.lam * e - (g.gamma / g.zeta + g.epsilon * abs(e)) * sign  # Eq. 25-27
        return self.model.torques(phi, v, omega, accel, h2)

    def surface(self, e: float, w_t: float) -> float:
        """S(omega) / zeta of Eq. 26 with omega~(0) := omega(0): e - e(0)."""
        return e - self.e0


STATES = [(0.0, 0.3, 0.2, -0.4, 0.05), (0.1, 0.42, 0.35, -0.1, 0.08),
          (0.35, 0.47, 0.55, -0.7, 0.02), (0.8, 0.93, 0.6, -0.35, -0.03),
          (1.5, 1.44, 0.71, -0.2, 0.1)]


@pytest.mark.parametrize("target", ["dynamic", "static"])
@pytest.mark.parametrize("disturbance", ["none", "d1", "d2"])
def test_the_controller_computes_the_papers_law_step_by_step(target, disturbance) -> None:
    # A sequence of measured states through both the controller and PaperLaw: the torques
    # agree to the controller's curvature table (linear in steps of 1e-3 m, error
    # ds^2/8 |k''| ~ 1e-7 1/m), measured 7.5e-8 of the larger torque; bound 3e-7 (4x).
    sc = replace(preset("cycloid"), robot=RobotParams(link_length=0.4, mu=-2.0),
                 gains=PaperGains(gamma=0.3, epsilon=0.7, lam=25.0, zeta=1.7,
                                             q_s=2.0, q_v=30.0, w_c=0.6))
    ctrl = PaperController(SlipFreeModel(sc.robot), sc.path, sc.speed_target, sc.gains,
                      target=target, disturbance=disturbance, horizon=5.0)
    law = PaperLaw(sc, disturbance, target)
    for _ in range(2):  # reset forgets omega(0), e(0) and the odometry drift: twice the same
        ctrl.reset()
        law = PaperLaw(sc, disturbance, target)
        for state in STATES:
            got, want = ctrl.torques(*state), law(ctrl, *state)
            np.testing.assert_allclose(got, want, rtol=0, atol=3e-7 * max(map(abs, want)),
                                       err_msg=str(state))


def test_the_preview_is_the_backward_integral_of_eq_24() -> None:
    # b solves db/dt = -(A - B K)^T b - P eta with b(inf) = 0, eta = (0, -dv~/dt), i.e.
    # b(t) = int_t^inf exp(A_cl^T (tau - t)) P eta(tau) dtau: evaluated here by quadrature,
    # exp through the eigenvectors of A_cl^T. The table is the ODE solved at rtol 1e-10:
    # measured 4.6e-12 relative; bound 2e-11 (4.3x).
    from scipy.integrate import quad

    sc = preset("cycloid")
    ctrl = PaperController(SlipFreeModel(sc.robot), sc.path, sc.speed_target, sc.gains,
                      horizon=20.0)
    a_cl = np.array([[0.0, 1.0], [0.0, 0.0]]) - np.array([[0.0], [1.0]]) @ ctrl.gain
    rates, vectors = np.linalg.eig(a_cl.T)
    row = np.linalg.inv(vectors)

    def b1(t: float) -> float:
        def integrand(tau: float) -> float:
            eta = np.array([0.0, -sc.speed_target(tau)[1]])
            grow = (vectors[1] * np.exp(rates * (tau - t))) @ row
            return float((grow @ ctrl.riccati @ eta).real)

        return quad(integrand, t, t + 60.0, limit=400, epsabs=1e-14, epsrel=1e-13)[0]

    for t in (0.0, 0.7, 2.5, 6.0, 13.3):
        assert ctrl.preview.at(t) == pytest.approx(b1(t), rel=2e-11), t
    # beyond the tabulated horizon the preview is 0; between samples it is linear
    assert ctrl.preview.at(25.0) == 0.0
    dt = ctrl.preview.dt
    b3, b4 = ctrl.preview.at(3 * dt), ctrl.preview.at(4 * dt)
    assert ctrl.preview.at(3.25 * dt) == pytest.approx(b3 + 0.25 * (b4 - b3), rel=1e-12)


def test_an_unknown_disturbance_or_target_is_refused_naming_the_choices() -> None:
    sc = preset("cycloid")
    args = (SlipFreeModel(sc.robot), sc.path, sc.speed_target, sc.gains)
    with pytest.raises(ParameterError, match=r"^disturbance = 'd3' is not one of none, d1, d2$"):
        PaperController(*args, disturbance="d3")
    with pytest.raises(ParameterError, match=r"^target = 'fixed' is not one of dynamic, static$"):
        PaperController(*args, target="fixed")


class HeldLaw(PaperLaw):
    """PaperLaw under the anti-windup of docs/choices.md (Motors): the reference (s~, v~, b)
    runs on a clock that stops while the speed channel could not deliver the forward torque
    asked at the last call, and the surface's integral of omega~' (Eq. 26) is held while the
    steering channel was clipped at the last call; saturation is judged on the drives'
    envelope at the slip-free wheel spins (v +- omega d/2) / r (Eq. 5-6). ``hold=False``
    keeps the clock's stop but integrates omega~' throughout (to show the hold acting)."""

    def __init__(self, sc, motor: MotorParams, hold: bool = True) -> None:
        super().__init__(sc, "none", "dynamic")
        self.envelope, self.hold = Envelope(motor), hold
        self.paused, self.t_last = 0.0, None
        self.clock_stopped = self.steering_clipped = False
        self.held, self.w_last = 0.0, None

    def surface(self, e: float, w_t: float) -> float:
        if self.hold and self.steering_clipped:
            self.held += w_t - self.w_last  # the part of omega~ - omega~(0) not integrated
        self.w_last = w_t
        return e - self.e0 + self.held

    def __call__(self, ctrl: PaperController, t, s, v, omega, phi):
        if self.clock_stopped:
            self.paused += t - self.t_last
        self.t_last = t
        right, left = super().__call__(ctrl, t - self.paused, s, v, omega, phi)
        r, half = self.sc.robot.wheel_radius, 0.5 * self.sc.robot.track * omega
        out_r = self.envelope.apply(right, (v + half) / r)
        out_l = self.envelope.apply(left, (v - half) / r)
        self.clock_stopped = (right + left) - (out_r + out_l) > 1e-6
        self.steering_clipped = abs((right - left) - (out_r - out_l)) > 1e-6
        return right, left


def test_the_anti_windup_runs_the_papers_law_on_a_held_clock_and_a_held_surface() -> None:
    # Drives of 0.75 N m clip the steering at every call and stop the clock after calls 3
    # and 5; the fourth state's yaw rate puts e - e(0) at +0.07 rad/s, inside the held
    # integral (-0.11 rad/s there), so the hold turns the sign of the sliding surface and
    # the torques move by 0.022 N m. The controller is HeldLaw to the curvature table, as
    # in the unsaturated law above (bound 3e-7 of the larger torque).
    weak = MotorParams(current_limit=1.0)
    sc = replace(preset("cycloid"), robot=RobotParams(link_length=0.4, mu=-2.0), motor=weak)
    sc = replace(sc, gains=replace(sc.gains, anti_windup=True))
    ctrl = PaperController(SlipFreeModel(sc.robot), sc.path, sc.speed_target, sc.gains,
                      horizon=5.0, motor=weak)
    law, unheld = HeldLaw(sc, weak), HeldLaw(sc, weak, hold=False)
    states = [*STATES[:3], (0.8, 0.93, 0.6, -0.443, -0.03), STATES[4]]
    moved = []
    for state in states:
        got, want, without = ctrl.torques(*state), law(ctrl, *state), unheld(ctrl, *state)
        np.testing.assert_allclose(got, want, rtol=0, atol=3e-7 * max(map(abs, want)),
                                   err_msg=str(state))
        moved.append(abs(want[0] - without[0]) > 0.01)
    assert law.paused > 0.0  # the clock stood still
    assert moved == [False, False, False, True, False]  # the hold decided the fourth call


@pytest.mark.parametrize("disturbance", ["none", "d1", "d2"])
def test_the_controller_on_arrays_computes_the_papers_law_for_each_case(disturbance) -> None:
    # Three cases at once (the batched sweeps): each is PaperLaw on its own state sequence,
    # to the table's interpolation (measured 2.1e-8 of the larger torque; bound 1e-7, 4.8x).
    sc = replace(preset("cycloid"), robot=RobotParams(link_length=0.4, mu=-2.0))
    ctrl = PaperController(SlipFreeModel(sc.robot), sc.path, sc.speed_target, sc.gains,
                      disturbance=disturbance, horizon=5.0)
    offsets = np.array([0.0, 0.03, -0.05])
    laws = [PaperLaw(sc, disturbance, "dynamic") for _ in offsets]
    for t, s, v, omega, phi in STATES:
        right, left = ctrl.torques(t, s + offsets, v + offsets, omega - offsets, phi + offsets)
        for i, law in enumerate(laws):
            want = law(ctrl, t, s + offsets[i], v + offsets[i], omega - offsets[i],
                       phi + offsets[i])
            np.testing.assert_allclose([right[i], left[i]], want, rtol=0,
                                       atol=1e-7 * max(map(abs, want)), err_msg=str(t))


def test_the_preview_table_covers_the_horizon_and_is_zero_beyond() -> None:
    # b(t) is tabulated on t = i dt up to the horizon (one sample past it) and read as 0 from
    # the last sample on; a short horizon keeps b well away from 0 at its end.
    sc = preset("cycloid")
    model = SlipFreeModel(sc.robot)
    short = PaperController(model, sc.path, sc.speed_target, sc.gains, horizon=2.0).preview
    dt, size = short.dt, short.size
    assert size == round(2.0 / dt) + 2
    assert abs(short.at(2.0)) > 1e-3
    before_last, last = short.at((size - 2) * dt), short.at((size - 1) * dt)
    assert short.at((size - 2 + 0.5) * dt) == pytest.approx(  # between the last two samples
        0.5 * (before_last + last), rel=1e-12)
    assert short.at((size - 1 + 0.5) * dt) == 0.0
    assert short.at(2.0 + 1.5 * dt) == 0.0
    # the default horizon is 30 s
    ctrl = PaperController(model, sc.path, sc.speed_target, sc.gains)
    assert ctrl.preview.at(29.9) != 0.0 and ctrl.preview.at(30.0 + 1.5 * dt) == 0.0
    assert (ctrl.path, ctrl.speed, ctrl.params) == (sc.path, sc.speed_target, sc.gains)
    # one robot: the torques are plain floats (the per-step path of a simulation)
    torques = ctrl.torques(0.5, 0.1, 0.2, -0.1, 0.05)
    assert all(type(torque) is float for torque in torques)


def test_the_preview_tabulated_in_small_blocks_is_the_one_tabulated_at_once(monkeypatch) -> None:
    # The table grows in blocks as a run reads it; read out of order in blocks of 7 points it
    # must hold exactly the values of one block covering the whole horizon (the same dense
    # output evaluated at the same times: bit-identical).
    sc = preset("cycloid")
    model = SlipFreeModel(sc.robot)
    whole = PaperController(model, sc.path, sc.speed_target, sc.gains, horizon=2.0).preview
    whole.at(0.0)  # the whole table, in one block (BLOCK is read when the table grows)
    monkeypatch.setattr(type(whole), "BLOCK", 7)
    small = PaperController(model, sc.path, sc.speed_target, sc.gains, horizon=2.0).preview
    times = [0.0, 0.0125, 0.0071, 0.0139, 0.3005, 0.7, 1.5, 0.2, 1.9995, 2.0]
    for t in times:
        assert small.at(t) == whole.at(t), t


@pytest.mark.parametrize("profile", [RampCruise(speed=0.4), RampCruise(speed=0.5, scale=2.0),
                                     RestToRest(length=7.4, alpha=0.5)])
def test_the_preview_starts_where_its_forcing_is_resolvable_whatever_the_horizon(
        profile: SpeedProfile) -> None:
    """An own circle (ramp to 0.4 m/s, t_end 80 s) started the backward solve where the
    forcing was about 1e-175: scipy warned of an invalid division, and at a horizon of 200 s
    its steps grew past the ramp (b of 1e-9 where it is -0.15). Now b does not depend on the
    horizon, and is zero to its tolerance once the ramp is over (warnings are errors here)."""
    gain, riccati = lqr_gain(PaperGains())
    times = (0.5, 1.0, 3.0, 10.0, 20.0)
    short = Preview.solve(profile, gain, riccati, 20.0)
    for horizon in (80.0, 200.0, 1000.0):
        long = Preview.solve(profile, gain, riccati, horizon)
        assert [long.at(t) for t in times] == pytest.approx([short.at(t) for t in times],
                                                            rel=1e-9, abs=1e-12)
        assert abs(long.at(long.start - 1.0)) < 1e-10 and long.at(long.start + 1.0) == 0.0
    assert abs(profile(short.start)[1]) < 1e-16  # the forcing left out


def test_the_documented_old_names_still_import_with_a_deprecation_warning() -> None:
    """``docs/controllers.md`` and ``docs/adding-a-path.md`` named the paper's controller and
    the speed profiles at their old homes (before issue 25): they still import, warning."""
    import ttwr_mj.core.controller as old
    import ttwr_mj.core.target as old_profiles
    from ttwr_mj.core import profiles

    with pytest.warns(DeprecationWarning, match="paper_controller.PaperController"):
        assert old.Controller is PaperController
    with pytest.warns(DeprecationWarning, match="params.PaperGains"):
        assert old.ControllerParams is PaperGains
    with pytest.warns(DeprecationWarning, match="core.profiles.RestToRest"):
        assert old_profiles.RestToRest is profiles.RestToRest
    with pytest.raises(AttributeError, match="paper_controller"):
        _ = old.Preview
