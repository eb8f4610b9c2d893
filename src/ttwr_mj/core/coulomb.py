"""The friction a slip-free motion needs: a first-principles Coulomb estimate of where
Assumption 1 (rolling without slip) must break down.

:func:`axle_forces` derives, by Newton-Euler on each body of the slip-free model, the
horizontal force every wheel must receive along a slip-free trajectory; divided by the
wheel's normal load it is the friction coefficient that motion requires
(:func:`wheel_demand`), and its largest value over the run is the predicted onset
(:func:`coulomb_estimate`). With ground patches the demand is split by the ground under each
wheel (:func:`wheel_points`, :mod:`ttwr_mj.core.ground`): the floor's onset is the largest
demand of the wheels on the floor, a patch's that of the wheels on it. Pure numpy: the loads
come from the caller.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ttwr_mj.core.chain import ChainModel
from ttwr_mj.core.ground import FLOOR, region_of
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.params import WHEELS, GroundPatch, RobotParams
from ttwr_mj.core.topology import TRACTOR_POSE, Topology, axle_wheels, pose_names, trailer_body
from ttwr_mj.core.trajectory import Trajectory


def axle_forces(robot: RobotParams, traj: Trajectory) -> dict[str, np.ndarray]:
    """Horizontal contact forces [N] the slip-free motion ``traj`` needs at each wheel.

    Newton-Euler on each body of the slip-free model (the paper's Section 3.3 mass
    distribution: each body's centre of mass on its axle midpoint, P or Q; the link
    massless), along a trajectory with the columns phi, v, omega and the torques the wheels
    received: ``T_r_applied``, ``T_l_applied`` where the trajectory has them (a run with
    motors: the drives' output, not the controller's command), else ``T_r``, ``T_l``.

    Frames: t_T = (cos theta, sin theta), n_T = (-sin theta, cos theta) for the tractor,
    t_R, n_R likewise with theta0 for the trailer; the link points from Q to P along
    e_L = cos(beta) t_R + sin(beta) n_R (P = Q + a e_L). Masses m'_T = M_f + 2 M_w and
    m'_R = M_r + 2 M_w; effective m_R = m'_R + 2 I_w / r^2 and J_R, J_T of
    :class:`SlipFreeModel`; J'_T = I_fd + 2 I_wd + M_w d^2 / 2 (without the spin term).

    1. Accelerations. (v_dot, omega_dot, phi_dot) from the model's forward dynamics under
       the recorded torques; with v0 = c(phi) v and omega0 = g(phi) v + h omega
       (Theorem 1, h = -mu/(1 - mu)): v0_dot = c' phi_dot v + c v_dot and
       omega0_dot = g' phi_dot v + g v_dot + h omega_dot (c', g' by central differences
       of :meth:`SlipFreeModel.trailer_velocity` in phi, step 1e-6 rad). Slip-free, P and Q
       accelerate by a_P = v_dot t_T + v omega n_T and a_Q = v0_dot t_R + v0 omega0 n_R.
    2. Hitch and gear. The link carries the force F_P (on the tractor at P; -F_P on the
       trailer at Q) and the gear equality psi2 = k psi1 (hinge angles psi1 = beta - phi at
       P, psi2 = -beta at Q) carries joint torques tau1 (on the link, -tau1 on the tractor)
       and tau2 = tau (on the trailer, -tau on the link). An ideal gear does no work,
       tau1 psi1_dot + tau2 psi2_dot = 0, so tau1 = h tau. The massless link is in
       equilibrium: its moment about Q gives a (e_L x F_P) = tau1 - tau2 = -tau / (1 - mu):
       with a gear the link force is *not* along the link. (mu = 0: the trailer is fixed to
       the link, tau is the torque of that rigid joint, tau1 = 0: a free pin at P.)
    3. Trailer, passive wheels: a wheel's longitudinal force only spins it,
       f0_{r,l} = -I_w (v0_dot +- d/2 omega0_dot) / r^2. Along t_R, about Q and along n_R:
       F_P . t_R = p_t = -m_R v0_dot;  tau = J_R omega0_dot;
       p_n = F_P . n_R = (sin(beta) p_t - tau / (a (1 - mu))) / cos(beta);
       lateral force of the trailer axle G = m'_R v0 omega0 + p_n (the trailer axle carries
       the link's pull perpendicular to the trailer, plus its own centripetal force).
    4. Tractor: driven wheels f_{r,l} = (T_{r,l} - I_w (v_dot +- d/2 omega_dot) / r) / r;
       along n_T: lateral force of the tractor axle
       F_T = m'_T v omega - F_P . n_T = m'_T v omega + p_t sin(phi) - p_n cos(phi). The
       caster is frictionless: no horizontal force.
    5. Checks. The tractor's equations along t_T, m'_T v_dot = f_r + f_l + F_P . t_T with
       F_P . t_T = p_t cos(phi) + p_n sin(phi), and about P,
       J'_T omega_dot = d/2 (f_r - f_l) - h tau, are not used above: they are the reduced
       dynamics (Eq. 16) and their residuals vanish on a slip-free trajectory
       (``residual_long_n``, ``residual_yaw_nm``).

    Returns
    -------
    dict of arrays (N,)
        ``tractor_lateral`` F_T and ``trailer_lateral`` G [N] (along n_T, n_R: left
        positive), ``long_<wheel>`` [N] for the four wheels, ``hitch_t``, ``hitch_n`` (p_t,
        p_n) [N], ``gear_torque`` tau [N m], ``v0``, ``omega0``, the two residuals.
    """
    model = SlipFreeModel(robot)
    phi, v, om = traj["phi"], traj["v"], traj["omega"]
    applied = "T_r_applied" in traj.columns
    torque_r = traj["T_r_applied"] if applied else traj["T_r"]
    torque_l = traj["T_l_applied"] if applied else traj["T_l"]
    v_dot, om_dot, phi_dot = model.accelerations(phi, v, om, torque_r, torque_l, np)
    c, g, _ = model.trailer_velocity(phi, 1.0, 0.0, np)
    step = 1e-6
    c_hi, g_hi, _ = model.trailer_velocity(phi + step, 1.0, 0.0, np)
    c_lo, g_lo, _ = model.trailer_velocity(phi - step, 1.0, 0.0, np)
    c_p, g_p = (c_hi - c_lo) / (2.0 * step), (g_hi - g_lo) / (2.0 * step)
    h, mu, a = model.h, robot.mu, robot.link_length
    r, d, iw = robot.wheel_radius, robot.track, robot.wheel_spin_inertia
    v0, om0 = c * v, g * v + h * om
    v0_dot = c_p * phi_dot * v + c * v_dot
    om0_dot = g_p * phi_dot * v + g * v_dot + h * om_dot
    beta = mu * phi
    p_t = -model.m_trailer * v0_dot
    tau = model.j_trailer * om0_dot
    p_n = (np.sin(beta) * p_t - tau / (a * (1.0 - mu))) / np.cos(beta)
    m_tractor = robot.tractor_mass + 2.0 * robot.wheel_mass
    m_trailer = robot.trailer_mass + 2.0 * robot.wheel_mass
    trailer_lat = m_trailer * v0 * om0 + p_n
    tractor_lat = m_tractor * v * om + p_t * np.sin(phi) - p_n * np.cos(phi)
    f_r = (torque_r - iw * (v_dot + 0.5 * d * om_dot) / r) / r
    f_l = (torque_l - iw * (v_dot - 0.5 * d * om_dot) / r) / r
    f0_r = -iw * (v0_dot + 0.5 * d * om0_dot) / r**2
    f0_l = -iw * (v0_dot - 0.5 * d * om0_dot) / r**2
    j_tractor = robot.tractor_yaw_inertia + 2.0 * robot.wheel_yaw_inertia \
        + robot.wheel_mass * d * d / 2.0
    return {
        "tractor_lateral": tractor_lat, "trailer_lateral": trailer_lat,
        "long_tractor_right": f_r, "long_tractor_left": f_l,
        "long_trailer_right": f0_r, "long_trailer_left": f0_l,
        "hitch_t": p_t, "hitch_n": p_n, "gear_torque": tau, "v0": v0, "omega0": om0,
        "residual_long_n": m_tractor * v_dot - (f_r + f_l + p_t * np.cos(phi)
                                                + p_n * np.sin(phi)),
        "residual_yaw_nm": j_tractor * om_dot - (0.5 * d * (f_r - f_l) - h * tau),
    }


@dataclass(frozen=True)
class CoulombEstimate:
    """The friction coefficient a slip-free run needs (see :func:`coulomb_estimate`).

    ``mu_required``: largest |F_wheel| / N_wheel over the run and the four wheels, F_wheel
    the whole horizontal force (lateral share and longitudinal force: the Coulomb cone);
    ``mu_lateral``: the same with the lateral share only; ``wheel`` and ``time_s`` where
    ``mu_required`` is reached; ``peak_speed_mps`` the largest tractor speed;
    ``peak_turn_rate`` the largest |v omega| or |v0 omega0| [m/s^2]; ``residual`` the
    largest residual of the two unused tractor equations (:func:`axle_forces`, step 5) [N,
    N m]. ``mu_floor``: the largest demand of a wheel on the floor (``mu_required`` without
    patches); ``mu_patches``: that of a wheel on a ground patch (None if none is driven
    over): the onset frictions of the floor and of the patches. ``floor`` and ``patches``
    give, for each, the wheel and the time [s] where it is reached and the lateral-only
    demand on that ground (None for a ground no wheel touches). ``axles`` (a train's,
    :func:`chain_estimate`; None for one trailer): the largest demand of each body's two
    wheels, by body (``tractor``, ``trailer``, ``trailer_1``, ...), in :meth:`summary` as
    ``mu_required_<body>``.
    """

    mu_required: float
    mu_lateral: float
    wheel: str
    time_s: float
    peak_speed_mps: float
    peak_turn_rate: float
    residual: float
    mu_floor: float
    mu_patches: float | None = None
    floor: GroundDemand | None = None
    patches: GroundDemand | None = None
    axles: Mapping[str, float] | None = None

    def summary(self) -> dict[str, Any]:
        out = {"mu_required": self.mu_required, "mu_required_lateral": self.mu_lateral,
               "mu_required_wheel": self.wheel, "mu_required_t_s": self.time_s,
               "mu_required_floor": self.mu_floor, "mu_required_patches": self.mu_patches,
               "peak_speed_mps": self.peak_speed_mps,
               "newton_euler_residual": self.residual}
        for ground, demand in (("floor", self.floor), ("patches", self.patches)):
            out[f"mu_required_{ground}_wheel"] = demand.wheel if demand else None
            out[f"mu_required_{ground}_t_s"] = demand.time_s if demand else None
            out[f"mu_required_{ground}_lateral"] = demand.mu_lateral if demand else None
        for body, value in (self.axles or {}).items():  # a train's (chain_estimate)
            out[f"mu_required_{body}"] = value
        return out


@dataclass(frozen=True)
class GroundDemand:
    """Where the largest Coulomb demand on one ground (the floor, or the patches) is reached:
    the ``wheel``, the time ``time_s`` [s], and the largest lateral-only demand there."""

    wheel: str
    time_s: float
    mu_lateral: float


def wheel_demand(forces: Mapping[str, np.ndarray], loads: Mapping[str, float]
                 ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Per wheel, (|F| / N, |F_lateral| / N) for the forces of :func:`axle_forces`: the
    friction coefficients the slip-free motion needs (arrays (N,)).

    Each axle's lateral force (:func:`axle_forces`) is shared equally by its two wheels
    (equal static loads); F combines it with the wheel's longitudinal force. N is the
    wheel's static normal load [N] from ``loads`` (for the MuJoCo model:
    :func:`ttwr_mj.plants.mujoco.mjcf.static_loads`, where tractor wheels and casters share
    the tractor's weight and the frictionless casters take no horizontal force). Load
    transfer under acceleration and in turns is neglected.
    """
    total, lateral = {}, {}
    for wheel in WHEELS:
        lat = 0.5 * forces["tractor_lateral" if wheel.startswith("tractor")
                           else "trailer_lateral"]
        lateral[wheel] = np.abs(lat) / loads[wheel]
        total[wheel] = np.hypot(lat, forces[f"long_{wheel}"]) / loads[wheel]
    return total, lateral


