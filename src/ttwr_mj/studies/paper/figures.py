"""The data of the paper's figures (Fig. 3-9) and of the checks made before calling anything
a disagreement.

Every ``*_figure`` function runs the closed loops behind one figure of the paper on the
plants named in ``engines`` (the slip-free analytic plant always; MuJoCo where it works) and
returns a JSON-ready dict (lists and floats only, paths thinned to at most
:data:`~ttwr_mj.studies.paper.measures.MAX_POINTS` points): the figures
(:mod:`~ttwr_mj.studies.paper.plots`), ``results/paper/*.json`` and the table of
``REPRODUCTION.md`` (:mod:`~ttwr_mj.studies.paper.claims`,
:mod:`~ttwr_mj.studies.paper.report`) are all drawn from these dicts, so they show the same
numbers. No plotting here.

Columns (:data:`COLUMNS`): the slip-free analytic plant and MuJoCo with the paper's ideal
torque sources, and MuJoCo with the default DC-motor drives (``mujoco_motor``): every run of
a column uses its engine and actuator (:func:`run_on`); the analytic-only computations (the
grids, the checks) use ideal actuators.

Conventions (those of the package): phi = theta - theta0, beta = mu phi, the trailer starts
straight behind the tractor on the start tangent (phi(0) = 0); J_r (Eq. 38) is
:func:`ttwr_mj.core.metrics.j_r` over the x range both the target and the trailer cover,
unless stated ("paper window": :func:`paper_window_jr`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from ttwr_mj.core.metrics import JR_STEP, j_r, speed_error
from ttwr_mj.core.model import SlipFreeModel
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.trajectory import FAILURES, Status, Trajectory
from ttwr_mj.plants.analytic import rk4_step
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.engines import ANALYTIC, MUJOCO, get
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.optimal import circle_mu, optimal_mu, trailer_error, trailer_error_at, with_mu
from ttwr_mj.studies.paper.measures import (
    floats,
    mu_key,
    run_summary,
    target_xy,
    thin,
    xy_points,
    yaw_rate_error,
)
from ttwr_mj.studies.paper.past_onset import PAPER_MEMBERS, tracking_ensemble, tracking_summary
from ttwr_mj.studies.verdicts import PAST_ONSET

#: The columns of the reproduction: (engine, actuator) of each.
COLUMNS = {"analytic": ("analytic", "ideal"), "mujoco": ("mujoco", "ideal"),
           "mujoco_motor": ("mujoco", "motor")}
ENGINES = tuple(COLUMNS)
#: Statuses whose runs give no numbers to judge a claim by: the failures, and a stop at the
#: slip-free model's singularity. The physical regimes (lost, slipped, ...) are results.
NO_RESULT = frozenset({*FAILURES, Status.JACKKNIFED})
#: mu of the trailer paths of Fig. 5 (a = 0.2 m) and Fig. 6 (a = 0.4 m).
FIG5_MU = (0.0, 0.8, -4.0, -8.0)
FIG6_MU = (0.0, 0.8, -4.0, -5.6)
#: mu of the J_r scan of Fig. 8(a) (polynomial, a = 1 m): -1 to 0.9 by 0.05.
FIG8_MU = tuple(round(-1.0 + 0.05 * i, 10) for i in range(39))
#: Link lengths [m] of Fig. 7 at which the grid optimum is refined by :func:`optimal_mu`.
FIG7_REFINE = (0.2, 0.4, 0.6, 0.8)
#: The best mu the paper reports: (scenario, link length [m]) -> mu (Sections 6.1-6.3).
PAPER_BEST_MU: dict[tuple[str, float], float] = {
    ("cycloid", 0.4): -5.6,  # Section 6.1, Fig. 6(b)
    ("polynomial", 1.0): 0.6,  # Section 6.2, Fig. 8(a)
    ("circle", 1.0): 0.5,  # Section 6.3, Fig. 9(b) (any a < R)
}
#: N of Eq. 38 in the paper: x_k = k h, k = 1..N, h = 1e-4 m (Sections 6.1 and 6.2).
PAPER_JR_N = {"cycloid": 62_000, "polynomial": 100_000}

#: The (mu, a) grid of Fig. 7: mu in [-8, 0.8] by 0.2 (45 values), a in [0.2, 0.8] m by 0.02
#: m (31 values). It holds the values of Fig. 5 and 6 (mu = 0, 0.8, -4, -5.6, -8; a = 0.2, 0.4).
FIG7_MU = tuple(round(-8.0 + 0.2 * i, 10) for i in range(45))
FIG7_LINK = tuple(round(0.2 + 0.02 * i, 10) for i in range(31))


def ideal(name: str) -> Scenario:
    """The paper's scenario ``name`` with its ideal torque sources."""
    return replace(preset(name), actuator="ideal")


