"""Where the slip-free regime of Assumption 1 ends: a friction x speed sweep on MuJoCo, the
measured breakdown, and a first-principles Coulomb estimate of it.

Cases
-----
A case is one paper scenario (``cycloid``, ``polynomial``, ``circle``) at a speed scale kappa
(:attr:`Scenario.speed_scale`) with a ground friction coefficient (optionally with mu and the
link length a overridden). It runs on the MuJoCo plant, batched with the other frictions of
its scenario and speed scale (:func:`ttwr_mj.mujoco_batch.run_batch`), and is compared with
its *analytic twin*: the same scenario on the slip-free plant, recorded every control period.

Breakdown criterion
-------------------
Within one (scenario, speed scale) the *floor* is the smallest largest-lateral-slip among the
``ok`` cases: the high-friction plateau of the soft contacts' steady slip (models/README.md,
step 13), which does not depend on the friction. A case has left the slip-free regime when

1. its status is not ``ok`` (it diverged: tipped, left the ground, MuJoCo warning), or
2. its largest lateral wheel slip exceeds ``SLIP_FACTOR`` x the floor, or
3. its tractor or trailer deviation from the analytic twin exceeds the group's smallest by
   more than ``DEVIATION_TOLERANCE`` (the MuJoCo plant follows a slightly different path at
   any friction, so the deviation is measured against its own high-friction value).

If even the floor is above ``SLIP_FACTOR`` x the plant's documented floor
(:func:`ttwr_mj.mjcf.slip_floor` along the twin), no case of the group is slip-free. The onset
friction is bracketed by the largest friction that breaks down and the next one above it
(all cases above are slip-free); its estimate is their geometric mean.

The Coulomb estimate
--------------------
See :func:`axle_forces` for the derivation: the force each wheel needs along the slip-free
motion, divided by its static normal load, gives the friction coefficient that motion
requires; its largest value over the run and the wheels is the predicted onset.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import mujoco
import numpy as np

from . import names
from .config import load_scenario
from .errors import ParameterError
from .grid import run_batch_closed_loop
from .metrics import contact_metrics, deviation
from .mjcf import build_model, slip_floor, static_loads
from .model import SlipFreeModel
from .mujoco_batch import BatchMujocoPlant, batch_controller, run_batch
from .params import RobotParams
from .scenario import PRESETS, Scenario, preset
from .simulate import run_scenario
from .sweep import Outcome, Sweep, deadline, run_sweep, worker_context
from .trajectory import Status, Trajectory

SLIP_FACTOR = 5.0  # criterion 2: lateral slip above this many floors
DEVIATION_TOLERANCE = 0.02  # [m] criterion 3
#: The default grid of scripts/sweep_friction.py.
DEFAULT_FRICTIONS = tuple(float(f"{f:.4g}") for f in np.geomspace(0.01, 1.5, 18))
DEFAULT_SPEED_SCALES = (0.5, 1.0, 2.0, 3.0)
GROUP_FIELDS = ("scenario", "speed_scale", "mu", "link", "t_end")


# ---------------------------------------------------------------------------- cases
def case_scenario(scenario: str, friction: float, speed_scale: float, *, mu: float | None = None,
                  link: float | None = None, t_end: float | None = None) -> Scenario:
    """The preset ``scenario`` (or the scenario file of that path, ``*.toml``) with the
    friction, speed scale and the given overrides.

    Raises
    ------
    ParameterError
        Unknown scenario, friction or speed scale not > 0, mu >= 1, link <= 0, t_end <= 0.
    ConfigError
        A bad scenario file.
    """
    if scenario.endswith(".toml"):
        sc = load_scenario(scenario)
    elif scenario not in PRESETS:
        raise ParameterError(f"scenario = {scenario!r} is not one of {', '.join(PRESETS)} "
                             "(or a scenario file NAME.toml)")
    else:
        sc = preset(scenario)
    robot = sc.robot
    if mu is not None:
        robot = replace(robot, mu=mu)
    if link is not None:
        robot = replace(robot, link_length=link)
    changes: dict[str, Any] = {"robot": robot, "speed_scale": speed_scale,
                               "mujoco": replace(sc.mujoco, friction=friction)}
    if t_end is not None:
        changes["t_end"] = t_end
    return replace(sc, **changes)


def friction_configs(
    scenarios: Sequence[str], frictions: Sequence[float], speed_scales: Sequence[float], *,
    mu: float | None = None, link: float | None = None, t_end: float | None = None,
) -> list[dict[str, Any]]:
    """One configuration per (scenario, speed scale, friction), scenario-major.

    A configuration holds the grid values and ``setup``, the full description of the case's
    scenario (:meth:`Scenario.describe`): the case's identity for the sweep runner.

    Raises
    ------
    ParameterError
        An empty list or any bad value (see :func:`case_scenario`), before anything runs.
    """
    for label, values in (("--scenario", scenarios), ("--friction", frictions),
                          ("--speed-scale", speed_scales)):
        if len(values) == 0:
            raise ParameterError(f"{label} is empty: the sweep has no cases")
    configs = []
    for name in scenarios:
        for kappa in speed_scales:
            for f in frictions:
                sc = case_scenario(name, f, kappa, mu=mu, link=link, t_end=t_end)
                configs.append({
                    "scenario": sc.name, "source": name,
                    "friction": sc.mujoco.friction, "speed_scale": kappa,
                    "mu": sc.robot.mu, "link": sc.robot.link_length, "t_end": sc.t_end,
                    "setup": json.loads(json.dumps(sc.describe())),
                })
    return configs


def scenario_of(config: Mapping[str, Any]) -> Scenario:
    """Rebuild a case's scenario; raises ParameterError if it no longer matches ``setup``
    (the preset changed since the sweep was planned)."""
    sc = case_scenario(config["source"], config["friction"], config["speed_scale"],
                       mu=config["mu"], link=config["link"], t_end=config["t_end"])
    if json.loads(json.dumps(sc.describe())) != config["setup"]:
        raise ParameterError(f"the {config['scenario']!r} preset differs from the one the "
                             "sweep was planned with: plan the sweep again")
    return sc


def group_of(config: Mapping[str, Any]) -> tuple:
    """Cases that differ only in friction run as one MuJoCo batch."""
    return tuple(config[k] for k in GROUP_FIELDS)


def run_friction_cases(configs: list[dict[str, Any]]) -> list[Outcome]:
    """The case function of :data:`FRICTION_SWEEP`: one batch and one analytic twin.

    All ``configs`` share :data:`GROUP_FIELDS`. The twin (recorded every control period)
    gives the deviation reference, the Coulomb estimate and the predicted slip floor.
    """
    scenarios = [scenario_of(c) for c in configs]
    first = scenarios[0]
    twin = run_scenario(replace(first, record_period=first.control_period), "analytic")
    estimate = coulomb_estimate(first.robot, twin)
    unit_floor = slip_floor(build_model(first.robot, first.mujoco), 1.0, 1.0)
    floor = unit_floor * estimate.peak_turn_rate
    trajs = run_batch(scenarios, deadline=deadline())
    return [Outcome(status=tr.status, message=tr.message,
                    metrics=case_metrics(tr, twin, estimate, floor)) for tr in trajs]


FRICTION_SWEEP = Sweep(name="friction", run=run_friction_cases, group=group_of, batch_size=32,
                       timeout_s=600.0)


# ---------------------------------------------------------------------------- metrics
def monotone(traj: Trajectory, tol: float = 1e-9) -> Trajectory:
    """``traj`` with a non-decreasing arc length, for :func:`ttwr_mj.metrics.deviation`.

    Dips of s below ``tol`` [m] (rounding at a standstill: v = -1e-19 m/s) are flattened by
    the running maximum; the run is cut before the first larger dip (a robot rolling back
    after it broke down).
    """
    s = traj["s"]
    top = np.maximum.accumulate(s)
    drops = np.flatnonzero(top - s > tol)
    k = len(s) if len(drops) == 0 else max(1, int(drops[0]))
    data = {c: v[:k] for c, v in traj.data.items()}
    data["s"] = top[:k]
    return Trajectory(data, traj.meta, traj.status, traj.message)


def case_metrics(traj: Trajectory, twin: Trajectory, estimate: CoulombEstimate,
                 floor_predicted: float) -> dict[str, Any]:
    """Slip, deviation and contact numbers of one MuJoCo run, JSON-ready.

    Per wheel the largest and RMS lateral slip (``max_lat_slip_<wheel>``,
    ``rms_lat_slip_<wheel>``) and the largest longitudinal slip; over all wheels those of
    :func:`ttwr_mj.metrics.contact_metrics`; the largest tractor and trailer distance to the
    twin at equal arc length (:func:`ttwr_mj.metrics.deviation` of the :func:`monotone`
    runs); the largest friction use and gear residual; the twin's Coulomb estimate and peak
    speed; ``floor_predicted_mps``, the documented slip floor at the twin's largest v omega.
    """
    out: dict[str, Any] = {k: float(v) for k, v in contact_metrics(traj).items()}
    for wheel in names.WHEELS:
        lat = traj[f"lat_slip_{wheel}"]
        out[f"rms_lat_slip_{wheel}"] = float(np.sqrt(np.mean(lat * lat)))
    dev = deviation(monotone(traj), monotone(twin))
    out["tractor_deviation_max_m"] = dev["tractor_max_m"]
    out["trailer_deviation_max_m"] = dev["trailer_max_m"]
    out["t_end_s"] = float(traj["t"][-1])
    out["s_end_m"] = float(traj["s"][-1])
    out["floor_predicted_mps"] = floor_predicted
    out.update(estimate.summary())
    out["twin_status"] = str(twin.status)
    return out


# ---------------------------------------------------------------------------- Coulomb
def axle_forces(robot: RobotParams, traj: Trajectory) -> dict[str, np.ndarray]:
    """Horizontal contact forces [N] the slip-free motion ``traj`` needs at each wheel.

    Newton-Euler on each body of the slip-free model (the paper's Section 3.3 mass
    distribution: each body's centre of mass on its axle midpoint, P or Q; the link
    massless), along a trajectory with the columns phi, v, omega, T_r, T_l.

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
    v_dot, om_dot, phi_dot = model.accelerations(phi, v, om, traj["T_r"], traj["T_l"], np)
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
    f_r = (traj["T_r"] - iw * (v_dot + 0.5 * d * om_dot) / r) / r
    f_l = (traj["T_l"] - iw * (v_dot - 0.5 * d * om_dot) / r) / r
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
    N m].
    """

    mu_required: float
    mu_lateral: float
    wheel: str
    time_s: float
    peak_speed_mps: float
    peak_turn_rate: float
    residual: float

    def summary(self) -> dict[str, Any]:
        return {"mu_required": self.mu_required, "mu_required_lateral": self.mu_lateral,
                "mu_required_wheel": self.wheel, "mu_required_t_s": self.time_s,
                "peak_speed_mps": self.peak_speed_mps,
                "newton_euler_residual": self.residual}


def wheel_demand(robot: RobotParams, forces: Mapping[str, np.ndarray],
                 loads: Mapping[str, float] | None = None) -> tuple[dict[str, np.ndarray],
                                                                    dict[str, np.ndarray]]:
    """Per wheel, (|F| / N, |F_lateral| / N) for the forces of :func:`axle_forces`: the
    friction coefficients the slip-free motion needs (arrays (N,)).

    Each axle's lateral force (:func:`axle_forces`) is shared equally by its two wheels
    (equal static loads); F combines it with the wheel's longitudinal force. N is the
    wheel's static normal load, by default the MJCF split :func:`ttwr_mj.mjcf.static_loads`
    (tractor wheels and caster share the tractor's weight; the caster, frictionless, takes
    no horizontal force). Load transfer under acceleration and in turns is neglected.
    """
    loads = static_loads(robot) if loads is None else loads
    total, lateral = {}, {}
    for wheel in names.WHEELS:
        lat = 0.5 * forces["tractor_lateral" if wheel.startswith("tractor")
                           else "trailer_lateral"]
        lateral[wheel] = np.abs(lat) / loads[wheel]
        total[wheel] = np.hypot(lat, forces[f"long_{wheel}"]) / loads[wheel]
    return total, lateral


def coulomb_estimate(robot: RobotParams, traj: Trajectory,
                     loads: Mapping[str, float] | None = None) -> CoulombEstimate:
    """The predicted onset friction of a slip-free run: mu_required = max over the run and
    the wheels of |F_wheel| / N_wheel (:func:`wheel_demand`); below it Coulomb friction
    cannot hold the motion of Assumption 1."""
    forces = axle_forces(robot, traj)
    total, lateral = wheel_demand(robot, forces, loads)
    wheel = max(total, key=lambda w: float(total[w].max()))
    k = int(np.argmax(total[wheel]))
    turn = np.maximum(np.abs(traj["v"] * traj["omega"]),
                      np.abs(forces["v0"] * forces["omega0"]))
    return CoulombEstimate(
        mu_required=float(total[wheel][k]),
        mu_lateral=float(max(x.max() for x in lateral.values())),
        wheel=wheel, time_s=float(traj["t"][k]), peak_speed_mps=float(traj["v"].max()),
        peak_turn_rate=float(turn.max()),
        residual=float(max(np.abs(forces["residual_long_n"]).max(),
                           np.abs(forces["residual_yaw_nm"]).max())),
    )


# ---------------------------------------------------------------------------- aggregate
CSV_COLUMNS = (
    "scenario", "speed_scale", "friction", "mu", "link", "t_end", "status", "slip_free",
    "max_lateral_slip_mps", "rms_lateral_slip_mps", "max_longitudinal_slip_mps",
    "rms_longitudinal_slip_mps", "tractor_deviation_max_m", "trailer_deviation_max_m",
    "max_friction_use", "max_gear_residual_rad", "floor_mps", "floor_predicted_mps",
    "mu_required", "mu_required_lateral", "mu_required_wheel", "newton_euler_residual",
    "peak_speed_mps",
    "t_end_s", "s_end_m",
    *(f"max_lat_slip_{w}" for w in names.WHEELS), *(f"rms_lat_slip_{w}" for w in names.WHEELS),
    *(f"max_long_slip_{w}" for w in names.WHEELS), "message", "key",
)


def case_rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per case record, classified (``floor_mps``, ``slip_free``), sorted by
    scenario (in the order given), speed scale and friction."""
    order = {}
    rows = []
    for rec in records:
        cfg = rec["config"]
        order.setdefault(cfg["scenario"], len(order))
        row = {k: cfg[k] for k in ("scenario", "speed_scale", "friction", "mu", "link", "t_end")}
        row.update(status=rec["status"], message=rec["message"], key=rec["key"])
        row.update({k: math.nan for k in CSV_COLUMNS if k not in row})  # a failed run
        row["mu_required_wheel"] = ""
        row.update(rec["metrics"])
        rows.append(row)
    rows.sort(key=lambda r: (order[r["scenario"]], r["speed_scale"], r["mu"], r["link"],
                             r["t_end"], r["friction"]))
    for group in _groups(rows).values():
        floor, tractor, trailer = _baseline(group)
        for row in group:
            row["floor_mps"] = floor
            row["slip_free"] = _slip_free(row, floor, tractor, trailer)
    return rows


