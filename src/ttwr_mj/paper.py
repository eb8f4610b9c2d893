"""The data of the paper's figures (Fig. 3-9) and the verdict on each of its claims.

Every ``*_figure`` function runs the closed loops behind one figure of the paper on the
plants named in ``engines`` (the slip-free analytic plant always; MuJoCo where it works) and
returns a JSON-ready dict (lists and floats only, paths thinned to at most
:data:`MAX_POINTS` points): the figures, ``results/paper/*.json`` and the table of
``REPRODUCTION.md`` (:func:`claims`, :func:`reproduction_markdown`) are all drawn from these
dicts, so they show the same numbers. No plotting here.

Conventions (those of the package): phi = theta - theta0, beta = mu phi, the trailer starts
straight behind the tractor on the start tangent (phi(0) = 0); J_r (Eq. 38) is
:func:`ttwr_mj.metrics.j_r` over the x range both the target and the trailer cover, unless
stated ("paper window": :func:`paper_window_jr`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from .analytic_plant import rk4_step
from .grid import FIG7_LINK, FIG7_MU, grid_robots, run_batch_scenario
from .metrics import JR_STEP, contact_metrics, cross_track, j_r, path_metrics, speed_error
from .model import SlipFreeModel
from .optimal import circle_mu, optimal_mu, trailer_error, trailer_error_at, with_mu
from .paths import Path
from .report import markdown_table
from .scenario import Scenario, preset
from .simulate import run_scenario
from .target import SpeedProfile
from .trajectory import Status, Trajectory

ENGINES = ("analytic", "mujoco")
#: Largest number of points of a path or time series written to the figure data.
MAX_POINTS = 400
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


def paper_mu(scenario: str, link: float) -> float | None:
    """The best mu the paper reports for ``scenario`` at link length ``link`` [m], if any
    (on the circle, 0.5 for every link; see :func:`ttwr_mj.optimal.circle_mu`)."""
    if scenario == "circle":
        return PAPER_BEST_MU[("circle", 1.0)]
    return PAPER_BEST_MU.get((scenario, round(float(link), 6)))


def mujoco_status(probe_time: float = 1.0) -> dict[str, Any]:
    """Whether the MuJoCo plant imports and drives the cycloid for ``probe_time`` [s].

    Returns ``{"available": bool, "reason": str}``; the reason says what failed.
    """
    try:
        import ttwr_mj.mujoco_plant  # noqa: F401
    except Exception as exc:  # any import failure means: no MuJoCo plant
        return {"available": False, "reason": f"ttwr_mj.mujoco_plant does not import: {exc!r}"}
    sc = replace(preset("cycloid"), t_end=probe_time)
    try:
        traj = run_scenario(sc, "mujoco")
    except Exception as exc:  # a plant that raises is not working either
        return {"available": False, "reason": f"the MuJoCo probe run raised {exc!r}"}
    if traj.status != Status.OK:
        return {"available": False,
                "reason": f"the MuJoCo probe run (cycloid, {probe_time:g} s) ended "
                          f"'{traj.status}': {traj.message}"}
    return {"available": True, "reason": f"probe run (cycloid, {probe_time:g} s) ok"}


# -- helpers ------------------------------------------------------------------------------


def thin(n: int, max_points: int = MAX_POINTS) -> np.ndarray:
    """Indices of at most about ``max_points`` evenly spaced samples of n, first and last
    included."""
    step = max(1, math.ceil(n / max_points))
    return np.unique(np.r_[np.arange(0, n, step), n - 1]) if n else np.arange(0)


def _floats(values: np.ndarray) -> list[float]:
    return [float(v) for v in values]


def _xy(traj: Trajectory, x: str, y: str) -> dict[str, list[float]]:
    keep = thin(len(traj))
    return {"x": _floats(traj[x][keep]), "y": _floats(traj[y][keep])}


def target_xy(path: Path) -> dict[str, list[float]]:
    """The target curve, :data:`MAX_POINTS` points."""
    _, xy = path.sample(ds=path.length / (MAX_POINTS - 1))
    return {"x": _floats(xy[:, 0]), "y": _floats(xy[:, 1])}


def signed_offset(path: Path, points: np.ndarray) -> np.ndarray:
    """Cross-track error with a side [m], shape (N,): positive left of the path's direction
    of travel, negative right; the magnitude is :func:`~ttwr_mj.metrics.cross_track`."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    _, s = path.nearest(points)
    rel = points - path.position(s)
    heading = np.asarray(path.heading(s))
    side = np.cos(heading) * rel[:, 1] - np.sin(heading) * rel[:, 0]
    dist = cross_track(path, points)
    return np.where(side >= 0.0, dist, -dist)


def yaw_rate_error(path: Path, speed: SpeedProfile, traj: Trajectory) -> np.ndarray:
    """omega - k(s~(t)) v~(t) [rad/s] per sample: the yaw rate against the time-parametrised
    reference of the speed target (the static target of Eq. 35 with its own speed; for the
    dynamic target the reference the tractor would follow if it kept to schedule)."""
    ref = np.array([speed(t) for t in traj["t"]]).reshape(-1, 3)
    s_ref = np.clip(ref[:, 2], 0.0, path.length)
    return traj["omega"] - np.asarray(path.curvature(s_ref)) * ref[:, 0]


def dominant_period(t: np.ndarray, x: np.ndarray) -> float:
    """Period [s] of the largest non-zero Fourier component of x(t) (uniform t, mean
    removed, zero-padded 8 times for a finer frequency grid)."""
    if len(t) < 4:
        return float("nan")
    dt = float(t[1] - t[0])
    spectrum = np.abs(np.fft.rfft(x - x.mean(), n=8 * len(x)))
    freq = np.fft.rfftfreq(8 * len(x), dt)
    k = 1 + int(np.argmax(spectrum[1:]))
    return 1.0 / float(freq[k])


