"""Where the slip-free regime of Assumption 1 ends, computed: the cases of a friction x
speed sweep on MuJoCo and the numbers each case reports.

A case is one paper scenario (``cycloid``, ``polynomial``, ``circle``, or a scenario file) at
a speed scale kappa (:attr:`Scenario.speed_scale`) with a ground friction coefficient
(optionally with mu and the link length a overridden). It runs on the MuJoCo plant, batched
with the other frictions of its scenario and speed scale (:func:`ttwr_mj.sim.run.run_batch`),
and is compared with its *analytic twin*: the same scenario on the slip-free plant, recorded
every control period, which also gives the Coulomb estimate of the onset
(:func:`ttwr_mj.core.coulomb.coulomb_estimate`) and the predicted slip floor. The verdicts
(slip-free or not, the onset) are :mod:`ttwr_mj.studies.friction.onset`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ttwr_mj.core.coulomb import CoulombEstimate, coulomb_estimate
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import contact_metrics, deviation
from ttwr_mj.core.params import WHEELS
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.plants.mujoco.mjcf import build_model, slip_floor, static_loads
from ttwr_mj.sim.config import named_scenario
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.sim.sweep import Outcome, Sweep, deadline

#: The default grid of ``ttwr-mj sweep``.
DEFAULT_FRICTIONS = tuple(float(f"{f:.4g}") for f in np.geomspace(0.01, 1.5, 18))
DEFAULT_SPEED_SCALES = (0.5, 1.0, 2.0, 3.0)
#: Cases that differ only in friction share these and run as one MuJoCo batch.
GROUP_FIELDS = ("scenario", "speed_scale", "mu", "link", "t_end")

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
    sc = named_scenario(scenario)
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
    estimate = coulomb_estimate(first.robot, twin, static_loads(first.robot))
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
    for wheel in WHEELS:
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