def wheel_points(robot: RobotParams, traj: Trajectory) -> dict[str, np.ndarray]:
    """Where each wheel touches the ground along ``traj``, (N, 2) [m]: d/2 to the right
    (y = -d/2 of the axle) and to the left of P and of Q, across each body's heading."""
    half = 0.5 * robot.track
    out = {}
    for axle, (x, y, th) in (("tractor", ("x", "y", "theta")),
                             ("trailer", ("x0", "y0", "theta0"))):
        normal = np.column_stack([-np.sin(traj[th]), np.cos(traj[th])])  # left of the heading
        centre = np.column_stack([traj[x], traj[y]])
        out[f"{axle}_right"] = centre - half * normal
        out[f"{axle}_left"] = centre + half * normal
    return out


def coulomb_estimate(robot: RobotParams, traj: Trajectory, loads: Mapping[str, float],
                     patches: Sequence[GroundPatch] = ()) -> CoulombEstimate:
    """The predicted onset friction of a slip-free run: mu_required = max over the run and
    the wheels of |F_wheel| / N_wheel (:func:`wheel_demand`); below it Coulomb friction
    cannot hold the motion of Assumption 1. With ``patches`` the demand is also split by the
    ground under each wheel (:func:`wheel_points`): ``mu_floor`` and ``mu_patches``. A train's
    is :func:`chain_estimate`."""
    forces = axle_forces(robot, traj)
    total, lateral = wheel_demand(forces, loads)
    turn = np.maximum(np.abs(traj["v"] * traj["omega"]),
                      np.abs(forces["v0"] * forces["omega0"]))
    residual = float(max(np.abs(forces["residual_long_n"]).max(),
                         np.abs(forces["residual_yaw_nm"]).max()))
    return _estimate(traj, total, lateral, wheel_points(robot, traj), turn, residual, patches)


