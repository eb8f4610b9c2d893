"""The MuJoCo model of a chain of trailers, built from a Topology: the one-trailer topology
is today's model bit for bit; a chain of 2 or 3 compiles with one gear per hitch, stands on
its wheels with the analytic static loads, keeps every gear while driving, and on a steady
circle puts each trailer on the radius of the no-slip kinematics of the chain.

The steady circles use a PI speed / yaw-rate drive of this file only (as test_plant.py's): a
ramp to 1 m/s in 2 s on a circle of radius 1.41 m, steady from t = 8 s.
"""

from __future__ import annotations

import math
import shutil
import xml.etree.ElementTree as ET
from dataclasses import dataclass, replace
from functools import cache

import mujoco
import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ttwr_mj.core.errors import ModelError, ParameterError
from ttwr_mj.core.params import Ground, GroundPatch, MotorParams, MujocoSettings, RobotParams
from ttwr_mj.core.topology import Topology, Trailer, axle_wheels, trailer_body
from ttwr_mj.plants.mujoco import mjcf, names
from ttwr_mj.plants.mujoco.chain import ChainReader
from ttwr_mj.plants.mujoco.contacts import FORCE_SENSOR
from ttwr_mj.plants.mujoco.index import ModelIndex

ROBOT = RobotParams()
RADIUS, SPEED, T_END, T_STEADY = 1.41, 1.0, 10.0, 8.0  # [m], [m/s], [s], [s]


def chain(*mus: float) -> Topology:
    """Today's robot with trailers of gears ``mus``, links 0.2, 0.25, 0.3 ... m and masses
    6, 5, 4 ... kg (each trailer differs, so that a mix-up of two would show)."""
    return replace(ROBOT.topology, trailers=tuple(
        Trailer(link_length=0.2 + 0.05 * k, mu=mu, mass=6.0 - k, yaw_inertia=0.02 - 0.002 * k,
                wheel=ROBOT.topology.tractor.wheel, track=ROBOT.track)
        for k, mu in enumerate(mus)))


def _arrays(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    out = {}
    for name in dir(model):
        value = getattr(model, name, None) if not name.startswith("_") else None
        if isinstance(value, np.ndarray):
            out[name] = value
    return out


# ------------------------------------------------------------------------------ N = 1
@pytest.mark.parametrize(("robot", "settings", "motor", "ground"), [
    (RobotParams(), MujocoSettings(), None, Ground()),
    (RobotParams(mu=0.6, link_length=0.35), MujocoSettings(wheel_shape="cylinder"),
     MotorParams(), Ground(0.3, (GroundPatch((1.0, 0.0), (1.0, 1.0), 0.1),))),
])
def test_the_one_trailer_topology_builds_todays_model_bit_for_bit(robot, settings, motor,
                                                                   ground):
    today = mjcf.build_model(robot, settings, motor=motor, ground=ground)
    model = mjcf.build_model(robot.topology, settings, motor=motor, ground=ground)
    ours, theirs = _arrays(model), _arrays(today)
    assert ours.keys() == theirs.keys()
    for name, value in theirs.items():
        assert value.tobytes() == ours[name].tobytes(), name
    runs = []
    for m in (today, model):
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, 0)
        d.ctrl[:] = (0.45, 0.35)
        mujoco.mj_step(m, d, 500)
        runs.append(d.qpos.tobytes())
    assert runs[0] == runs[1]