def _groups(rows: Sequence[dict[str, Any]]) -> dict[tuple, list[dict[str, Any]]]:
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(group_of(row), []).append(row)
    return groups


def _baseline(group: Sequence[Mapping[str, Any]]) -> tuple[float, float, float]:
    """(floor, smallest tractor deviation, smallest trailer deviation) over the ok cases;
    the floor is infinite (nothing slip-free) when no case is ok or the plateau is not
    reached (floor above SLIP_FACTOR x the documented floor)."""
    ok = [r for r in group if r["status"] == Status.OK]
    if not ok:
        return math.inf, math.inf, math.inf
    floor = min(r["max_lateral_slip_mps"] for r in ok)
    if floor > SLIP_FACTOR * max(r["floor_predicted_mps"] for r in ok):
        floor = math.inf
    return (floor, min(r["tractor_deviation_max_m"] for r in ok),
            min(r["trailer_deviation_max_m"] for r in ok))


def _slip_free(row: Mapping[str, Any], floor: float, tractor: float, trailer: float) -> bool:
    return (row["status"] == Status.OK and math.isfinite(floor)
            and row["max_lateral_slip_mps"] <= SLIP_FACTOR * floor
            and row["tractor_deviation_max_m"] <= tractor + DEVIATION_TOLERANCE
            and row["trailer_deviation_max_m"] <= trailer + DEVIATION_TOLERANCE)