def _estimate(traj: Trajectory, total: Mapping[str, np.ndarray],
              lateral: Mapping[str, np.ndarray], points: Mapping[str, np.ndarray],
              turn: np.ndarray, residual: float, patches: Sequence[GroundPatch],
              axles: Mapping[str, float] | None = None) -> CoulombEstimate:
    """The :class:`CoulombEstimate` of the wheels' demands ``total`` and ``lateral`` (arrays
    (N,) by wheel, in the order of the robot's wheels) at the contact ``points``."""
    wheels = list(total)
    wheel = max(total, key=lambda w: float(total[w].max()))
    k = int(np.argmax(total[wheel]))
    on_patch = {w: region_of(patches, points[w]) != FLOOR for w in wheels}
    floor = max(float(np.max(total[w][~on_patch[w]], initial=0.0)) for w in wheels)
    patch = [float(total[w][on_patch[w]].max()) for w in wheels if on_patch[w].any()]

    def demand(where: Mapping[str, np.ndarray]) -> GroundDemand | None:
        """The largest demand of the samples ``where[wheel]`` (boolean (N,)) of each wheel."""
        touched = [w for w in wheels if where[w].any()]
        if not touched:
            return None
        top = max(touched, key=lambda w: float(total[w][where[w]].max()))
        i = int(np.flatnonzero(where[top])[np.argmax(total[top][where[top]])])
        return GroundDemand(wheel=top, time_s=float(traj["t"][i]), mu_lateral=float(max(
            lateral[w][where[w]].max() for w in touched)))
    return CoulombEstimate(
        mu_required=float(total[wheel][k]),
        mu_lateral=float(max(x.max() for x in lateral.values())),
        wheel=wheel, time_s=float(traj["t"][k]), peak_speed_mps=float(traj["v"].max()),
        peak_turn_rate=float(turn.max()), residual=residual,
        mu_floor=floor, mu_patches=max(patch) if patch else None,
        floor=demand({w: ~on_patch[w] for w in wheels}),
        patches=demand(on_patch), axles=None if axles is None else dict(axles),
    )