def on_column(scenario: Scenario, column: str) -> tuple[Scenario, str]:
    """(``scenario`` with the actuator of ``column``, the column's engine)."""
    engine, actuator = COLUMNS[column]
    return replace(scenario, actuator=actuator), engine


def slip_free(column: str) -> bool:
    """Whether the plant of ``column`` is the slip-free model (its engine's capabilities)."""
    return get(COLUMNS[column][0]).capabilities.slip_free


def run_on(scenario: Scenario, column: str) -> Trajectory:
    """One run of ``scenario`` on the engine and with the actuator of ``column``."""
    sc, engine = on_column(scenario, column)
    return run_scenario(sc, engine)


def paper_mu(scenario: str, link: float) -> float | None:
    """The best mu the paper reports for ``scenario`` at link length ``link`` [m], if any
    (on the circle, 0.5 for every link; see :func:`ttwr_mj.studies.optimal.circle_mu`)."""
    if scenario == "circle":
        return PAPER_BEST_MU[("circle", 1.0)]
    return PAPER_BEST_MU.get((scenario, round(float(link), 6)))


def mujoco_status(probe_time: float = 1.0) -> dict[str, Any]:
    """Whether the MuJoCo plant imports and drives the cycloid for ``probe_time`` [s].

    Returns ``{"available": bool, "reason": str}``; the reason says what failed.
    """
    try:
        import ttwr_mj.plants.mujoco.plant  # noqa: F401
    except Exception as exc:  # any import failure means: no MuJoCo plant
        return {"available": False,
                "reason": f"ttwr_mj.plants.mujoco.plant does not import: {exc!r}"}
    sc = replace(ideal("cycloid"), t_end=probe_time)
    try:
        traj = run_scenario(sc, MUJOCO.name)
    except Exception as exc:  # a plant that raises is not working either
        return {"available": False, "reason": f"the MuJoCo probe run raised {exc!r}"}
    if traj.status in FAILURES:
        return {"available": False,
                "reason": f"the MuJoCo probe run (cycloid, {probe_time:g} s) ended "
                          f"'{traj.status}': {traj.message}"}
    return {"available": True, "reason": f"probe run (cycloid, {probe_time:g} s) ok"}



def grid_robots(base: RobotParams, mus: Sequence[float],
                links: Sequence[float]) -> list[RobotParams]:
    """``base`` with every (a, mu) of the grid, a-major: case i * len(mus) + j has
    a = links[i] [m], mu = mus[j]."""
    return [replace(base, link_length=float(a), mu=float(m)) for a in links for m in mus]


# -- Fig. 3 and 4: dynamic versus static target under a disturbance -----------------------