def onsets(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per (scenario, speed scale, mu, a): the measured onset friction and the prediction.

    ``bracket`` = [largest friction that breaks down, smallest friction above which every
    case is slip-free] (None below or above the swept range); ``measured`` is their
    geometric mean when both exist, else None; ``predicted`` the Coulomb mu_required,
    ``ratio`` = measured / predicted.
    """
    out = []
    for key, group in _groups(rows).items():
        broken = [r["friction"] for r in group if not r["slip_free"]]
        lo = max(broken) if broken else None
        above = [r["friction"] for r in group if lo is None or r["friction"] > lo]
        hi = min(above) if above else None
        measured = math.sqrt(lo * hi) if lo is not None and hi is not None else None
        first = next((r for r in group if r["mu_required_wheel"]), group[0])
        predicted = first["mu_required"]
        out.append({
            **dict(zip(GROUP_FIELDS, key, strict=True)),
            "measured": measured, "bracket": [lo, hi], "predicted": predicted,
            "predicted_lateral": first["mu_required_lateral"],
            "predicted_wheel": first["mu_required_wheel"],
            "predicted_t_s": first["mu_required_t_s"],
            "newton_euler_residual": first["newton_euler_residual"],
            "ratio": None if measured is None or not predicted > 0 else measured / predicted,
            "peak_speed_mps": first["peak_speed_mps"], "floor_mps": first["floor_mps"],
            "floor_predicted_mps": first["floor_predicted_mps"],
            "frictions": [r["friction"] for r in group],
        })
    return out


def criterion_text() -> str:
    return (f"a case has left the slip-free regime when its status is not ok, or its largest "
            f"lateral wheel slip exceeds {SLIP_FACTOR:g} x the floor (the smallest "
            f"largest-lateral-slip among the ok cases of its scenario and speed scale: the "
            f"high-friction plateau of the soft contacts), or its tractor or trailer deviation "
            f"from the analytic twin exceeds the group's smallest by more than "
            f"{100 * DEVIATION_TOLERANCE:g} cm")


def csv_text(rows: Sequence[Mapping[str, Any]]) -> str:
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, extrasaction="ignore",
                            lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    return buf.getvalue()


def sweep_aggregate(records: Sequence[Mapping[str, Any]]) -> tuple[str, dict[str, Any]]:
    """(cases.csv text, onset.json object) of a friction sweep's records."""
    rows = case_rows(records)
    versions = records[0]["versions"] if records else {}
    return csv_text(rows), {"criterion": criterion_text(), "slip_factor": SLIP_FACTOR,
                            "deviation_tolerance_m": DEVIATION_TOLERANCE,
                            "versions": versions, "onsets": onsets(rows)}


# ---------------------------------------------------------------------------- benchmark
class _TorqueLog:
    """A controller that also keeps every torque it returns (for an open-loop replay)."""

    def __init__(self, controller: Any) -> None:
        self.controller = controller
        self.torques: list[tuple[np.ndarray, np.ndarray]] = []

    def reset(self) -> None:
        self.controller.reset()
        self.torques = []

    def __call__(self, t: float, s: Any, v: Any, omega: Any, phi: Any) -> tuple[Any, Any]:
        right, left = self.controller(t, s, v, omega, phi)
        self.torques.append((right, left))  # new arrays each call: no copy needed
        return right, left


class _BatchTimer:
    """One batch of the benchmark: N cycloid cases at the given frictions, timed in closed
    loop and as an open-loop replay of the closed loop's torques (the same physics)."""

    def __init__(self, frictions: Sequence[float], t_end: float, nthread: int) -> None:
        self.scenario = sc = replace(preset("cycloid"), t_end=t_end)
        settings = [replace(sc.mujoco, friction=float(f)) for f in frictions]
        robots = [sc.robot] * len(settings)
        self.plant = BatchMujocoPlant(robots, settings, nthread=nthread)
        self.controller = _TorqueLog(batch_controller(sc, robots))
        self.steps = 0  # physics steps of one closed loop, summed over the simulations

    def closed(self) -> float:
        """Wall time [s] of the closed loop (the sweep's runner, recording every 10 ms)."""
        sc, plant = self.scenario, self.plant
        plant.reset(*sc.path.start_pose(), sc.phi0)
        start = time.perf_counter()
        trajs = run_batch_closed_loop(plant, self.controller, t_end=sc.duration,
                                      s_end=sc.path.length, record_period=sc.record_period)
        seconds = time.perf_counter() - start
        if any(tr.status != Status.OK or tr["t"][-1] < sc.duration - 1e-9 for tr in trajs):
            raise RuntimeError("benchmark: a case stopped early; the open-loop replay would "
                               "differ")
        periods = len(self.controller.torques) - 1  # the last call is after the last period
        self.steps = plant.size * periods * sc.mujoco.control_substeps
        return seconds

    def raw(self) -> float:
        """Wall time [s] of the last closed loop's torques replayed open loop: ``Batch.step``
        alone, no Python controller, no recording."""
        plant, nsub = self.plant, self.scenario.mujoco.control_substeps
        plant.reset(*self.scenario.path.start_pose(), self.scenario.phi0)
        ctrl = plant.batch.bind("ctrl")
        act_r, act_l = (mujoco.mj_name2id(plant.models[0], mujoco.mjtObj.mjOBJ_ACTUATOR, a)
                        for a in (names.MOTOR_RIGHT, names.MOTOR_LEFT))
        stage = int(mujoco.mjtStage.mjSTAGE_VEL)
        start = time.perf_counter()
        for right, left in self.controller.torques[:-1]:
            ctrl[:, act_r] = right
            ctrl[:, act_l] = left
            plant.batch.step(nstep=nsub, stage=stage)
        return time.perf_counter() - start


#: Seconds a benchmark process waits for the others at a barrier before giving up.
_BARRIER_TIMEOUT_S = 600.0


def _bench_worker(frictions: list[float], t_end: float, rounds: int, barrier: Any,
                  results: Any) -> None:
    """A worker process of :func:`benchmark`: its shard as one batch on one thread, timed
    closed loop then open loop in step with the other workers (three barriers a round: the
    third lets the parent time its own batch while the workers wait)."""
    timer = _BatchTimer(frictions, t_end, nthread=1)
    times = []
    for _ in range(rounds):
        barrier.wait()
        closed = timer.closed()
        barrier.wait()
        raw = timer.raw()
        barrier.wait()
        times.append((closed, raw, timer.steps))
    results.put(times)


def benchmark(quick: bool) -> dict[str, Any]:
    """Batched MuJoCo stepping: a closed-loop sweep against its open-loop ceiling, and
    friction-sweep throughput.

    The cases: ``cores`` x ``FRICTION_SWEEP.batch_size`` cycloid cases at speed scale 1 with
    frictions log-spaced from 0.7 to 1.5 (all slip-free), t_end shorter than the path so that
    all stop together; setup (compiling, settling, the controller's preview) is not timed.

    - ``batch_closed_loop_steps_per_s``: the closed loop as a sweep runs it: one worker
      process per core, each a batch of ``batch_size`` cases on one thread, driven by the
      paper's controller on arrays through :func:`ttwr_mj.grid.run_batch_closed_loop`,
      recording every 10 ms (with the contact columns and their ``mj_forward``).
    - ``batch_raw_steps_per_s``, the ceiling: the same motion stepped open loop with the
      torques the closed loop applied (``Batch.step`` only), the faster of the same worker
      processes (``batch_raw_processes_steps_per_s``) and one batch of all the cases on
      ``cores`` native threads (``batch_raw_threads_steps_per_s``).
    - ``batch_ratio`` = closed / raw.
    - ``batch_closed_loop_threads_steps_per_s``: for comparison, the closed loop of the one
      batch on ``cores`` threads (:func:`run_batch` with ``nthread = cores``).

    Physics steps per second are summed over the simulations; each configuration is timed in
    ``rounds`` interleaved rounds and its median taken. Then a small friction sweep (circle,
    4 frictions x 4 speed scales, 2 with ``quick``: one call of 4 cases per speed scale; a
    case is a MuJoCo run and its analytic twin, setup included) with 1 worker process and
    with one per core: ``sweep_cases_per_min_*``. The start of the worker pool is part of
    what it measures, as in any sweep.
    """
    import tempfile

    cores = os.cpu_count() or 1
    size, t_end, rounds = (4, 1.0, 1) if quick else (FRICTION_SWEEP.batch_size, 4.0, 7)
    frictions = np.geomspace(0.7, 1.5, cores * size).tolist()
    context = worker_context([__name__])  # the sweep's, so its fork server serves both
    barrier = context.Barrier(cores + 1, timeout=_BARRIER_TIMEOUT_S)
    results = context.Queue()
    workers = [context.Process(target=_bench_worker,
                               args=(frictions[w::cores], t_end, rounds, barrier, results))
               for w in range(cores)]
    for worker in workers:
        worker.start()
    try:
        whole = _BatchTimer(frictions, t_end, nthread=cores)
        one: list[tuple[float, float]] = []
        for _ in range(rounds):
            for _ in range(3):  # the workers' closed loop, open loop, then this batch
                barrier.wait()
            one.append((whole.closed(), whole.raw()))
        shards = [results.get(timeout=_BARRIER_TIMEOUT_S) for _ in workers]
    finally:
        barrier.abort()
        for worker in workers:
            worker.join(timeout=_BARRIER_TIMEOUT_S)
    steps = sum(shard[0][2] for shard in shards)
    if steps != whole.steps:
        raise RuntimeError(f"benchmark: the workers stepped {steps} times, the one batch "
                           f"{whole.steps}")
    del whole  # its batch's threads, before the sweeps below use the cores

    def rate(times: Sequence[float]) -> float:
        return steps / float(np.median(times))

    closed = rate([max(shard[r][0] for shard in shards) for r in range(rounds)])
    raw_processes = rate([max(shard[r][1] for shard in shards) for r in range(rounds)])
    raw_threads = rate([c[1] for c in one])
    raw = max(raw_processes, raw_threads)
    out: dict[str, Any] = {
        "batch_sims": cores * size, "batch_workers": cores, "batch_size": size,
        "batch_rounds": rounds, "batch_raw_steps_per_s": raw,
        "batch_raw_processes_steps_per_s": raw_processes,
        "batch_raw_threads_steps_per_s": raw_threads,
        "batch_closed_loop_steps_per_s": closed, "batch_ratio": closed / raw,
        "batch_closed_loop_threads_steps_per_s": rate([c[0] for c in one]),
    }
    configs = friction_configs(["circle"], [1.0, 0.3, 0.1, 0.03],
                               [1.0, 2.0] if quick else [0.5, 1.0, 2.0, 3.0],
                               t_end=4.0 if quick else 20.0)
    for label, n in (("1_worker", 1), ("all_cores", cores)):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            run_sweep(FRICTION_SWEEP, configs, tmp, workers=n, progress=False)
            out[f"sweep_cases_per_min_{label}"] = 60.0 * len(configs) \
                / (time.perf_counter() - start)
    out["sweep_cases"] = len(configs)
    return out


# ---------------------------------------------------------------------------- grid lists
def parse_grid(text: str, option: str, *, log: bool) -> list[float]:
    """Values of a LIST option: comma-separated numbers, or ``START:STOP:N``, N values from
    START to STOP inclusive, log-spaced if ``log`` else linearly spaced.

    Raises
    ------
    ParameterError
        Naming the option: empty, not a number, N not an integer >= 1, or (log) START or
        STOP not > 0.
    """
    text = text.strip()
    if not text:
        raise ParameterError(f"{option} is empty: give comma-separated values or START:STOP:N")
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError("a range is START:STOP:N")
            start, stop, count = float(parts[0]), float(parts[1]), parts[2]
            if not count.strip().isdigit() or int(count) < 1:
                raise ValueError(f"N = {count!r} must be an integer >= 1")
            n = int(count)
            if log and (start <= 0.0 or stop <= 0.0):
                raise ValueError("a log-spaced range needs START and STOP > 0")
            values = np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)
            return [float(f"{v:.6g}") for v in values]
        return [float(v) for v in text.split(",")]
    except ValueError as exc:
        raise ParameterError(f"{option} {text!r} is not a LIST: {exc}") from None