def chain_forces(topology: Topology, traj: Trajectory) -> dict[str, np.ndarray]:
    """Horizontal contact forces [N] a train's slip-free motion ``traj`` needs at each wheel:
    :func:`axle_forces` carried down a chain of trailers (``docs/model.md``, section 9).

    Trailer k (axle midpoint Q_k, frame t_k, n_k) hangs on link k, which carries the force
    F_k (on the body ahead at its hitch point, -F_k on trailer k at Q_k) and the gear torque
    tau_k (on trailer k; h_k tau_k on the body ahead, h_k = -mu_k / (1 - mu_k)), and it
    pulls link k + 1 at Q_k (F_{k+1}, h_{k+1} tau_{k+1}; zero behind the last). Its
    accelerations are :meth:`ttwr_mj.core.chain.ChainModel.body_rates` under the forward
    dynamics of the recorded torques. From the last trailer forward, with F_{k+1} turned into
    trailer k's frame (theta_{k+1} = theta_k - phi_{k+1}):

    - along t_k: F_k . t_k = F_{k+1} . t_k - m_k u_k' (m_k with the wheels' spin, as m_R);
    - about Q_k: tau_k = J_k w_k' + h_{k+1} tau_{k+1};
    - the massless link k about Q_k:
      F_k . n_k = (sin(beta_k) F_k . t_k - tau_k / (a_k (1 - mu_k))) / cos(beta_k);
    - along n_k: the axle's lateral force G_k = m'_k u_k w_k + F_k . n_k - F_{k+1} . n_k;
    - its passive wheels: f_{r,l} = -I_w (u_k' +- d_k/2 w_k') / r_k^2.

    The tractor is :func:`axle_forces`' step 4 with F_0, and its two unused equations are the
    residuals. For one trailer every line is :func:`axle_forces`' (there c', g' are central
    differences, here closed forms: they agree to 1e-9 relative,
    ``tests/core/test_coulomb.py``).

    Returns
    -------
    dict of arrays (N,)
        ``<body>_lateral`` [N] of the tractor and of every trailer (``trailer``,
        ``trailer_1``, ...; along its n), ``long_<wheel>`` [N] of every wheel, the peak
        ``turn_rate`` max_b |u_b w_b| [m/s^2] and the two residuals.
    """
    model = ChainModel(topology)
    n = len(topology.trailers)
    hitches = [topology.hitch(k)[0] for k in range(n)]
    applied = "T_r_applied" in traj.columns
    torques = (traj["T_r_applied"], traj["T_l_applied"]) if applied \
        else (traj["T_r"], traj["T_l"])
    tractor, bodies = topology.tractor, [trailer_body(k) for k in range(n)]
    m_tractor = tractor.mass + 2.0 * tractor.wheel.mass
    j_tractor = tractor.yaw_inertia + 2.0 * tractor.wheel.yaw_inertia \
        + tractor.wheel.mass * tractor.track ** 2 / 2.0
    r, d, iw = tractor.wheel.radius, tractor.track, tractor.wheel.spin_inertia
    rows = []
    for i in range(len(traj)):
        phis = [float(traj[h][i]) for h in hitches]
        v, om = float(traj["v"][i]), float(traj["omega"][i])
        tr, tl = float(torques[0][i]), float(torques[1][i])
        v_dot, om_dot, _ = model.accelerations(phis, v, om, tr, tl)
        rates = model.body_rates(phis, v, om, v_dot, om_dot)
        ft = fn = tau = 0.0  # link k + 1's force in trailer k + 1's frame, and its torque
        lateral, longs = [0.0] * n, [0.0] * (2 * n)
        for k in reversed(range(n)):
            trailer = topology.trailers[k]
            u, w, du, dw = rates[k]
            if k + 1 < n:  # F_{k+1} into trailer k's frame
                p = phis[k + 1]
                ahead_t = ft * math.cos(p) + fn * math.sin(p)
                ahead_n = -ft * math.sin(p) + fn * math.cos(p)
                tau_behind = model.h[k + 1] * tau
            else:
                ahead_t = ahead_n = tau_behind = 0.0
            beta = trailer.mu * phis[k]
            ft = ahead_t - model.m_trailers[k] * du
            tau = model.j_trailers[k] * dw + tau_behind
            fn = (math.sin(beta) * ft - tau / (trailer.link_length * (1.0 - trailer.mu))) \
                / math.cos(beta)
            mass = trailer.mass + 2.0 * trailer.wheel.mass
            lateral[k] = mass * u * w + fn - ahead_n
            wr, half = trailer.wheel, 0.5 * trailer.track
            longs[2 * k] = -wr.spin_inertia * (du + half * dw) / wr.radius ** 2
            longs[2 * k + 1] = -wr.spin_inertia * (du - half * dw) / wr.radius ** 2
        p = phis[0]
        on_t, on_n = ft * math.cos(p) + fn * math.sin(p), -ft * math.sin(p) + fn * math.cos(p)
        f_r = (tr - iw * (v_dot + 0.5 * d * om_dot) / r) / r
        f_l = (tl - iw * (v_dot - 0.5 * d * om_dot) / r) / r
        turn = max(abs(v * om), *(abs(u * w) for u, w, _, _ in rates))
        rows.append([m_tractor * v * om - on_n, *lateral, f_r, f_l, *longs, turn,
                     m_tractor * v_dot - (f_r + f_l + on_t),
                     j_tractor * om_dot - (0.5 * d * (f_r - f_l) - model.h[0] * tau)])
    names = ["tractor_lateral", *(f"{b}_lateral" for b in bodies),
             *(f"long_{w}" for w in topology.wheels()), "turn_rate", "residual_long_n",
             "residual_yaw_nm"]
    table = np.array(rows, dtype=float).reshape(len(traj), len(names))
    return {name: table[:, j] for j, name in enumerate(names)}