def tracking_figure(disturbance: str, engines: Sequence[str] = ("analytic",),
                    members: int = PAPER_MEMBERS) -> dict:
    """Fig. 3 (``"d1"``) or Fig. 4 (``"d2"``): the cycloid run with the dynamic target
    (Eq. 36) and with the static target (Eq. 35) under the disturbance of Eq. 37.

    ``runs[engine][target]`` holds the measures of
    :func:`~ttwr_mj.studies.paper.past_onset.tracking_summary`, the thinned series ``t``,
    ``yaw_error`` (:func:`yaw_rate_error`), ``speed_error`` and the tractor path ``tractor``;
    where a run with contacts ended past the onset
    (:data:`~ttwr_mj.studies.verdicts.PAST_ONSET`), also its ``ensemble`` of
    ``members`` runs from perturbed starts
    (:func:`~ttwr_mj.studies.paper.past_onset.tracking_ensemble`).
    """
    base = replace(ideal("cycloid"), disturbance=disturbance)
    out: dict[str, Any] = {"disturbance": disturbance, "path": target_xy(base.path),
                           "runs": {}}
    for engine in engines:
        runs = {}
        for target in ("dynamic", "static"):
            sc, plant = on_column(replace(base, target=target), engine)
            traj = run_scenario(sc, plant)
            keep = thin(len(traj))
            summary = {**tracking_summary(sc, traj),
                       "t": floats(traj["t"][keep]),
                       "yaw_error": floats(yaw_rate_error(sc.path, sc.speed_target,
                                                          traj)[keep]),
                       "speed_error": floats(speed_error(sc.speed_target, traj)[keep]),
                       "tractor": xy_points(traj, "x", "y")}
            if not slip_free(engine) and traj.status in PAST_ONSET:
                summary["ensemble"] = tracking_ensemble(
                    sc, plant, {"figure": f"tracking {disturbance}", "column": engine,
                                "target": target}, members)
            runs[target] = summary
        out["runs"][engine] = runs
    return out


# -- Fig. 5 and 6: trailer paths on the cycloid for several mu -----------------------------


def trailer_paths_figure(link: float, mus: Sequence[float],
                         engines: Sequence[str] = ("analytic",)) -> dict:
    """Fig. 5 (a = 0.2 m) or Fig. 6 (a = 0.4 m): the cycloid run for each mu of ``mus``.

    ``runs[engine][f"{mu:g}"]`` is :func:`run_summary` plus the trailer path ``trailer`` and
    the tractor path ``tractor``. The slip-free runs are one vectorised batch.
    """
    base = ideal("cycloid")
    base = replace(base, robot=replace(base.robot, link_length=float(link)))
    out: dict[str, Any] = {"link_m": float(link), "mus": [float(m) for m in mus],
                           "path": target_xy(base.path), "runs": {}}
    for engine in engines:
        if slip_free(engine):
            trajs = run_batch([with_mu(base, m) for m in mus])
        else:
            trajs = [run_on(with_mu(base, m), engine) for m in mus]
        out["runs"][engine] = {
            mu_key(m): {**run_summary(base.path, tr), "trailer": xy_points(tr, "x0", "y0"),
                         "tractor": xy_points(tr, "x", "y")}
            for m, tr in zip(mus, trajs, strict=True)}
    return out


# -- Fig. 7: J_r over (mu, a) --------------------------------------------------------------


def cycloid_y(x: np.ndarray) -> np.ndarray:
    """y [m] of the cycloid of Eq. 34 (c1 = 1) at abscissae x in [0, 2 pi] [m], the arch
    x = u - sin u, y = 1 - cos u for u in [0, 2 pi]: the paper's target y^ of Eq. 38, which
    continues the curve before its start (u < pi/4) down to the cusp at the origin."""
    u = np.linspace(0.0, 2.0 * math.pi, 200_001)
    return np.interp(x, u - np.sin(u), 1.0 - np.cos(u))


def paper_window_jr(target_y: Callable[[np.ndarray], np.ndarray], traj: Trajectory,
                    n: int, step: float = JR_STEP) -> float:
    """J_r as Eq. 38 writes it: sum over x_k = k h, k = 1..n, of (y_r(x_k) - y^(x_k))^2
    [m^2], whatever part of that window the trailer's path covers.

    y^ is ``target_y``; the trailer's path y_r(x) is extended beyond its first and last
    samples along its heading there (theta0). NaN if the run failed or stopped at the
    singularity, or the trailer's x does not increase monotonically.
    """
    px, py, th0 = traj["x0"], traj["y0"], traj["theta0"]
    if traj.status in NO_RESULT or len(px) < 2 or np.any(np.diff(px) <= 0.0):
        return float("nan")
    xs = np.arange(1, n + 1) * step
    y = np.interp(xs, px, py)
    before, after = xs < px[0], xs > px[-1]
    y[before] = py[0] + np.tan(th0[0]) * (xs[before] - px[0])
    y[after] = py[-1] + np.tan(th0[-1]) * (xs[after] - px[-1])
    return float(np.sum((y - target_y(xs)) ** 2))