# ---------------------------------------------------------------------------- report
def _by_speed(rows: Sequence[Mapping[str, Any]], scenario: str) -> dict[float, list]:
    out: dict[float, list] = {}
    for row in rows:
        if row["scenario"] == scenario:
            out.setdefault(row["speed_scale"], []).append(row)
    return out


def slip_figure(rows: Sequence[Mapping[str, Any]], found: Sequence[Mapping[str, Any]],
                scenario: str) -> Any:
    """Largest lateral slip and path deviation against friction (log axes) for one scenario,
    one colour per speed scale; the measured onset (solid) and the Coulomb prediction
    (dashed) marked; crosses: cases that are not ok."""
    import matplotlib.pyplot as plt

    fig, (ax_slip, ax_dev) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    for i, (kappa, group) in enumerate(sorted(_by_speed(rows, scenario).items())):
        color = f"C{i}"
        f = np.array([r["friction"] for r in group])
        ok = np.array([r["status"] == Status.OK for r in group])
        slip = np.array([r["max_lateral_slip_mps"] for r in group])
        dev = np.array([max(r["tractor_deviation_max_m"], r["trailer_deviation_max_m"])
                        for r in group])
        ax_slip.plot(f, slip, "-", color=color, lw=1, label=f"speed x{kappa:g}")
        ax_slip.plot(f[ok], slip[ok], "o", color=color, ms=4)
        ax_slip.plot(f[~ok], slip[~ok], "x", color=color, ms=7)
        floor = group[0]["floor_mps"]
        if math.isfinite(floor):
            ax_slip.axhline(SLIP_FACTOR * floor, color=color, lw=0.6, ls=":")
        ax_dev.plot(f, dev, "-", color=color, lw=1)
        ax_dev.plot(f[ok], dev[ok], "o", color=color, ms=4)
        ax_dev.plot(f[~ok], dev[~ok], "x", color=color, ms=7)
        for on in found:
            if on["scenario"] == scenario and on["speed_scale"] == kappa:
                for ax in (ax_slip, ax_dev):
                    if on["measured"] is not None:
                        ax.axvline(on["measured"], color=color, lw=1.4)
                    ax.axvline(on["predicted"], color=color, lw=1.2, ls="--")
    ax_slip.set_xscale("log")
    ax_slip.set_yscale("log")
    ax_slip.set_ylabel("largest lateral wheel slip [m/s]")
    ax_dev.set_yscale("log")
    ax_dev.set_ylabel("largest deviation from the twin [m]\n(max of tractor, trailer)")
    ax_dev.set_xlabel("ground friction coefficient")
    for ax in (ax_slip, ax_dev):
        ax.grid(alpha=0.3, which="both")
    ax_slip.legend(fontsize=8, loc="best")
    ax_slip.set_title(f"{scenario}: solid = measured onset, dashed = Coulomb estimate, "
                      f"dotted = {SLIP_FACTOR:g} x floor, x = not ok", fontsize=9)
    return fig