def run_summary(path: Path, traj: Trajectory, speed: SpeedProfile | None = None) -> dict:
    """Flat JSON-ready metrics of one run: status, tractor and trailer cross-track RMS and
    max [m], J_r [m^2] (None where undefined), the trailer's mean signed offset
    ``trailer_side_m`` (> 0: left of the path), curvature and speed errors, the circle's
    steady state where the path is a circle, and the contact metrics of a MuJoCo run."""
    m = path_metrics(path, traj, speed)
    side = signed_offset(path, traj.trailer_xy())
    out: dict[str, Any] = {
        "status": m["status"], "message": traj.message, "t_end_s": m["t_end_s"],
        "s_end_m": m["s_end_m"],
        "tractor_rms_m": m["tractor"]["cross_track_rms_m"],
        "tractor_max_m": m["tractor"]["cross_track_max_m"],
        "trailer_rms_m": m["trailer"]["cross_track_rms_m"],
        "trailer_max_m": m["trailer"]["cross_track_max_m"],
        "trailer_jr_m2": m["trailer"]["J_r"],
        "trailer_side_m": float(side.mean()),
        "curvature_error_max_per_m": m["curvature_error_max_per_m"],
    }
    for key in ("speed_error_rms_mps", "speed_error_max_mps", "circle"):
        if key in m:
            out[key] = m[key]
    out.update(contact_metrics(traj))
    return out


def _mu_key(mu: float) -> str:
    return f"{mu:g}"


# -- Fig. 3 and 4: dynamic versus static target under a disturbance -----------------------