def grid_minimum(mus: np.ndarray, errors: np.ndarray) -> tuple[float, float]:
    """(mu, error) at the minimum of errors(mu) sampled on increasing ``mus``: the vertex
    of the parabola through the smallest sample and its two neighbours, or the smallest
    sample itself at the end of the range. NaN samples (failed runs) are ignored; (nan, nan)
    if all are NaN."""
    finite = np.isfinite(errors)
    if not finite.any():
        return float("nan"), float("nan")
    i = int(np.nanargmin(np.where(finite, errors, np.nan)))
    if i == 0 or i == len(mus) - 1 or not finite[i - 1] or not finite[i + 1]:
        return float(mus[i]), float(errors[i])
    x0, x1, x2 = mus[i - 1:i + 2]
    y0, y1, y2 = errors[i - 1:i + 2]
    # Vertex of the interpolating parabola (divided differences).
    d01, d12 = (y1 - y0) / (x1 - x0), (y2 - y1) / (x2 - x1)
    curv = (d12 - d01) / (x2 - x0)
    if curv <= 0.0:
        return float(mus[i]), float(errors[i])
    x = 0.5 * (x0 + x1) - d01 / (2.0 * curv)
    y = y0 + d01 * (x - x0) + curv * (x - x0) * (x - x1)
    return float(x), float(y)


def jr_grid_figure(mus: Sequence[float] = FIG7_MU, links: Sequence[float] = FIG7_LINK,
                   refine: Sequence[float] = FIG7_REFINE,
                   engines: Sequence[str] = ("analytic",)) -> dict:
    """Fig. 7: J_r of the trailer on the cycloid over the grid mu x a, one vectorised run.

    Returns the grid ``jr_m2`` (ours), ``jr_paper_window_m2`` (:func:`paper_window_jr`,
    N = 62000), ``rms_m`` (trailer cross-track RMS), each (len(links), len(mus)) with NaN
    where a run failed, ``status``; per a the grid minimum of each (``best_*``,
    :func:`grid_minimum`); and for each a of ``refine`` the optimum of
    :func:`~ttwr_mj.studies.optimal.optimal_mu` (J_r) with, where the paper gives a best mu, the
    J_r of both on every engine of ``engines``.
    """
    sc = ideal("cycloid")
    mus_a, links_a = np.asarray(mus, dtype=float), np.asarray(links, dtype=float)
    trajs = run_batch([replace(sc, robot=r) for r in grid_robots(sc.robot, mus_a, links_a)])
    shape = (len(links_a), len(mus_a))

    def grid(score: Callable[[Trajectory], float]) -> np.ndarray:
        values = np.array([score(tr) for tr in trajs], dtype=float).reshape(shape)
        return np.where(np.isfinite(values), values, np.nan)

    grids = {
        "jr_m2": grid(lambda tr: trailer_error(sc.path, tr, "jr")),
        "jr_paper_window_m2": grid(
            lambda tr: paper_window_jr(cycloid_y, tr, PAPER_JR_N["cycloid"])),
        "rms_m": grid(lambda tr: trailer_error(sc.path, tr, "rms")),
    }
    status = np.array([str(tr.status) for tr in trajs]).reshape(shape)
    out: dict[str, Any] = {"mus": floats(mus_a), "links_m": floats(links_a),
                           "status": status.tolist()}
    for name, values in grids.items():
        out[name] = [[None if math.isnan(v) else float(v) for v in row] for row in values]
        best = [grid_minimum(mus_a, row) for row in values]
        out[f"best_mu_{name}"] = [b[0] for b in best]
        out[f"best_{name}"] = [b[1] for b in best]
    out["refined"] = [optimum_check(replace(sc, robot=replace(sc.robot, link_length=a)),
                                    "jr", engines) for a in refine]
    return out