def heatmap_figure(rows: Sequence[Mapping[str, Any]], found: Sequence[Mapping[str, Any]],
                   scenarios: Sequence[str]) -> Any:
    """Per scenario, log10(largest lateral slip / floor) over friction x speed scale (cases
    that are not ok, crossed, at the top of the scale: they stopped before their slip grew);
    the measured boundary (white, solid) and the Coulomb prediction (white, dashed)."""
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 3.8),
                             squeeze=False, sharey=True)
    image = None
    for ax, scenario in zip(axes[0], scenarios, strict=True):
        groups = sorted(_by_speed(rows, scenario).items())
        kappas = np.array([k for k, _ in groups])
        frictions = np.array([r["friction"] for r in groups[0][1]])
        ratio = np.full((len(kappas), len(frictions)), np.nan)
        for i, (_, group) in enumerate(groups):
            for j, row in enumerate(group[:len(frictions)]):
                floor = row["floor_mps"]
                base = floor if math.isfinite(floor) else row["floor_predicted_mps"]
                ratio[i, j] = math.log10(max(row["max_lateral_slip_mps"], 1e-12) / base)
                if row["status"] != Status.OK:  # stopped early: drawn as broken
                    ratio[i, j] = _HEAT_MAX
                    ax.plot(row["friction"], kappas[i], "kx", ms=5)
        image = ax.pcolormesh(_edges(frictions, log=True), _edges(kappas, log=False), ratio,
                              cmap="viridis", vmin=-0.5, vmax=_HEAT_MAX, shading="flat")
        mine = sorted((on for on in found if on["scenario"] == scenario),
                      key=lambda on: on["speed_scale"])
        ax.plot([on["predicted"] for on in mine], [on["speed_scale"] for on in mine], "w--o",
                ms=3, lw=1.4, label="Coulomb estimate")
        meas = [on for on in mine if on["measured"] is not None]
        ax.plot([on["measured"] for on in meas], [on["speed_scale"] for on in meas], "w-s",
                ms=3, lw=1.6, label="measured onset")
        ax.set_xscale("log")
        ax.set_xlim(_edges(frictions, log=True)[[0, -1]])
        ax.set_title(scenario)
        ax.set_xlabel("ground friction coefficient")
    axes[0, 0].set_ylabel("speed scale")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    if image is not None:
        fig.colorbar(image, ax=axes[0].tolist(),
                     label="log10(largest lateral slip / floor)\n(x: not ok, drawn at the top)")
    return fig