# ------------------------------------------------------------------------------ the chain
@pytest.mark.parametrize("mus", [(0.0, 0.3), (0.6, -0.5, 0.3)])
def test_a_chain_compiles_with_its_trailers_hitched_at_the_axle_ahead(mus):
    topology = chain(*mus)
    model = mjcf.build_model(topology, ground=Ground(1.0, (GroundPatch((1.0, 0.0),
                                                                      (1.0, 1.0), 0.3),)))
    index = ModelIndex(model)
    kinds = {"body": index.body, "joint": index.joint, "geom": index.geom,
             "equality": index.equality, "actuator": index.actuator}
    for kind, group in names.element_names(topology).items():
        for name in group:
            if kind in kinds:
                kinds[kind](name)  # raises for a missing one
    assert model.neq == len(mus) and model.nkey == 1
    # every wheel touches each ground geom through a pair of its own, and has its sensors
    assert model.npair == 2 * len(topology.wheels())
    for wheel in topology.wheels():
        index.sensor(FORCE_SENSOR.format(wheel))
    ahead = names.TRACTOR_BODY
    for k, trailer in enumerate(topology.trailers):
        own = names.trailer_names(k)
        link, body = index.body(own.link), index.body(own.body)
        assert model.body_parentid[link] == index.body(ahead)
        assert model.body_pos[link].tolist() == [0.0, 0.0, 0.0]  # at P or Q_{k-1}
        assert model.body_pos[body].tolist() == [-trailer.link_length, 0.0, 0.0]
        assert model.body_mass[body] == trailer.mass
        joint1, joint2, coef = mjcf.gear_coupling(trailer.mu, k)
        eq = index.equality(own.gear)
        assert (model.eq_obj1id[eq], model.eq_obj2id[eq]) == (index.joint(joint1),
                                                              index.joint(joint2))
        assert model.eq_data[eq, :5].tolist() == [0.0, coef, 0.0, 0.0, 0.0]
        ahead = own.body
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_step(model, data, 1000)  # a second at rest: no MuJoCo warning
    assert not data.warning.number.any()


@pytest.mark.parametrize("mus", [(0.0, 0.3), (0.6, -0.5, 0.3)])
def test_a_chain_at_rest_stands_on_the_analytic_static_loads(mus):
    topology = chain(*mus)
    model = mjcf.build_model(topology)
    data = mujoco.MjData(model)
    reader = ChainReader(model, topology)
    reader.reset(data)
    mujoco.mj_step(model, data, 100)  # the contacts settle in ~60 ms
    mujoco.mj_forward(model, data)
    g = -float(model.opt.gravity[2])
    expected = mjcf.static_loads(topology, gravity=g)
    assert sum(expected.values()) == pytest.approx(g * mujoco.mj_getTotalmass(model),
                                                   rel=1e-12)
    index, row = ModelIndex(model), reader.contacts(data)
    for wheel in topology.wheels():
        adr = index.sensor(FORCE_SENSOR.format(wheel))
        found, load = data.sensordata[adr:adr + 2]
        assert found == 1.0 and row[f"load_{wheel}"] == load  # the decoded column
        assert abs(row[f"lat_slip_{wheel}"]) < 1e-6 and row[f"friction_use_{wheel}"] < 1e-3
        if wheel.startswith("tractor"):
            # each tractor wheel gains the caster springs' deflection k |q| (measured 0.010 N
            # for one trailer, test_mjcf.py: below 0.1 N)
            assert 0.0 < load - expected[wheel] < 0.1, wheel
        else:  # determinate through the hitches' pitch and roll hinges; settling leaves
            # the soft contacts' residual motion, 1e-8 of the load for one trailer
            assert load == pytest.approx(expected[wheel], rel=1e-7), wheel


@pytest.mark.parametrize("mus", [(0.0, 0.5), (0.6, -0.5, 0.3), (0.8, 0.8, -4.0)])
def test_every_gear_equality_holds_while_driving(mus):
    topology = chain(*mus)
    model = mjcf.build_model(topology)
    data = mujoco.MjData(model)
    reader = ChainReader(model, topology)
    reader.reset(data, phi=(0.05,) * len(mus))
    worst = np.zeros(len(mus))
    for i in range(750):  # 1.5 s of an open-loop left turn (test_mjcf.py's for one trailer)
        data.ctrl[:] = (0.45, 0.35)
        mujoco.mj_step(model, data, 2)
        if i % 10 == 0:
            mujoco.mj_forward(model, data)
            worst = np.maximum(worst, reader.gear_residuals(data))
    assert not data.warning.number.any()
    pose = reader.pose(data)
    assert all(abs(pose[phi]) > 0.01 for phi, _ in map(topology.hitch, range(len(mus))))
    # |beta_k - mu_k phi_k| from the bodies' world poses [rad]: the soft equality's residual
    # (3.6e-6 rad for one trailer on the circle; the bound of the one-trailer test)
    assert (worst < 1e-4).all(), worst