def optimum_check(scenario: Scenario, metric: str = "jr",
                  engines: Sequence[str] = ("analytic",), scan: Sequence[float] | None = None,
                  ) -> dict:
    """:func:`~ttwr_mj.studies.optimal.optimal_mu` on the analytic plant, then the error at that mu
    and at the paper's best mu (where it gives one) on each engine.

    Returns ``{"link_m", "metric", "mu_opt", "error_opt", "evaluations", "mu_paper",
    "errors": {engine: {"opt": float, "paper": float | None}}}``.
    """
    link = scenario.robot.link_length
    opt = optimal_mu(scenario, metric, scan=scan)
    mu_paper = paper_mu(scenario.name, link)
    errors: dict[str, dict[str, float | None]] = {}
    for engine in engines:
        sc, plant = on_column(scenario, engine)
        at_opt = opt.error if slip_free(engine) else \
            trailer_error_at(sc, opt.mu, metric, plant)
        at_paper = None if mu_paper is None else \
            trailer_error_at(sc, mu_paper, metric, plant)
        errors[engine] = {"opt": at_opt, "paper": at_paper}
    return {"scenario": scenario.name, "link_m": link, "metric": metric, "mu_opt": opt.mu,
            "error_opt": opt.error, "evaluations": opt.evaluations, "mu_paper": mu_paper,
            "errors": errors}


# -- Fig. 8: the polynomial ----------------------------------------------------------------