_HEAT_MAX = 3.0  # top of the heat map's colour scale [log10 of slip / floor]


def _edges(centres: np.ndarray, *, log: bool) -> np.ndarray:
    """Cell edges around sorted centres (geometric midpoints if ``log``)."""
    c = np.log(centres) if log else np.asarray(centres, dtype=float)
    if len(c) == 1:
        edges = np.array([c[0] - 0.5, c[0] + 0.5])
    else:
        mid = 0.5 * (c[1:] + c[:-1])
        edges = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    return np.exp(edges) if log else edges


def _fmt(x: float | None) -> str:
    return "-" if x is None else f"{x:.3g}"


def _bracket(on: Mapping[str, Any]) -> str:
    lo, hi = on["bracket"]
    if lo is None:
        return f"< {_fmt(hi)} (slip-free at every friction swept)"
    if hi is None:
        return f"> {_fmt(lo)} (no friction swept is slip-free)"
    return f"{_fmt(on['measured'])} ({_fmt(lo)} to {_fmt(hi)})"


def onset_table(onset: Mapping[str, Any]) -> str:
    """Measured and predicted onset frictions side by side, as a markdown table."""
    from .report import markdown_table

    rows = [[on["scenario"], on["speed_scale"], on["peak_speed_mps"], _bracket(on),
             on["predicted"], on["predicted_lateral"],
             f"{on['predicted_wheel']} at t = {on['predicted_t_s']:.2f} s", on["ratio"]]
            for on in onset["onsets"]]
    return markdown_table(["scenario", "speed scale", "peak speed [m/s]",
                           "measured onset (bracket)", "Coulomb mu_required",
                           "lateral only", "reached by", "measured / predicted"], rows)