def test_the_reader_places_the_chain_straight_and_names_a_bad_hitch():
    topology = chain(0.0, 0.5, 0.3)
    model = mjcf.build_model(topology)
    data = mujoco.MjData(model)
    reader = ChainReader(model, topology)
    reader.reset(data, 1.0, 2.0, 0.0)
    pose = reader.pose(data)
    assert tuple(pose) == (*topology.base_columns()[1:4], *topology.trailer_poses(),
                           *topology.hitches())
    behind = 1.0
    for k, trailer in enumerate(topology.trailers):
        behind -= trailer.link_length
        assert pose[f"x{k}"] == pytest.approx(behind, abs=1e-12)
        assert pose[f"y{k}"] == pytest.approx(2.0, abs=1e-12)
    with pytest.raises(ParameterError, match=r"phi\[1\] = 3.2 is out of range: "
                       r"\|beta_k\| = \|mu_k phi_k\| must be < pi/2"):
        reader.reset(data, phi=(0.0, 3.2, 0.0))
    with pytest.raises(ParameterError, match="has 2 angles, the chain 3 hitches"):
        reader.reset(data, phi=(0.0, 0.0))


def test_a_bad_link_of_a_chain_is_refused_naming_its_trailer():
    first = chain(0.0).trailers[0]
    bad = replace(chain(0.0, 0.0), trailers=(first, replace(first, link_length=0.01)))
    with pytest.raises(ParameterError, match=r"Topology.trailers\[1\].link_length"):
        mjcf.build_model(bad)


def test_a_trailer_element_without_a_name_for_trailer_k_is_refused(tmp_path):
    # the copy of trailer 0 renames each of its elements by names.trailer_renames: one the
    # map does not know would keep a copy's name, so the builder refuses it
    shutil.copy(names.SCENE_XML, tmp_path / "scene.xml")
    tree = ET.parse(names.ROBOT_XML)
    body = next(el for el in tree.iter("body") if el.get("name") == names.TRAILER_BODY)
    ET.SubElement(body, "site", name="trailer_lamp", pos="0 0 0.05")
    tree.write(tmp_path / "ttwr.xml")
    mjcf.build_model(chain(0.0), scene=tmp_path / "scene.xml")  # one trailer: no copy
    with pytest.raises(ModelError, match=r"'trailer_lamp' in .* has no name for trailer 1"):
        mjcf.build_model(chain(0.0, 0.0), scene=tmp_path / "scene.xml")


# ------------------------------------------------------------------------------ circles
def _fit_circle(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float]:
    """Least-squares circle (centre x, y, radius) through the points (Kasa's fit)."""
    a = np.column_stack([x, y, np.ones_like(x)])
    c = np.linalg.lstsq(a, x**2 + y**2, rcond=None)[0]
    cx, cy = c[0] / 2.0, c[1] / 2.0
    return cx, cy, math.sqrt(c[2] + cx**2 + cy**2)


@dataclass
class Circle:
    radius_p: float  # [m] of P's steady circle
    radii: list[float]  # [m] of each Q_k's
    slip_angle: float  # [rad] of the axles' contact creep there: slip_floor / speed
    omega: float  # [rad/s] steady yaw rate of the tractor
    contacts: dict[str, float]  # mean of each contact column over the steady window
    model: mujoco.MjModel


@cache
def _mujoco_circle(mus: tuple[float, ...]) -> Circle:
    """The steady circle of the chain ``mus`` on MuJoCo."""
    topology = chain(*mus)
    model = mjcf.build_model(topology)
    data = mujoco.MjData(model)
    reader = ChainReader(model, topology)
    reader.reset(data)
    index = ModelIndex(model)
    vel, spin = index.sensor(names.TRACTOR_LINVEL_SENSOR), index.sensor(
        names.TRACTOR_ANGVEL_SENSOR) + 2
    dt = 2 * model.opt.timestep
    iv = iw = 0.0
    rows, contacts, omegas = [], [], []
    for _ in range(round(T_END / dt)):
        pose = reader.pose(data)
        th = pose["theta"]
        v = data.sensordata[vel] * math.cos(th) + data.sensordata[vel + 1] * math.sin(th)
        w = data.sensordata[spin]
        v_ref = SPEED * min(1.0, data.time / 2.0)
        iv += (v_ref - v) * dt
        iw += (v_ref / RADIUS - w) * dt
        t_sum = 20.0 * (v_ref - v) + 20.0 * iv
        t_diff = 2.0 * (v_ref / RADIUS - w) + 2.0 * iw
        data.ctrl[:] = ((t_sum + t_diff) / 2, (t_sum - t_diff) / 2)
        mujoco.mj_step(model, data, 2)
        mujoco.mj_forward(model, data)
        if data.time >= T_STEADY:
            rows.append(reader.pose(data))
            contacts.append(reader.contacts(data))
            omegas.append(data.sensordata[spin])
    assert not data.warning.number.any()
    col = {c: np.array([r[c] for r in rows]) for c in rows[0]}
    radius_p = _fit_circle(col["x"], col["y"])[2]
    radii = [_fit_circle(col[f"x{k}"], col[f"y{k}"])[2] for k in range(len(mus))]
    return Circle(radius_p, radii, mjcf.slip_floor(model, SPEED, SPEED / RADIUS) / SPEED,
                  float(np.mean(omegas)),
                  {c: float(np.mean([r[c] for r in contacts])) for c in contacts[0]}, model)