def polynomial_figure(mus: Sequence[float] = FIG8_MU,
                      engines: Sequence[str] = ("analytic",)) -> dict:
    """Fig. 8: the polynomial y = 0.3 x^2 - 0.02 x^3 at a = 1 m.

    ``scan`` holds J_r (ours and the paper's window, N = 100000), the RMS cross-track and
    the status for each mu of ``mus`` (one vectorised run) with their grid minima;
    ``optimum`` is :func:`optimum_check` (J_r, refined from a scan of about 10 of ``mus``);
    ``runs[engine]`` holds the runs
    for mu = 0, the optimum and the paper's 0.6 (summary, tractor and trailer paths).
    """
    sc = ideal("polynomial")
    mus_a = np.asarray(mus, dtype=float)
    trajs = run_batch([with_mu(sc, m) for m in mus_a])

    def scores(score: Callable[[Trajectory], float]) -> np.ndarray:
        values = np.array([score(tr) for tr in trajs], dtype=float)
        return np.where(np.isfinite(values), values, np.nan)

    columns = {
        "jr_m2": scores(lambda tr: trailer_error(sc.path, tr, "jr")),
        "jr_paper_window_m2": scores(
            lambda tr: paper_window_jr(sc.path.y_of_x, tr, PAPER_JR_N["polynomial"])),
        "rms_m": scores(lambda tr: trailer_error(sc.path, tr, "rms")),
    }
    scan: dict[str, Any] = {"mus": floats(mus_a), "status": [str(tr.status) for tr in trajs]}
    for name, values in columns.items():
        scan[name] = [None if math.isnan(v) else float(v) for v in values]
        scan[f"best_mu_{name}"], scan[f"best_{name}"] = grid_minimum(mus_a, values)
    optimum = optimum_check(sc, "jr", engines, scan=mus_a[::max(1, (len(mus_a) - 1) // 9)])
    labels = {"0": 0.0, "opt": optimum["mu_opt"], "paper": PAPER_BEST_MU[("polynomial", 1.0)]}
    runs: dict[str, Any] = {}
    for engine in engines:
        runs[engine] = {}
        for label, mu in labels.items():
            tr = run_on(with_mu(sc, mu), engine)
            runs[engine][label] = {**run_summary(sc.path, tr), "mu": mu,
                                   "trailer": xy_points(tr, "x0", "y0"),
                                   "tractor": xy_points(tr, "x", "y")}
    return {"link_m": sc.robot.link_length, "path": target_xy(sc.path), "scan": scan,
            "optimum": optimum, "runs": runs}


# -- Fig. 9: the circle --------------------------------------------------------------------


def circle_figure(engines: Sequence[str] = ("analytic",), mus: Sequence[float] = (0.0, 0.5),
                  long_link: float = 1.8) -> dict:
    """Fig. 9: the circle of radius sqrt(2) at a = 1 m for mu = 0 and 0.5.

    ``runs[engine][f"{mu:g}"]`` holds :func:`run_summary` (with the steady radii of
    :func:`~ttwr_mj.core.metrics.circle_steady_state`) and the paths; ``closed_form`` the
    steady hitch angle and trailer radius of
    :meth:`~ttwr_mj.core.model.SlipFreeModel.circle_steady_state` and the mu of
    :func:`~ttwr_mj.studies.optimal.circle_mu`. ``long_link`` runs mu = 1/2 with a link longer
    than the radius (R < a < 2R, analytic) to test the condition of Section 6.3.
    """
    sc = ideal("circle")
    radius = sc.path.radius
    out: dict[str, Any] = {"radius_m": radius, "link_m": sc.robot.link_length,
                           "path": target_xy(sc.path), "closed_form": {}, "runs": {}}
    for mu in mus:
        phi, r0 = SlipFreeModel(with_mu(sc, mu).robot).circle_steady_state(radius)
        out["closed_form"][mu_key(mu)] = {"hitch_angle_rad": phi, "trailer_radius_m": r0}
    out["closed_form"]["mu_on_circle"] = circle_mu(radius, sc.robot.link_length)
    for engine in engines:
        out["runs"][engine] = {}
        for mu in mus:
            tr = run_on(with_mu(sc, mu), engine)
            out["runs"][engine][mu_key(mu)] = {**run_summary(sc.path, tr),
                                               "trailer": xy_points(tr, "x0", "y0"),
                                               "tractor": xy_points(tr, "x", "y")}
    long_sc = replace(sc, robot=replace(sc.robot, link_length=long_link, mu=0.5))
    tr = run_scenario(long_sc, ANALYTIC.name)
    _, r0 = SlipFreeModel(long_sc.robot).circle_steady_state(radius)
    out["long_link"] = {"link_m": long_link, "mu": 0.5, "closed_form_radius_m": r0,
                        **run_summary(sc.path, tr)}
    return out


# -- the controller under saturation -------------------------------------------------------

#: The controller's options under saturation (PaperGains: anti_windup, allocation).
SATURATION_OPTIONS = {"printed": (False, "wheel"), "anti-windup": (True, "wheel"),
                      "steering first": (False, "steering"),
                      "anti-windup, steering first": (True, "steering")}


def saturation_check(engines: Sequence[str] = ("analytic",)) -> dict:
    """The paper's d1 cycloid (dynamic target) with the default DC-motor drives, on the
    slip-free plant and (where run) on MuJoCo, for each option of :data:`SATURATION_OPTIONS`:
    ``runs[option][plant]`` is :func:`run_summary` plus the largest commanded and applied
    torques and the thinned tractor path (plants: ``analytic``, ``mujoco``)."""
    base = replace(preset("cycloid"), disturbance="d1", actuator="motor")
    plants = list(dict.fromkeys(COLUMNS[c][0] for c in ("analytic", *engines)))
    out: dict[str, Any] = {"path": target_xy(base.path), "runs": {}}
    for option, (anti_windup, allocation) in SATURATION_OPTIONS.items():
        sc = replace(base, gains=replace(base.gains, anti_windup=anti_windup,
                                              allocation=allocation))
        out["runs"][option] = {}
        for plant in plants:
            tr = run_scenario(sc, plant)
            out["runs"][option][plant] = {
                **run_summary(sc.path, tr, sc.speed_target),
                "path_covered": tr.meta["regime"]["path_covered"],
                "torque_commanded_max_nm": float(np.abs([tr["T_r"], tr["T_l"]]).max()),
                "torque_applied_max_nm": float(np.abs([tr["T_r_applied"],
                                                       tr["T_l_applied"]]).max()),
                "tractor": xy_points(tr, "x", "y")}
    return out


# -- checks before calling anything a disagreement -----------------------------------------


def hitch_angle_check(link: float = 0.4, mus: Sequence[float] = FIG6_MU, count: int = 13,
                      beta_max: float = 1.2, phi_max: float = 0.5) -> dict:
    """The paper gives theta(0) but not the trailer's initial yaw: J_r on the cycloid for
    ``count`` initial hitch angles phi(0) in [-p, p], p = min(phi_max, beta_max / |mu|),
    for each mu (one vectorised run). Returns per mu the phi(0) values, J_r [m^2] (None
    where the run failed or the trailer's path is no graph y(x), e.g. a trailer that starts
    backwards), the best phi(0) and its J_r, and J_r at phi(0) = 0."""
    sc = ideal("cycloid")
    sc = replace(sc, robot=replace(sc.robot, link_length=float(link)))
    robots, phis, owner = [], [], []
    for mu in mus:
        lim = min(phi_max, beta_max / abs(mu)) if mu else phi_max
        for p in np.linspace(-lim, lim, count):
            robots.append(with_mu(sc, mu).robot)
            phis.append(float(p))
            owner.append(mu)
    trajs = run_batch([replace(sc, robot=r, phi0=float(p)) for r, p in zip(robots, phis,
                                                                            strict=True)])
    jr = np.array([trailer_error(sc.path, tr, "jr") for tr in trajs])
    jr = np.where(np.isfinite(jr), jr, np.nan)
    out: dict[str, Any] = {"link_m": float(link), "cases": {}}
    for mu in mus:
        sel = np.array([o == mu for o in owner])
        p, j = np.array(phis)[sel], jr[sel]
        i = int(np.nanargmin(j))
        zero = int(np.argmin(np.abs(p)))
        out["cases"][mu_key(mu)] = {"phi0_rad": floats(p),
                                     "jr_m2": [None if math.isnan(v) else float(v) for v in j],
                                     "best_phi0_rad": float(p[i]), "best_jr_m2": float(j[i]),
                                     "jr_at_zero_m2": float(j[zero])}
    return out


def kinematic_check(links: Sequence[float] = FIG7_REFINE, mus: Sequence[float] = FIG7_MU,
                    ds: float = 1e-3, scenario: str = "cycloid") -> dict:
    """J_r of the trailer on the path of the preset ``scenario`` (the cycloid by default)
    when P moves exactly along the curve: no controller, no dynamics, no speed profile.

    In the slip-free model the trailer's path depends on the tractor's path and phi(0) only:
    Eq. 10 divided by v is dphi/ds = k(s) - omega0 / v = k(s) - (sin(phi) / (a (1 - mu)
    cos(beta)) + h k(s)) (:meth:`~ttwr_mj.core.model.SlipFreeModel.trailer_velocity` at v = 1,
    omega = k). It is integrated by RK4 in s (step ``ds`` [m]) from phi(0) = 0 for every mu
    at once and Q placed by :meth:`~ttwr_mj.core.model.SlipFreeModel.trailer_pose`. Returns per
    link length the J_r [m^2] for each mu and the grid minimum (:func:`grid_minimum`).
    """
    path = preset(scenario).path
    table_ds, k_tab, _ = path.curvature_table()
    s_tab = np.arange(len(k_tab)) * table_ds
    n = math.ceil(path.length / ds)
    s_grid = np.linspace(0.0, path.length, n + 1)
    xy, heading = path.position(s_grid), np.asarray(path.heading(s_grid))
    mus_a = np.asarray(mus, dtype=float)
    out: dict[str, Any] = {"mus": floats(mus_a), "ds_m": path.length / n, "links": []}
    for link in links:
        base = replace(preset(scenario).robot, link_length=float(link))
        model = SlipFreeModel.batch([replace(base, mu=float(m)) for m in mus_a])

        def rhs(state: list[np.ndarray], model: SlipFreeModel = model) -> list[np.ndarray]:
            phi, s = state
            k = np.interp(s, s_tab, k_tab)
            return [model.trailer_velocity(phi, 1.0, k, np)[2], np.ones_like(s)]

        state = [np.zeros(len(mus_a)), np.zeros(len(mus_a))]
        phis = [state[0]]
        for _ in range(n):
            state = rk4_step(rhs, state, path.length / n)
            phis.append(state[0])
        phi = np.array(phis)  # (n + 1, len(mus))
        x0, y0, _ = model.trailer_pose(xy[:, :1], xy[:, 1:], heading[:, None], phi, np)
        jr = np.array([j_r(path, np.column_stack([x0[:, i], y0[:, i]]))
                       for i in range(len(mus_a))])
        best_mu, best_jr = grid_minimum(mus_a, jr)
        out["links"].append({"link_m": float(link), "jr_m2": floats(jr), "best_mu": best_mu,
                             "best_jr_m2": best_jr})
    return out