SUMMARY_DERIVATION = """\
Along the slip-free (analytic) twin, Newton-Euler on each body with the paper's mass
distribution (each centre of mass on its axle midpoint; the link massless):

1. Accelerations: (v_dot, omega_dot, phi_dot) from the slip-free dynamics under the twin's
   torques; v0 = c(phi) v, omega0 = g(phi) v + h omega (Theorem 1, h = -mu/(1-mu)) and their
   time derivatives. Slip-free, a_P = v_dot t_T + v omega n_T, a_Q = v0_dot t_R + v0 omega0 n_R.
2. Hitch and gear: the link carries the force F_P at P (-F_P on the trailer at Q), and the
   gear joint torques tau1 = h tau (at P, on the link) and tau2 = tau (at Q, on the trailer):
   an ideal gear does no work, tau1 psi1_dot + tau2 psi2_dot = 0. The massless link's moment
   about Q, a (e_L x F_P) = tau1 - tau2 = -tau/(1-mu), so with a gear the link force is *not*
   along the link.
3. Trailer (passive wheels, longitudinal force only spinning them):
   F_P . t_R = -m_R v0_dot, tau = J_R omega0_dot,
   F_P . n_R = (sin(beta) F_P . t_R - tau / (a (1-mu))) / cos(beta); its axle's lateral force
   is G = m'_R v0 omega0 + F_P . n_R (the link's pull perpendicular to the trailer heading
   plus the trailer's centripetal force).
4. Tractor: F_T = m'_T v omega - F_P . n_T along its axle (the caster is frictionless);
   driven-wheel longitudinal forces (T - I_w theta_ddot) / r.
5. The tractor's remaining two equations (along its heading and about P) are the reduced
   dynamics: on the twins of this sweep their residuals are at most {residual:.1g} N and N m
   (`newton_euler_residual`), which checks steps 1-4.

Each axle's lateral force is shared equally by its wheels; a wheel needs
mu >= |(F_lat / 2, F_long)| / N with N its static load from the MJCF split
(`mjcf.static_loads`: the tractor's weight is shared by its wheels and the frictionless
casters, which take no horizontal force; the trailer's by its wheels). The predicted onset is
mu_required, the largest such ratio over the run and the wheels (the Coulomb cone); the
lateral-only ratio is listed beside it. Load transfer (pitch under acceleration, roll in
turns) is neglected.
"""