def no_slip_radii(topology: Topology, radius: float) -> list[float]:
    """Steady radii of Q_0 .. Q_{N-1} behind P driven on a circle of ``radius``: the no-slip
    kinematics of the chain integrated until steady.

    Trailer k hangs at the point A (P, or Q_{k-1}) of the body ahead (yaw theta_{k-1}); its
    link points from Q_k to A at psi_k = theta_k + beta_k, beta_k = mu_k phi_k, phi_k =
    theta_{k-1} - theta_k, so Q_k = A - a_k (cos psi_k, sin psi_k) and v_Q = v_A + a_k psi_k'
    (sin psi_k, -cos psi_k). No lateral slip of its wheels, v_Q . (-sin theta_k,
    cos theta_k) = 0, gives psi_k' = v_A . n_k / (a_k cos beta_k), hence theta_k' =
    (psi_k' - mu_k theta_{k-1}') / (1 - mu_k).
    """
    omega = SPEED / radius

    def rates(t: float, thetas: np.ndarray) -> np.ndarray:
        th_a, rate_a = omega * t, omega
        a_pt = np.array([radius * math.sin(th_a), radius * (1.0 - math.cos(th_a))])
        v_a = SPEED * np.array([math.cos(th_a), math.sin(th_a)])
        out = []
        for trailer, th in zip(topology.trailers, thetas, strict=True):
            mu, a = trailer.mu, trailer.link_length
            beta = mu * (th_a - th)
            psi = th + beta
            psi_rate = (-v_a[0] * math.sin(th) + v_a[1] * math.cos(th)) / (a * math.cos(beta))
            rate = (psi_rate - mu * rate_a) / (1.0 - mu)
            out.append(rate)
            a_pt = a_pt - a * np.array([math.cos(psi), math.sin(psi)])
            v_a = v_a + a * psi_rate * np.array([math.sin(psi), -math.cos(psi)])
            th_a, rate_a = th, rate
        return np.array(out)

    t_end = 40.0 / SPEED  # 40 m of travel: the transients decay over a few link lengths
    sol = solve_ivp(rates, (0.0, t_end), np.zeros(len(topology.trailers)), rtol=1e-11,
                    atol=1e-12)
    thetas = sol.y[:, -1]
    th_a = omega * t_end
    point = np.array([radius * math.sin(th_a), radius * (1.0 - math.cos(th_a))])
    radii = []
    for trailer, th in zip(topology.trailers, thetas, strict=True):
        psi = th + trailer.mu * (th_a - th)
        point = point - trailer.link_length * np.array([math.cos(psi), math.sin(psi)])
        radii.append(float(np.hypot(point[0], point[1] - radius)))
        th_a = th
    return radii


def steady_radii(topology: Topology, radius: float) -> list[float]:
    """The closed form of the steady radii (docs/model.md, "The MuJoCo model of a chain"):
    on a rigid rotation about the centre C every axle points at C, so the triangle C, A, Q_k
    has the angle phi_k at C and pi/2 - beta_k at Q_k: sin phi_k = a_k cos(mu_k phi_k) / R_A
    and R_k = R_A cos((1 - mu_k) phi_k) / cos(mu_k phi_k)."""
    from scipy.optimize import brentq

    radii, r_a = [], radius
    for t in topology.trailers:
        phi = brentq(lambda p, t=t, r_a=r_a: math.sin(p) * r_a
                     - t.link_length * math.cos(t.mu * p), 0.0, math.pi / 2)
        r_a = r_a * math.cos((1.0 - t.mu) * phi) / math.cos(t.mu * phi)
        radii.append(r_a)
    return radii