def chain_estimate(topology: Topology, traj: Trajectory, loads: Mapping[str, float],
                   patches: Sequence[GroundPatch] = ()) -> CoulombEstimate:
    """:func:`coulomb_estimate` of a train (:func:`chain_forces`): every wheel's demand
    |F_wheel| / N_wheel, each axle's lateral force shared equally by its two wheels, N the
    wheel's static load from ``loads`` (every wheel of the train: for the MuJoCo model
    :func:`ttwr_mj.plants.mujoco.mjcf.static_loads` of its topology). ``axles`` gives the
    largest demand of each body's wheels (``tractor``, ``trailer``, ``trailer_1``, ...):
    the onset each trailer predicts."""
    forces = chain_forces(topology, traj)
    total, lateral = {}, {}
    for wheel in topology.wheels():
        body = wheel.rsplit("_", 1)[0]
        lat = 0.5 * forces[f"{body}_lateral"]
        lateral[wheel] = np.abs(lat) / loads[wheel]
        total[wheel] = np.hypot(lat, forces[f"long_{wheel}"]) / loads[wheel]
    bodies = dict.fromkeys(w.rsplit("_", 1)[0] for w in topology.wheels())
    axles = {b: float(max(total[w].max() for w in axle_wheels(b))) for b in bodies}
    residual = float(max(np.abs(forces["residual_long_n"]).max(),
                         np.abs(forces["residual_yaw_nm"]).max()))
    return _estimate(traj, total, lateral, chain_points(topology, traj), forces["turn_rate"],
                     residual, patches, axles)


def chain_points(topology: Topology, traj: Trajectory) -> dict[str, np.ndarray]:
    """:func:`wheel_points` of every wheel of a train: d_b/2 to either side of each body's
    axle midpoint (P, Q_k), across its heading."""
    out = {}
    bodies = [("tractor", TRACTOR_POSE, topology.tractor.track),
              *((trailer_body(k), pose_names(k), t.track)
                for k, t in enumerate(topology.trailers))]
    for body, (x, y, th), track in bodies:
        normal = np.column_stack([-np.sin(traj[th]), np.cos(traj[th])])
        centre = np.column_stack([traj[x], traj[y]])
        right, left = axle_wheels(body)
        out[right], out[left] = centre - 0.5 * track * normal, centre + 0.5 * track * normal
    return out