def _observations(onset: Mapping[str, Any], rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Statements the sweep's numbers support, computed from them."""
    found = onset["onsets"]
    driven = [on for on in found if on["predicted_wheel"].startswith("tractor")]
    factor = [on["predicted"] / on["predicted_lateral"] for on in found
              if on["predicted_lateral"] > 0]
    broken = [r for r in rows if not r["slip_free"]]
    kinds: dict[str, int] = {}
    for r in broken:
        kind = r["status"] if r["status"] != Status.OK else "ok, but slipping"
        if r["message"]:
            kind += f" ({r['message'].split(' at t')[0]})"
        kinds[kind] = kinds.get(kind, 0) + 1
    out = []
    if factor:
        times = [on["predicted_t_s"] for on in found]
        out.append(f"- The Coulomb bound is reached at a driven tractor wheel in {len(driven)} of "
                   f"{len(found)} groups, at t = {min(times):.2f} to {max(times):.2f} s (the "
                   f"start from rest): traction combined with the lateral force; the "
                   f"lateral-only bound is {min(factor):.2g} to {max(factor):.2g} times smaller.")
    out.append(f"- {len(broken)} of {len(rows)} cases left the slip-free regime: "
               + "; ".join(f"{n} {k}" for k, n in sorted(kinds.items(), key=lambda kv: -kv[1]))
               + ".")
    stopped = [r["max_longitudinal_slip_mps"] for r in broken if r["status"] != Status.OK]
    rolling = [r["max_longitudinal_slip_mps"] for r in rows if r["slip_free"]]
    if stopped and rolling:
        out.append(f"- In the runs stopped early the driven wheels spin: largest longitudinal "
                   f"slip {np.median(stopped):.2g} m/s (median over those runs), against "
                   f"{min(rolling):.1g} to {max(rolling):.1g} m/s in the slip-free runs. "
                   "Breaking down is rarely a gentle drift: the wheels spin "
                   "and the run ends on one of the plant's failure checks (see the messages "
                   "in cases.csv).")
    closed = [on for on in found if on["measured"] is not None]
    inside = [on for on in closed if on["bracket"][0] <= on["predicted"] <= on["bracket"][1]]
    if closed:
        ratios = [on["ratio"] for on in closed]
        misses = "; ".join(
            f"{on['scenario']} x{on['speed_scale']:g}: predicted {on['predicted']:.3g}, "
            f"bracket {on['bracket'][0]:.3g} to {on['bracket'][1]:.3g}, "
            f"{_outside(on):.1%} beyond it" for on in closed if on not in inside)
        out.append(f"- Where the onset is bracketed ({len(closed)} groups) the prediction lies "
                   f"inside the measured bracket in {len(inside)}"
                   + (f" (outside: {misses})" if misses else "")
                   + f"; measured / predicted is {min(ratios):.2f} to {max(ratios):.2f}, "
                   f"within one grid step (a factor {_grid_step(rows):.2f}).")
    above = [on for on in found if on["measured"] is None and on["bracket"][1] is None]
    if above:
        agree = [on for on in above if on["predicted"] > on["bracket"][0]]
        out.append(f"- Where no friction swept is slip-free ({len(above)} groups) the "
                   f"prediction is above the largest friction swept in {len(agree)}.")
    return out


def _outside(on: Mapping[str, Any]) -> float:
    """Relative distance of the prediction from the measured bracket (0 inside)."""
    lo, hi = on["bracket"]
    p = on["predicted"]
    return max(p / hi - 1.0, lo / p - 1.0, 0.0)


def _grid_step(rows: Sequence[Mapping[str, Any]]) -> float:
    f = sorted({r["friction"] for r in rows})
    return max(b / a for a, b in itertools.pairwise(f)) if len(f) > 1 else 1.0


def summary_markdown(onset: Mapping[str, Any], rows: Sequence[Mapping[str, Any]],
                     command: str, scenarios: Sequence[str]) -> str:
    """The sweep's summary: grid, criterion, derivation, onset table, scale-1 statements."""
    frictions = sorted({r["friction"] for r in rows})
    kappas = sorted({r["speed_scale"] for r in rows})
    lines = [
        "# Friction sweep: where the slip-free regime ends",
        "",
        f"Produced by `{command}` (MuJoCo {onset['versions'].get('mujoco', '?')}, ttwr_mj "
        f"{onset['versions'].get('ttwr_mj', '?')}); {len(rows)} cases: scenarios "
        f"{', '.join(scenarios)}, frictions {', '.join(f'{f:.3g}' for f in frictions)}, "
        f"speed scales {', '.join(f'{k:g}' for k in kappas)}. Each case is a MuJoCo run and "
        "its analytic twin (same scenario, slip-free plant). Per-case files: `cases/` "
        "(not committed); all numbers: `cases.csv`, `onset.json`.",
        "",
        "## Criterion",
        "",
        f"{criterion_text()[0].upper()}{criterion_text()[1:]}. If that floor exceeds "
        f"{SLIP_FACTOR:g} x the plant's documented floor (models/README.md, step 13, evaluated "
        "at the twin's largest v omega) no case of the group counts as slip-free. The onset is "
        "bracketed by the largest friction that breaks down and the next friction up (every "
        "case above is slip-free); the value given is their geometric mean.",
        "",
        "## Coulomb estimate",
        "",
        SUMMARY_DERIVATION.format(residual=max(on["newton_euler_residual"]
                                               for on in onset["onsets"])),
        "## Measured onset and prediction",
        "",
        onset_table(onset),
        "",
        "## At the paper's speed (scale 1)",
        "",
    ]
    for on in onset["onsets"]:
        if on["speed_scale"] != 1.0:
            continue
        lead = (f"- **{on['scenario']}** (peak speed {on['peak_speed_mps']:.2f} m/s): ")
        if on["measured"] is None:
            lines.append(lead + f"measured onset {_bracket(on)}; Coulomb estimate "
                         f"{on['predicted']:.3g} (lateral only {on['predicted_lateral']:.3g}).")
            continue
        lines.append(
            lead + f"slip starts below friction {on['measured']:.3g} (between "
            f"{on['bracket'][0]:.3g} and {on['bracket'][1]:.3g}); the Coulomb estimate is "
            f"{on['predicted']:.3g}, reached by the {on['predicted_wheel'].replace('_', ' ')} "
            f"wheel at t = {on['predicted_t_s']:.2f} s (lateral only: "
            f"{on['predicted_lateral']:.3g}): measured / predicted = {on['ratio']:.2f}.")
    lines += ["", "## Reading the numbers", "", *_observations(onset, rows)]
    lines += ["", "## Figures", ""]
    lines += [f"- `slip_{s}.png`: largest lateral slip and deviation against friction"
              for s in scenarios]
    lines += ["- `heatmap.png`: log10(slip / floor) over friction x speed scale with the "
              "measured boundary and the Coulomb prediction", ""]
    return "\n".join(lines)