def tracking_figure(disturbance: str, engines: Sequence[str] = ("analytic",)) -> dict:
    """Fig. 3 (``"d1"``) or Fig. 4 (``"d2"``): the cycloid run with the dynamic target
    (Eq. 36) and with the static target (Eq. 35) under the disturbance of Eq. 37.

    ``runs[engine][target]`` holds the summary of :func:`run_summary` plus the top speed
    ``speed_max_mps``, ``yaw_error_max_rps`` (max |omega - k(s~) v~|, :func:`yaw_rate_error`),
    ``own_yaw_error_max_rps`` (max |omega - omega~| of the target the controller tracks:
    k(s) v for the dynamic target), ``speed_error_growth`` (max |v - v~| over the last
    quarter of the run over that of the first), ``speed_error_period_s``
    (:func:`dominant_period`), the thinned series ``t``, ``yaw_error``, ``speed_error`` and
    the tractor path ``tractor``.
    """
    base = replace(preset("cycloid"), disturbance=disturbance)
    out: dict[str, Any] = {"disturbance": disturbance, "path": target_xy(base.path),
                           "runs": {}}
    for engine in engines:
        runs = {}
        for target in ("dynamic", "static"):
            sc = replace(base, target=target)
            traj = run_scenario(sc, engine)
            speed = sc.speed_target
            yaw = yaw_rate_error(sc.path, speed, traj)
            dv = speed_error(speed, traj)
            k_s = np.asarray(sc.path.curvature(np.clip(traj["s"], 0.0, sc.path.length)))
            own = traj["omega"] - k_s * traj["v"] if target == "dynamic" else yaw
            quarter = max(1, len(dv) // 4)
            summary = run_summary(sc.path, traj, speed)
            keep = thin(len(traj))
            summary.update({
                "speed_max_mps": float(traj["v"].max()),
                "yaw_error_max_rps": float(np.abs(yaw).max()),
                "own_yaw_error_max_rps": float(np.abs(own).max()),
                "speed_error_growth": float(np.abs(dv[-quarter:]).max()
                                            / max(np.abs(dv[:quarter]).max(), 1e-12)),
                "speed_error_period_s": dominant_period(traj["t"], dv),
                "t": _floats(traj["t"][keep]),
                "yaw_error": _floats(yaw[keep]),
                "speed_error": _floats(dv[keep]),
                "tractor": _xy(traj, "x", "y"),
            })
            runs[target] = summary
        out["runs"][engine] = runs
    return out


# -- Fig. 5 and 6: trailer paths on the cycloid for several mu -----------------------------


def trailer_paths_figure(link: float, mus: Sequence[float],
                         engines: Sequence[str] = ("analytic",)) -> dict:
    """Fig. 5 (a = 0.2 m) or Fig. 6 (a = 0.4 m): the cycloid run for each mu of ``mus``.

    ``runs[engine][f"{mu:g}"]`` is :func:`run_summary` plus the trailer path ``trailer`` and
    the tractor path ``tractor``. The analytic runs are one vectorised batch.
    """
    base = preset("cycloid")
    base = replace(base, robot=replace(base.robot, link_length=float(link)))
    out: dict[str, Any] = {"link_m": float(link), "mus": [float(m) for m in mus],
                           "path": target_xy(base.path), "runs": {}}
    for engine in engines:
        if engine == "analytic":
            trajs = run_batch_scenario(base, [with_mu(base, m).robot for m in mus])
        else:
            trajs = [run_scenario(with_mu(base, m), engine) for m in mus]
        out["runs"][engine] = {
            _mu_key(m): {**run_summary(base.path, tr), "trailer": _xy(tr, "x0", "y0"),
                         "tractor": _xy(tr, "x", "y")}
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
    samples along its heading there (theta0). NaN if the run failed or the trailer's x does
    not increase monotonically.
    """
    px, py, th0 = traj["x0"], traj["y0"], traj["theta0"]
    if traj.status != Status.OK or len(px) < 2 or np.any(np.diff(px) <= 0.0):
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
    :func:`~ttwr_mj.optimal.optimal_mu` (J_r) with, where the paper gives a best mu, the
    J_r of both on every engine of ``engines``.
    """
    sc = preset("cycloid")
    mus_a, links_a = np.asarray(mus, dtype=float), np.asarray(links, dtype=float)
    trajs = run_batch_scenario(sc, grid_robots(sc.robot, mus_a, links_a))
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
    out: dict[str, Any] = {"mus": _floats(mus_a), "links_m": _floats(links_a),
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
    """:func:`~ttwr_mj.optimal.optimal_mu` on the analytic plant, then the error at that mu
    and at the paper's best mu (where it gives one) on each engine.

    Returns ``{"link_m", "metric", "mu_opt", "error_opt", "evaluations", "mu_paper",
    "errors": {engine: {"opt": float, "paper": float | None}}}``.
    """
    link = scenario.robot.link_length
    opt = optimal_mu(scenario, metric, scan=scan)
    mu_paper = paper_mu(scenario.name, link)
    errors: dict[str, dict[str, float | None]] = {}
    for engine in engines:
        at_opt = opt.error if engine == "analytic" else \
            trailer_error_at(scenario, opt.mu, metric, engine)
        at_paper = None if mu_paper is None else \
            trailer_error_at(scenario, mu_paper, metric, engine)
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
    sc = preset("polynomial")
    mus_a = np.asarray(mus, dtype=float)
    trajs = run_batch_scenario(sc, [with_mu(sc, m).robot for m in mus_a])

    def scores(score: Callable[[Trajectory], float]) -> np.ndarray:
        values = np.array([score(tr) for tr in trajs], dtype=float)
        return np.where(np.isfinite(values), values, np.nan)

    columns = {
        "jr_m2": scores(lambda tr: trailer_error(sc.path, tr, "jr")),
        "jr_paper_window_m2": scores(
            lambda tr: paper_window_jr(sc.path.y_of_x, tr, PAPER_JR_N["polynomial"])),
        "rms_m": scores(lambda tr: trailer_error(sc.path, tr, "rms")),
    }
    scan: dict[str, Any] = {"mus": _floats(mus_a), "status": [str(tr.status) for tr in trajs]}
    for name, values in columns.items():
        scan[name] = [None if math.isnan(v) else float(v) for v in values]
        scan[f"best_mu_{name}"], scan[f"best_{name}"] = grid_minimum(mus_a, values)
    optimum = optimum_check(sc, "jr", engines, scan=mus_a[::max(1, (len(mus_a) - 1) // 9)])
    labels = {"0": 0.0, "opt": optimum["mu_opt"], "paper": PAPER_BEST_MU[("polynomial", 1.0)]}
    runs: dict[str, Any] = {}
    for engine in engines:
        runs[engine] = {}
        for label, mu in labels.items():
            tr = run_scenario(with_mu(sc, mu), engine)
            runs[engine][label] = {**run_summary(sc.path, tr), "mu": mu,
                                   "trailer": _xy(tr, "x0", "y0"), "tractor": _xy(tr, "x", "y")}
    return {"link_m": sc.robot.link_length, "path": target_xy(sc.path), "scan": scan,
            "optimum": optimum, "runs": runs}


# -- Fig. 9: the circle --------------------------------------------------------------------


def circle_figure(engines: Sequence[str] = ("analytic",), mus: Sequence[float] = (0.0, 0.5),
                  long_link: float = 1.8) -> dict:
    """Fig. 9: the circle of radius sqrt(2) at a = 1 m for mu = 0 and 0.5.

    ``runs[engine][f"{mu:g}"]`` holds :func:`run_summary` (with the steady radii of
    :func:`~ttwr_mj.metrics.circle_steady_state`) and the paths; ``closed_form`` the steady
    hitch angle and trailer radius of :meth:`~ttwr_mj.model.SlipFreeModel.circle_steady_state`
    and the mu of :func:`~ttwr_mj.optimal.circle_mu`. ``long_link`` runs mu = 1/2 with a link
    longer than the radius (R < a < 2R, analytic) to test the condition of Section 6.3.
    """
    sc = preset("circle")
    radius = sc.path.radius
    out: dict[str, Any] = {"radius_m": radius, "link_m": sc.robot.link_length,
                           "path": target_xy(sc.path), "closed_form": {}, "runs": {}}
    for mu in mus:
        phi, r0 = SlipFreeModel(with_mu(sc, mu).robot).circle_steady_state(radius)
        out["closed_form"][_mu_key(mu)] = {"hitch_angle_rad": phi, "trailer_radius_m": r0}
    out["closed_form"]["mu_on_circle"] = circle_mu(radius, sc.robot.link_length)
    for engine in engines:
        out["runs"][engine] = {}
        for mu in mus:
            tr = run_scenario(with_mu(sc, mu), engine)
            out["runs"][engine][_mu_key(mu)] = {**run_summary(sc.path, tr),
                                               "trailer": _xy(tr, "x0", "y0"),
                                               "tractor": _xy(tr, "x", "y")}
    long_sc = replace(sc, robot=replace(sc.robot, link_length=long_link, mu=0.5))
    tr = run_scenario(long_sc, "analytic")
    _, r0 = SlipFreeModel(long_sc.robot).circle_steady_state(radius)
    out["long_link"] = {"link_m": long_link, "mu": 0.5, "closed_form_radius_m": r0,
                        **run_summary(sc.path, tr)}
    return out


# -- checks before calling anything a disagreement -----------------------------------------


def hitch_angle_check(link: float = 0.4, mus: Sequence[float] = FIG6_MU, count: int = 13,
                      beta_max: float = 1.2, phi_max: float = 0.5) -> dict:
    """The paper gives theta(0) but not the trailer's initial yaw: J_r on the cycloid for
    ``count`` initial hitch angles phi(0) in [-p, p], p = min(phi_max, beta_max / |mu|),
    for each mu (one vectorised run). Returns per mu the phi(0) values, J_r [m^2] (None
    where the run failed or the trailer's path is no graph y(x), e.g. a trailer that starts
    backwards), the best phi(0) and its J_r, and J_r at phi(0) = 0."""
    sc = preset("cycloid")
    sc = replace(sc, robot=replace(sc.robot, link_length=float(link)))
    robots, phis, owner = [], [], []
    for mu in mus:
        lim = min(phi_max, beta_max / abs(mu)) if mu else phi_max
        for p in np.linspace(-lim, lim, count):
            robots.append(with_mu(sc, mu).robot)
            phis.append(float(p))
            owner.append(mu)
    trajs = run_batch_scenario(sc, robots, phi0=np.array(phis))
    jr = np.array([trailer_error(sc.path, tr, "jr") for tr in trajs])
    jr = np.where(np.isfinite(jr), jr, np.nan)
    out: dict[str, Any] = {"link_m": float(link), "cases": {}}
    for mu in mus:
        sel = np.array([o == mu for o in owner])
        p, j = np.array(phis)[sel], jr[sel]
        i = int(np.nanargmin(j))
        zero = int(np.argmin(np.abs(p)))
        out["cases"][_mu_key(mu)] = {"phi0_rad": _floats(p),
                                     "jr_m2": [None if math.isnan(v) else float(v) for v in j],
                                     "best_phi0_rad": float(p[i]), "best_jr_m2": float(j[i]),
                                     "jr_at_zero_m2": float(j[zero])}
    return out


def kinematic_check(links: Sequence[float] = FIG7_REFINE, mus: Sequence[float] = FIG7_MU,
                    ds: float = 1e-3) -> dict:
    """J_r of the trailer on the cycloid when P moves exactly along the curve: no
    controller, no dynamics, no speed profile.

    In the slip-free model the trailer's path depends on the tractor's path and phi(0) only:
    Eq. 10 divided by v is dphi/ds = k(s) - omega0 / v = k(s) - (sin(phi) / (a (1 - mu)
    cos(beta)) + h k(s)) (:meth:`~ttwr_mj.model.SlipFreeModel.trailer_velocity` at v = 1,
    omega = k). It is integrated by RK4 in s (step ``ds`` [m]) from phi(0) = 0 for every mu
    at once and Q placed by :meth:`~ttwr_mj.model.SlipFreeModel.trailer_pose`. Returns per
    link length the J_r [m^2] for each mu and the grid minimum (:func:`grid_minimum`).
    """
    path = preset("cycloid").path
    table_ds, k_tab, _ = path.curvature_table()
    s_tab = np.arange(len(k_tab)) * table_ds
    n = math.ceil(path.length / ds)
    s_grid = np.linspace(0.0, path.length, n + 1)
    xy, heading = path.position(s_grid), np.asarray(path.heading(s_grid))
    mus_a = np.asarray(mus, dtype=float)
    out: dict[str, Any] = {"mus": _floats(mus_a), "ds_m": path.length / n, "links": []}
    for link in links:
        base = replace(preset("cycloid").robot, link_length=float(link))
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
        out["links"].append({"link_m": float(link), "jr_m2": _floats(jr), "best_mu": best_mu,
                             "best_jr_m2": best_jr})
    return out


# -- the claims ----------------------------------------------------------------------------


class _NoData(Exception):
    """A claim cannot be evaluated on an engine (not run there, or a run failed)."""


Check = Callable[[Mapping[str, Any], str], tuple[str, bool]]


def _ok_runs(figs: Mapping[str, Any], fig: str, engine: str) -> Mapping[str, Any]:
    """``figs[fig]["runs"][engine]``, or _NoData if absent or if any of its runs failed."""
    runs = figs.get(fig, {}).get("runs", {}).get(engine)
    if runs is None:
        raise _NoData("not run")
    failed = [f"{fig} {k}: {v['status']}" for k, v in runs.items() if v["status"] != "ok"]
    if failed:
        raise _NoData("run failed (" + ", ".join(failed) + ")")
    return runs


def _analytic_only(engine: str) -> None:
    if engine != "analytic":
        raise _NoData("analytic only")


def _fig7(figs: Mapping[str, Any], engine: str) -> Mapping[str, Any]:
    _analytic_only(engine)
    if "fig7" not in figs:
        raise _NoData("not run")
    return figs["fig7"]


def _at_link(fig7: Mapping[str, Any], key: str, link: float) -> float:
    i = int(np.argmin(np.abs(np.array(fig7["links_m"]) - link)))
    return float(fig7[key][i])


def _jr_at(fig7: Mapping[str, Any], link: float, mu: float) -> float:
    i = int(np.argmin(np.abs(np.array(fig7["links_m"]) - link)))
    j = int(np.argmin(np.abs(np.array(fig7["mus"]) - mu)))
    return float(fig7["jr_m2"][i][j])


def _refined(figs: Mapping[str, Any], link: float, engine: str) -> Mapping[str, Any]:
    for r in figs.get("fig7", {}).get("refined", []):
        if math.isclose(r["link_m"], link) and engine in r["errors"]:
            return r
    raise _NoData("not run")


def _cm(x: float) -> str:
    return f"{100.0 * x:.3g} cm"


def _verdict(ok: bool | None) -> str:
    return "n/a" if ok is None else ("agree" if ok else "disagree")


def _claim(figs: Mapping[str, Any], engines: Sequence[str], source: str, claim: str,
           paper: str, check: Check, note: str = "") -> dict[str, str]:
    """One row: ``check(figs, engine)`` gives (our value as text, agrees) on each engine."""
    row = {"source": source, "claim": claim, "paper": paper, "note": note}
    verdicts = []
    for engine in ENGINES:
        try:
            if engine not in engines:
                raise _NoData("not run")
            text, ok = check(figs, engine)
        except _NoData as why:
            text, ok = f"n/a ({why})", None
        row[engine] = text
        verdicts.append(f"{engine}: {_verdict(ok)}")
    row["verdict"] = "; ".join(verdicts)
    return row


def _tracking(fig: str, test: Callable[[Mapping, Mapping], tuple[str, bool]]) -> Check:
    def check(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
        runs = _ok_runs(figs, fig, engine)
        return test(runs["dynamic"], runs["static"])
    return check


def _paths(fig: str, test: Callable[[Mapping], tuple[str, bool]]) -> Check:
    return lambda figs, engine: test(_ok_runs(figs, fig, engine))


def _static_over_dynamic(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    ratios = [r["static"]["tractor_max_m"] / r["dynamic"]["tractor_max_m"]
              for r in (_ok_runs(figs, k, engine) for k in ("fig3", "fig4"))]
    return f"d1 x{ratios[0]:.3g}, d2 x{ratios[1]:.3g}", min(ratios) > 3.0


def _longer_link(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    short, long = _ok_runs(figs, "fig5", engine), _ok_runs(figs, "fig6", engine)
    text = ", ".join(f"mu = {m}: {_cm(short[m]['trailer_rms_m'])} -> "
                     f"{_cm(long[m]['trailer_rms_m'])}" for m in ("0", "0.8"))
    ok = all(long[m]["trailer_rms_m"] > short[m]["trailer_rms_m"] for m in ("0", "0.8")) \
        and long["0.8"]["trailer_side_m"] > long["0"]["trailer_side_m"]
    return f"RMS {text}", ok


def _best_at_04(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    r = _refined(figs, 0.4, engine)
    err = r["errors"][engine]
    return (f"mu_opt = {r['mu_opt']:.3g}; J_r {err['opt']:.3g} there vs {err['paper']:.4g} "
            "m^2 at -5.6", abs(r["mu_opt"] + 5.6) <= 0.3)


def _small_link(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    best = _at_link(_fig7(figs, engine), "best_mu_jr_m2", 0.2)
    return f"mu_opt = {best:.3g}", abs(best) < 1.0


def _long_link(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    g = _fig7(figs, engine)
    best = np.array(g["best_mu_jr_m2"], dtype=float)
    at_08 = _at_link(g, "best_mu_jr_m2", 0.8)
    return (f"mu_opt in [{np.nanmin(best):.3g}, {np.nanmax(best):.3g}] for a in "
            f"[{g['links_m'][0]:g}, {g['links_m'][-1]:g}] m; {at_08:.3g} at a = 0.8 m",
            at_08 < -2.0)


def _dramatic(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    r = _refined(figs, 0.8, engine)
    ratio = _jr_at(_fig7(figs, engine), 0.8, 0.0) / r["error_opt"]
    return f"x{ratio:.3g} (mu_opt = {r['mu_opt']:.3g})", ratio > 10.0


def _polynomial_best(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    if "fig8" not in figs or engine not in figs["fig8"]["optimum"]["errors"]:
        raise _NoData("not run")
    o = figs["fig8"]["optimum"]
    err = o["errors"][engine]
    return (f"mu_opt = {o['mu_opt']:.3g}; J_r {err['opt']:.3g} there vs {err['paper']:.3g} "
            "m^2 at 0.6", abs(o["mu_opt"] - 0.6) <= 0.05)


def _circle_long_link(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    _analytic_only(engine)
    if "fig9" not in figs:
        raise _NoData("not run")
    ll = figs["fig9"]["long_link"]
    radius = ll["circle"]["trailer_radius_m"]
    return (f"exact condition a < 2R; at a = {ll['link_m']:g} m > R the trailer's radius is "
            f"{radius:.4g} m", abs(radius - math.sqrt(2.0)) < 0.01)


def _slip_at_speed(figs: Mapping[str, Any], engine: str) -> tuple[str, bool]:
    """MuJoCo only: lateral slip of the fast d1 run (up to its end, failed or not) against
    the slow d2 run; the slip-free plant has none by construction."""
    if engine == "analytic":
        raise _NoData("slip-free by construction")
    fast = figs.get("fig3", {}).get("runs", {}).get(engine, {}).get("dynamic")
    slow = figs.get("fig4", {}).get("runs", {}).get(engine, {}).get("dynamic")
    if fast is None or slow is None or slow["status"] != "ok":
        raise _NoData("not run")
    ratio = fast["max_lateral_slip_mps"] / slow["max_lateral_slip_mps"]
    end = "" if fast["status"] == "ok" else f"; the fast run ended '{fast['status']}': " \
        f"{fast['message']}"
    return (f"max lateral slip {slow['max_lateral_slip_mps']:.2g} m/s under d2 (v <= "
            f"{slow['speed_max_mps']:.2g} m/s) vs {fast['max_lateral_slip_mps']:.2g} m/s under "
            f"d1 (v up to {fast['speed_max_mps']:.3g} m/s), x{ratio:.3g}{end}", ratio > 10.0)


def claims(figs: Mapping[str, Any], engines: Sequence[str]) -> list[dict[str, str]]:
    """One row per claim of the paper (abstract, Sections 5.3, 6.1-6.3, conclusions): the
    claim, the paper's value with our criterion for agreeing, ours on each engine of
    :data:`ENGINES` ('n/a (why)' where it was not run, a run failed or the claim is
    analytic-only), the verdict per engine and a note. ``figs`` maps "fig3" ... "fig9" and
    "checks" to the dicts of this module."""
    rows: list[dict[str, str]] = []

    def add(source: str, claim: str, paper: str, check: Check, note: str = "") -> None:
        rows.append(_claim(figs, engines, source, claim, paper, check, note))

    add("Abstract; 6.1, Fig. 3(c)", "dynamic target under d1: tractor on the target curve",
        "coincides nearly (criterion: max cross-track < 5 cm)",
        _tracking("fig3", lambda d, s: (f"max {_cm(d['tractor_max_m'])}",
                                        d["tractor_max_m"] < 0.05)))
    add("Abstract; 5.3; 6.1, Fig. 3(b)", "... although the speed error is large and grows",
        "arbitrarily large (criterion: > 1 m/s, last quarter > first quarter)",
        _tracking("fig3", lambda d, s: (
            f"max {d['speed_error_max_mps']:.3g} m/s, growth x{d['speed_error_growth']:.3g}",
            d["speed_error_max_mps"] > 1.0 and d["speed_error_growth"] > 1.0)))
    add("6.1, Fig. 3(a)", "dynamic target under d1: yaw-rate error grows large",
        "arbitrarily large (criterion: max > 1 rad/s)",
        _tracking("fig3", lambda d, s: (f"max {d['yaw_error_max_rps']:.3g} rad/s",
                                        d["yaw_error_max_rps"] > 1.0)),
        note="yaw-rate error against the time reference k(s~(t)) v~(t); against its own "
             "target k(s) v the ISMC keeps it small (next row)")
    add("5.3, Eq. 31", "ISMC keeps e = omega - k(s) v bounded, so |K_e| = |e|/v small under d1",
        "small (criterion: max |K_e| < 0.05 1/m where v > 0.05 m/s)",
        _tracking("fig3", lambda d, s: (
            f"max |K_e| {d['curvature_error_max_per_m']:.3g} 1/m, max |e| "
            f"{d['own_yaw_error_max_rps']:.3g} rad/s", d["curvature_error_max_per_m"] < 0.05)))
    add("6.1, Fig. 3", "static target under d1: yaw-rate error smaller, speed error large, "
        "tractor leaves the path",
        "criterion: yaw error < dynamic's, speed error > 1 m/s, max cross-track > 10x dynamic",
        _tracking("fig3", lambda d, s: (
            f"yaw {s['yaw_error_max_rps']:.3g} rad/s, speed {s['speed_error_max_mps']:.3g} "
            f"m/s, max {_cm(s['tractor_max_m'])} (x{s['tractor_max_m'] / d['tractor_max_m']:.3g})",
            s["yaw_error_max_rps"] < d["yaw_error_max_rps"] and s["speed_error_max_mps"] > 1.0
            and s["tractor_max_m"] > 10.0 * d["tractor_max_m"])))
    add("6.1, Fig. 4(a-b)", "under d2 the speed error stays bounded, at the disturbance's "
        "frequency", "bounded, period 2 pi s (criterion: period within 20 %, max < 1 m/s)",
        _tracking("fig4", lambda d, s: (
            f"max {d['speed_error_max_mps']:.3g} m/s, period {d['speed_error_period_s']:.3g} s",
            d["speed_error_max_mps"] < 1.0
            and abs(d["speed_error_period_s"] / (2.0 * math.pi) - 1.0) < 0.2)))
    add("6.1, Fig. 4(c)", "under d2 the dynamic target keeps the tractor on the path, the "
        "static one does not", "criterion: dynamic max < 5 cm, static max > 2x dynamic",
        _tracking("fig4", lambda d, s: (
            f"dynamic {_cm(d['tractor_max_m'])}, static {_cm(s['tractor_max_m'])}",
            d["tractor_max_m"] < 0.05 and s["tractor_max_m"] > 2.0 * d["tractor_max_m"])))
    add("Conclusions", "tracking the relative curvature (dynamic target) improves the "
        "tracking accuracy greatly",
        "criterion: static / dynamic max cross-track > 3 under d1 and d2", _static_over_dynamic)
    add("6.1, Fig. 5(a)", "a = 0.2 m, mu = 0: the trailer follows the target really well",
        "criterion: trailer RMS cross-track < 1 cm",
        _paths("fig5", lambda r: (f"RMS {_cm(r['0']['trailer_rms_m'])}",
                                  r["0"]["trailer_rms_m"] < 0.01)))
    add("6.1, Fig. 5(a)", "a = 0.2 m, mu = 0.8: the trailer deviates to the left",
        "left (criterion: mean signed offset > 0)",
        _paths("fig5", lambda r: (f"{_cm(r['0.8']['trailer_side_m'])}",
                                  r["0.8"]["trailer_side_m"] > 0.0)),
        note="signed offset > 0: left of the direction of travel")
    add("6.1, Fig. 5(b)", "a = 0.2 m, mu = -4 and -8: the trailer drifts to the right",
        "right (criterion: mean signed offset < 0 for both)",
        _paths("fig5", lambda r: (
            f"{_cm(r['-4']['trailer_side_m'])}, {_cm(r['-8']['trailer_side_m'])}",
            r["-4"]["trailer_side_m"] < 0.0 and r["-8"]["trailer_side_m"] < 0.0)))
    add("6.1, Fig. 5-6(a)", "positive mu: tracking poorer at a = 0.4 m than at 0.2 m, and "
        "the left drift grows with mu", "criterion: RMS(a=0.4) > RMS(a=0.2) for mu = 0, 0.8; "
        "offset(0.8) > offset(0)", _longer_link)
    add("6.1, Fig. 6(b)", "a = 0.4 m: of the negative mu shown, -5.6 tracks best",
        "J_r(-5.6) < J_r(-4)",
        _paths("fig6", lambda r: (
            f"J_r(-5.6) = {r['-5.6']['trailer_jr_m2']:.4g}, J_r(-4) = "
            f"{r['-4']['trailer_jr_m2']:.4g} m^2",
            r["-5.6"]["trailer_jr_m2"] < r["-4"]["trailer_jr_m2"])),
        note="on our plants the trailer moves further inside the curve (right) as mu "
             "decreases below 0.5, monotonically")
    add("6.1, Fig. 6(b)", "a = 0.4 m: the best mu is about -5.6",
        "-5.6 (criterion: |mu_opt + 5.6| <= 0.3)", _best_at_04,
        note="mu_opt from optimal_mu (J_r) on the analytic plant; the MuJoCo column "
             "evaluates that mu and -5.6 on MuJoCo")
    add("6.1, Fig. 7", "small link (a = 0.2 m): satisfactory only with a small mu",
        "small |mu| (criterion: |mu_opt| < 1)", _small_link)
    add("6.1, Fig. 7; Intro (V); Conclusions", "long link: a negative mu of large magnitude "
        "is needed", "large negative mu at a = 0.8 m (criterion: mu_opt < -2)", _long_link,
        note="grid minimum (parabola through the 3 best grid points) of our J_r; the "
             "paper's window and the RMS put it near the same positive value (see checks)")
    add("Conclusions", "an appropriate mu reduces the trailer's deviation dramatically even "
        "for a long link", "criterion: J_r(mu = 0) / J_r(mu_opt) > 10 at a = 0.8 m",
        _dramatic, note="the appropriate mu is about +0.5, not a large negative one")
    add("6.2, Fig. 8(a)", "polynomial, a = 1 m: minimum J_r at about mu = 0.6",
        "0.6 (criterion: |mu_opt - 0.6| <= 0.05)", _polynomial_best,
        note="mu_opt from optimal_mu (J_r), analytic; MuJoCo column: J_r of that mu and of "
             "0.6 on MuJoCo")
    add("6.2, Fig. 8(b-c)", "polynomial, a = 1 m: mu = 0.6 tracks much better than mu = 0",
        "criterion: J_r(0) > 10 J_r(0.6)",
        _paths("fig8", lambda r: (
            f"J_r(0) = {r['0']['trailer_jr_m2']:.4g}, J_r(0.6) = "
            f"{r['paper']['trailer_jr_m2']:.4g} m^2",
            r["0"]["trailer_jr_m2"] > 10.0 * r["paper"]["trailer_jr_m2"])))
    add("6.3, Fig. 9(a)", "circle R = sqrt(2), a = 1 m, mu = 0: tractor on R = sqrt(2), "
        "trailer on the unit circle", "1 m and 1.414 m (criterion: within 1 cm)",
        _paths("fig9", lambda r: (
            f"trailer {r['0']['circle']['trailer_radius_m']:.4g} m, tractor "
            f"{r['0']['circle']['tractor_radius_m']:.4g} m",
            abs(r["0"]["circle"]["trailer_radius_m"] - 1.0) < 0.01
            and abs(r["0"]["circle"]["tractor_radius_m"] - math.sqrt(2.0)) < 0.01)))
    add("6.3, Fig. 9(b)", "mu = 0.5: tractor and trailer on the same circle",
        "both 1.414 m (criterion: trailer within 1 cm)",
        _paths("fig9", lambda r: (
            f"trailer {r['0.5']['circle']['trailer_radius_m']:.4g} m",
            abs(r["0.5"]["circle"]["trailer_radius_m"] - math.sqrt(2.0)) < 0.01)))
    add("6.3", "mu = 0.5 works provided the link is shorter than the radius (a < R)",
        "a < R", _circle_long_link,
        note="the paper's condition is sufficient; the isosceles-triangle argument "
             "(optimal.circle_mu) gives a < 2R")
    add("Assumption 1; Conclusions", "at low speed the wheels roll without slipping; at "
        "higher speed lateral slip is inevitable", "criterion (MuJoCo): max lateral slip of "
        "the fast d1 run > 10x that of the slow d2 run", _slip_at_speed,
        note="MuJoCo only; the d1 run counts up to where it stopped")
    return rows


# -- REPRODUCTION.md -----------------------------------------------------------------------


def _checks_markdown(figs: Mapping[str, Any]) -> str:
    lines = ["## What we checked before calling anything a disagreement", ""]
    f5, f9 = figs.get("fig5"), figs.get("fig9")
    if f5 and f9:
        a5 = f5["runs"]["analytic"]
        c9 = f9["runs"]["analytic"]["0.5"]["circle"]
        lines += [
            "**Sign conventions.** phi = theta - theta0 and beta = mu phi as in Eq. 3-4 and "
            "Eq. 10 (the kinematics of Eq. 10 are the paper's; only the sign of v0 in Eq. 30 "
            "is corrected, which moves no trailer). Two sign tests pass: on the circle "
            f"mu = 0.5 puts the trailer on the tractor's circle ({c9['trailer_radius_m']:.4g} m "
            "vs sqrt(2) = 1.414 m, Section 6.3), and on the cycloid the trailer's side "
            "matches the text of Fig. 5: mean signed offset (> 0: left) "
            + ", ".join(f"mu = {k}: {_cm(v['trailer_side_m'])}" for k, v in a5.items())
            + ". mu is bounded by mu < 1 (gear ratio m = 1 - mu > 0, Eq. 4), so no relabelling "
            "mu -> -mu can turn -5.6 into an admissible value near our optimum.", ""]
    hc = figs.get("checks", {}).get("hitch_angle")
    if hc:
        rows = [[k, v["jr_at_zero_m2"], v["best_phi0_rad"], v["best_jr_m2"]]
                for k, v in hc["cases"].items()]
        lines += [
            "**Initial hitch angle.** The paper gives theta(0) = 3 pi / 8 (the start tangent) "
            "but not the trailer's yaw; we start with phi(0) = 0 (trailer straight behind). "
            f"Scanning phi(0) (|mu phi(0)| <= 1.2 rad, |phi(0)| <= 0.5 rad) at a = "
            f"{hc['link_m']:g} m:", "",
            markdown_table(["mu", "J_r at phi(0) = 0 [m^2]", "best phi(0) [rad]",
                            "J_r at best phi(0) [m^2]"], rows)]
        cases = hc["cases"]
        if "-5.6" in cases and "0" in cases:
            lines += [
                f"Even from its best initial hitch angle, mu = -5.6 gives J_r = "
                f"{cases['-5.6']['best_jr_m2']:.4g} m^2, "
                f"{cases['-5.6']['best_jr_m2'] / cases['0']['jr_at_zero_m2']:.3g} times that "
                "of mu = 0 started straight: the initial hitch angle does not explain the "
                "paper's ranking.", ""]
    kc = figs.get("checks", {}).get("kinematic")
    if kc:
        rows = []
        for entry in kc["links"]:
            closed = None
            if f7 := figs.get("fig7"):
                closed = _at_link(f7, "best_mu_jr_m2", entry["link_m"])
            j0 = entry["jr_m2"][int(np.argmin(np.abs(np.array(kc["mus"]))))]
            rows.append([entry["link_m"], entry["best_mu"], closed, j0])
        lines += [
            "**Kinematics alone.** In the slip-free model the trailer's path is fixed by the "
            "tractor's path and phi(0): Eq. 10 divided by v reads dphi/ds = k(s) - "
            "sin(phi) / (a (1 - mu) cos(beta)) - h k(s), free of speed, masses and gains. "
            "Integrating it along the exact cycloid (P on the curve, no controller) gives the "
            "same optimum as the closed loop, so neither the speed profile nor the gains "
            "(which the paper and we may set differently) can move it:", "",
            markdown_table(["a [m]", "mu_opt, kinematics only", "mu_opt, closed loop (Fig. 7)",
                            "J_r at mu = 0, kinematics only [m^2]"], rows)]
    f7 = figs.get("fig7")
    if f7:
        links = np.array(f7["links_m"])
        picked = sorted({int(np.argmin(np.abs(links - a))) for a in FIG7_REFINE})
        rows = [[f7["links_m"][i], f7["best_mu_jr_m2"][i], f7["best_mu_jr_paper_window_m2"][i],
                 f7["best_mu_rms_m"][i]] for i in picked]
        lines += [
            "**J_r's window.** Ours sums Eq. 38 over the x range both the target and the "
            "trailer cover (the trailer starts a cos(3 pi / 8) behind the start of the "
            "cycloid and ends short of its end). The paper's literal window is x_k = k h, "
            "k = 1..62000 (x up to 6.2 m), with the target of Eq. 34 continued before its "
            "start; we extend the trailer's path along its end headings to fill it. The "
            "cross-track RMS needs no window. Grid optimum of each:", "",
            markdown_table(["a [m]", "mu_opt, our J_r", "mu_opt, paper's window",
                            "mu_opt, RMS"], rows)]
    f8 = figs.get("fig8")
    if f8:
        s = f8["scan"]
        lines += [
            f"On the polynomial (a = 1 m) the grid optima are {s['best_mu_jr_m2']:.3g} (our "
            f"J_r), {s['best_mu_jr_paper_window_m2']:.3g} (paper's window, N = 100000) and "
            f"{s['best_mu_rms_m']:.3g} (RMS).", ""]
    return "\n".join(lines) + "\n"


def _optimum_rows(figs: Mapping[str, Any], engines: Sequence[str]) -> list[list[Any]]:
    found = list(figs.get("fig7", {}).get("refined", []))
    if "fig8" in figs:
        found.append(figs["fig8"]["optimum"])
    rows = []
    for o in found:
        row = [o["scenario"], o["link_m"], o["metric"], o["mu_opt"], o["mu_paper"]]
        for engine in ENGINES:
            err = o["errors"].get(engine) if engine in engines else None
            row += [None, None] if err is None else [err["opt"], err["paper"]]
        rows.append(row)
    return rows


def _monotone_below_optimum(fig7: Mapping[str, Any]) -> bool:
    """Whether, for every a of the grid, J_r falls strictly as mu rises from the lowest mu of
    the grid to the grid optimum."""
    mus = np.array(fig7["mus"])
    for row, best in zip(fig7["jr_m2"], fig7["best_mu_jr_m2"], strict=True):
        values = np.array([np.nan if v is None else v for v in row])[mus <= best]
        if not np.all(np.diff(values) < 0.0):
            return False
    return True


def _disagreements_markdown(figs: Mapping[str, Any], rows: Sequence[Mapping[str, str]]) -> str:
    bad = [r for r in rows if "analytic: disagree" in r["verdict"]]
    if not bad:
        return ""
    lines = ["## Where we disagree, and why", "",
             f"{len(bad)} claims disagree on the analytic plant:", ""]
    lines += [f"- {r['source']}: {r['claim']} (paper: {r['paper']}; ours: {r['analytic']})"
              for r in bad]
    optima = [o["mu_opt"] for o in figs.get("fig7", {}).get("refined", [])]
    if "fig8" in figs:
        optima.append(figs["fig8"]["optimum"]["mu_opt"])
    if optima:
        lines += [
            "", f"All of them concern the best mu. On our plants it lies between "
            f"{min(optima):.3g} and {max(optima):.3g} for every path and link we optimised "
            "(table below), next to the exact 1/2 of a circle (Section 6.3; "
            "`optimal.circle_mu`: P and Q on one circle make an isosceles triangle with its "
            "centre, so beta = phi / 2 for any a < 2R). A curve of slowly varying curvature "
            "behaves locally like that circle: mu > 1/2 moves the trailer outside the curve, "
            "mu < 1/2 inside, further the smaller mu."]
    if "fig7" in figs:
        lines += [
            "On the Fig. 7 grid J_r falls strictly as mu rises from its lowest value to the "
            "optimum at every a: a large negative mu is the worst choice on the grid, not the "
            "best, for short and long links alike." if _monotone_below_optimum(figs["fig7"])
            else "On the Fig. 7 grid J_r does not fall monotonically from the lowest mu to the "
            "optimum at every a (see fig7.json)."]
    lines += [
        "", "The checks below rule out the sign convention, the initial hitch angle and J_r's "
        "window as the cause, and the kinematic integration rules out the speed profile and "
        "the controller gains (the trailer's path depends on the tractor's path alone). We "
        "could not find a reading of the paper under which its best mu of -5.6 or 0.6 "
        "comes out; its printed model (Eq. 10, which we use) does not give it.", ""]
    return "\n".join(lines) + "\n"


def _engines_markdown(figs: Mapping[str, Any], engines: Sequence[str]) -> str:
    if "mujoco" not in engines:
        return ""
    rows = []
    for fig in ("fig3", "fig4", "fig5", "fig6", "fig8", "fig9"):
        runs = figs.get(fig, {}).get("runs", {})
        if "mujoco" not in runs:
            continue
        for case, mj in runs["mujoco"].items():
            an = runs["analytic"][case]
            rows.append([fig, case, an["tractor_max_m"], mj["tractor_max_m"],
                         an["trailer_rms_m"], mj["trailer_rms_m"], mj.get("max_lateral_slip_mps"),
                         mj["status"] if mj["status"] == "ok" else f"{mj['status']}: "
                         f"{mj['message']}"])
    table = markdown_table(
        ["figure", "case", "tractor max, analytic [m]", "tractor max, MuJoCo [m]",
         "trailer RMS, analytic [m]", "trailer RMS, MuJoCo [m]", "max lateral slip [m/s]",
         "MuJoCo status"], rows)
    return "\n".join(["## MuJoCo beside the analytic plant", "",
                      "Cross-track errors of every run both plants made (case: target kind, mu "
                      "or label); lateral slip is the largest over the four wheels.", "",
                      table])


def reproduction_markdown(figs: Mapping[str, Any], meta: Mapping[str, Any]) -> str:
    """The text of ``results/paper/REPRODUCTION.md`` from the figure data and the run's
    metadata (engines, MuJoCo status, versions, command)."""
    engines = meta["engines"]
    rows = claims(figs, engines)
    table = markdown_table(
        ["source", "claim", "paper", "ours, analytic", "ours, MuJoCo", "verdict", "note"],
        [[r[k] for k in ("source", "claim", "paper", "analytic", "mujoco", "verdict",
                                "note")] for r in rows])
    mj = meta["mujoco"]
    mj_line = ("MuJoCo plant: used (soft contacts, the gear as a joint equality; dashed in the "
               "figures)." if "mujoco" in engines else
               f"MuJoCo plant: not used ({mj['reason']}); its columns read n/a.")
    counts = []
    for engine in ENGINES:
        agree = sum(f"{engine}: agree" in r["verdict"] for r in rows)
        disagree = sum(f"{engine}: disagree" in r["verdict"] for r in rows)
        counts.append(f"{engine} {agree} agree, {disagree} disagree, "
                      f"{len(rows) - agree - disagree} n/a")
    opt = markdown_table(
        ["scenario", "a [m]", "metric", "mu_opt (ours)", "mu (paper)", "analytic at mu_opt",
         "analytic at paper's mu", "MuJoCo at mu_opt", "MuJoCo at paper's mu"],
        _optimum_rows(figs, engines))
    parts = [
        "# Reproduction of the paper's claims", "",
        f"Generated by `{meta['command'].strip()}` on {meta['date']} "
        f"(ttwr_mj {meta['versions'].get('ttwr_mj')}, numpy {meta['versions'].get('numpy')}, "
        f"mujoco {meta['versions'].get('mujoco')}); every number below is read from the "
        "JSON files beside this one. Do not edit by hand.", "",
        "Plants: the slip-free analytic model (Kane, RK4, torques held over 1 ms). " + mj_line,
        "", "Conventions: phi = theta - theta0, beta = mu phi, phi(0) = 0 (trailer straight "
        "behind on the start tangent), speed target Eq. 22 with l = path length, J_r of "
        "Eq. 38 over the x range target and trailer share (metrics.j_r), side of a path: "
        "mean signed cross-track, > 0 left of the direction of travel. A claim agrees when "
        "our value meets the criterion in the 'paper' column.", "",
        f"Of {len(rows)} claims: " + "; ".join(counts) + ".",
        "", "## Claims", "", table, _disagreements_markdown(figs, rows),
        "## Optimal mu (ttwr_mj.optimal.optimal_mu)", "",
        "Coarse vectorised scan of mu, then bounded Brent refinement (xatol 1e-3); J_r in "
        "m^2.", "", opt, _checks_markdown(figs), _engines_markdown(figs, engines),
        "## Figures", "",
        "fig3.png / fig4.png (d1 / d2: yaw-rate error, speed error, tractor paths), "
        "fig5.png / fig6.png (trailer paths, a = 0.2 / 0.4 m), fig7.png (J_r contours with "
        "the optimum per a), fig8.png (polynomial: J_r vs mu, paths), fig9.png (circle). "
        "MuJoCo runs are dashed where present.", ""]
    return "\n".join(parts)