@pytest.mark.parametrize("mus", [(0.0, 0.3, -0.5), (0.4, 0.4, 0.4)])
def test_the_no_slip_reference_is_the_closed_form_of_the_steady_chain(mus):
    # the integration of the kinematics (its rtol 1e-11, 40 m of travel) against the
    # triangle's closed form: both are exact, so to 1e-8 m
    np.testing.assert_allclose(no_slip_radii(chain(*mus), RADIUS),
                               steady_radii(chain(*mus), RADIUS), atol=1e-8)


@pytest.mark.parametrize("mus", [(0.5, 0.5), (0.0, 0.3, -0.5), (0.4, 0.4, 0.4)])
def test_each_trailer_rides_the_steady_radius_of_the_no_slip_chain(mus):
    topology = chain(*mus)
    run = _mujoco_circle(mus)
    radius_p, radii, slip_angle = run.radius_p, run.radii, run.slip_angle
    assert radius_p == pytest.approx(RADIUS, abs=1e-3)  # the drive holds v / omega
    expected = no_slip_radii(topology, radius_p)  # behind P's own measured circle
    # Contact creep: each axle slips outward at the slip floor u = slip_floor(v, omega),
    # turning its velocity by the slip angle delta = u / v off its heading (6.8e-4 rad at
    # omega = 0.71 rad/s, whatever the speed). For the triangle C, A, Q_k that acts as a
    # steering error delta at Q_k, moving R_k outward by at most a_k delta (dR_k/dbeta_k =
    # a_k R_k cos beta / (R_k - a_k sin beta) ~ a_k); R_{k-1}'s error passes on with
    # dR_k/dR_{k-1} = R_{k-1} / R_k ~ 1, so the errors add up down the chain:
    # 0 < R_k - R_k^no-slip <= sum_{j <= k} a_j delta (measured: 0.48 to 0.49 of it for
    # every trailer). The fit of a circle to 2 s of steady motion is exact far below that.
    bound = np.cumsum([t.link_length for t in topology.trailers]) * slip_angle
    error = np.array(radii) - expected
    assert (error > 0.0).all() and (error < bound).all(), (error, bound)
    if all(mu == 0.5 for mu in mus):  # Theorem 1 down the chain: all on the tractor's circle
        assert max(abs(r - radius_p) for r in radii) < bound[-1]


@pytest.mark.parametrize("mus", [(0.0, 0.3, -0.5), (0.4, 0.4, 0.4)])
def test_the_slip_columns_of_a_chain_read_each_trailer_axle(mus):
    # The contact columns of every wheel of the chain, decoded by the one Sampler. The
    # first trailer's axle slips outward at the slip floor of its own speed,
    # u = slip_floor(v_0, omega) with v_0 = omega R_0 (test_plant.py's check for one
    # trailer, margin 2 % as there: the formula neglects the contact point's unconstrained
    # acceleration and the PI loop's residual oscillation). Every axle slips outward, its
    # two wheels alike (a rigid axle turning about the centre: the same velocity along it,
    # to the steady window's residual oscillation), far inside the friction cone. (Further
    # down the chain the measured slip falls below the floor of the axle's own speed, to
    # 0.87 of it at the third trailer: not derived here; docs/model.md section 11.)
    run = _mujoco_circle(mus)
    predicted = mjcf.slip_floor(run.model, run.omega * run.radii[0], run.omega)
    for wheel in axle_wheels(trailer_body(0)):
        assert -run.contacts[f"lat_slip_{wheel}"] / predicted == pytest.approx(1.0, abs=0.02)
    for k in range(len(mus)):
        right, left = (run.contacts[f"lat_slip_{w}"] for w in axle_wheels(trailer_body(k)))
        assert right < 0.0 and right == pytest.approx(left, rel=1e-6), k
        for wheel in axle_wheels(trailer_body(k)):
            assert 0.0 < run.contacts[f"friction_use_{wheel}"] < 0.15, wheel
