"""The steering coefficient mu that keeps the trailer closest to the target curve.

The paper tunes mu by hand ("an appropriate steering angle coefficient is obtained by means of
a parameter tuning", Section 7). Here it is found by optimisation on the slip-free plant: a
coarse scan of mu, all cases in one vectorised run
(:func:`ttwr_mj.sim.run.run_batch`), then a bounded scalar refinement (Brent)
between the neighbours of the best scan point, each evaluation a closed-loop run. The error is
the trailer's cross-track error (RMS) or the paper's J_r (Eq. 38). Any plant can evaluate a
given mu (:func:`trailer_error_at`), so the optimum found on the analytic plant can be checked
on MuJoCo.

On a circle the answer is known in closed form (:func:`circle_mu`).

A train of N copies of the trailer (:func:`with_gears`) has one gear per hitch:
:func:`optimal_gears` finds the vector (mu_0 .. mu_{N-1}) that minimises the sum or the
largest of the trailers' errors (:data:`OBJECTIVES`; :class:`TrainErrors`, each trailer by
:func:`trailer_error`) by a bounded Nelder-Mead search from the one-trailer optimum
(``docs/trains.md``). On a circle every mu_k = 1/2 puts every trailer on the tractor's
circle (``docs/model.md`` section 10).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.optimize import minimize, minimize_scalar

from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import ParameterError, PathError
from ttwr_mj.core.metrics import cross_track, j_r
from ttwr_mj.core.regime import covered_path
from ttwr_mj.core.topology import require_trailer_count
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.sim import engines
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario

#: Error measures of the trailer's path: RMS cross-track [m] or J_r of Eq. 38 [m^2].
METRICS = ("rms", "jr")
#: Default search interval of mu: Fig. 7's lower end, and below the stiff limit mu -> 1.
MU_BOUNDS = (-8.0, 0.9)


def check_metric(name: str) -> str:
    """Return ``name`` if it is one of :data:`METRICS`, else raise ParameterError."""
    if name not in METRICS:
        raise ParameterError(f"metric = {name!r} is not one of {', '.join(METRICS)}")
    return name


def trailer_error(path: Curve, traj: Trajectory, metric: str = "rms",
                  settle: float = 0.0, trailer: int = 0) -> float:
    """Trailer ``trailer``'s error against ``path`` (k = 0, the first, by default; its axle
    midpoint Q_k, :meth:`~ttwr_mj.core.trajectory.Trajectory.trailer_xy`): RMS of
    :func:`~ttwr_mj.core.metrics.cross_track` over the samples [m] (``"rms"``) or
    :func:`~ttwr_mj.core.metrics.j_r` [m^2] (``"jr"``).

    ``settle`` [m]: the samples where the tractor has travelled less than this arc length
    are left out (the transient from the initial hitch angle; one lap on a circle measures
    the steady state). A run that did not cover its path (it failed, stopped at the
    singularity or ended short: :func:`ttwr_mj.core.regime.covered_path`) scores +inf, as
    do a run that ended before ``settle`` and J_r on a trailer path that is not a graph y(x).
    """
    check_metric(metric)
    if f"x{trailer}" not in traj.columns:
        trains = sum(1 for c in traj.columns if c.startswith("x") and c[1:].isdigit())
        raise ParameterError(owner="trailer_error", field="trailer", value=trailer,
                             valid=f"in [0, {trains - 1}], a trailer of the run's train")
    if not covered_path(traj):
        return math.inf
    points = traj.trailer_xy(trailer)[traj["s"] >= settle]
    if len(points) == 0:  # the run ended before the tractor reached ``settle``
        return math.inf
    if metric == "rms":
        return float(np.sqrt(np.mean(np.square(cross_track(path, points)))))
    try:
        return j_r(path, points)
    except PathError:
        return math.inf


def with_mu(scenario: Scenario, mu: float) -> Scenario:
    """``scenario`` with its robot's steering coefficient set to ``mu``."""
    return replace(scenario, robot=replace(scenario.robot, mu=float(mu)))


def trailer_error_at(scenario: Scenario, mu: float, metric: str = "rms",
                     engine: str = "analytic", settle: float = 0.0) -> float:
    """:func:`trailer_error` of one closed-loop run of ``scenario`` with ``mu`` on
    ``engine`` (a registered engine); +inf where the run failed."""
    sc = with_mu(scenario, mu)
    return trailer_error(sc.path, run_scenario(sc, engine), metric, settle)


@dataclass(frozen=True)
class OptimalMu:
    """Result of :func:`optimal_mu`.

    ``mu`` minimises ``error`` (in the unit of ``metric``, samples after ``settle`` [m] of
    tractor arc length) within the scanned interval; ``scan_mu`` and ``scan_error`` are the
    coarse scan (vectorised runs), ``evaluations`` the number of scalar runs of the
    refinement, ``xatol`` its tolerance on mu.
    """

    mu: float
    error: float
    metric: str
    settle: float
    scan_mu: tuple[float, ...]
    scan_error: tuple[float, ...]
    evaluations: int
    xatol: float = 1e-3

    @property
    def at_edge(self) -> bool:
        """Whether ``mu``, after the refinement, lies at the first or the last mu of the scan
        (within twice the refinement's tolerance): the error may fall further outside the
        scanned interval, so ``mu`` is only the best within it. A best scan point at an edge
        whose refinement moved inside is a minimum within the interval."""
        edge = min(abs(self.mu - self.scan_mu[0]), abs(self.mu - self.scan_mu[-1]))
        return edge <= 2.0 * self.xatol


def scan_errors(scenario: Scenario, mus: np.ndarray | Sequence[float], metric: str = "rms",
                settle: float = 0.0, progress: Callable[[int], None] | None = None
                ) -> np.ndarray:
    """:func:`trailer_error` for each mu of ``mus`` (N,), in vectorised batches of the
    slip-free engine's ``batch_size`` (1024: one batch for any scan of the command line);
    shape (N,). ``progress(k)`` is called after each batch of k runs.

    A period of the slip-free batch costs about the same for 4 cases as for 23 (numpy's
    cost is per call, not per case), and a case's run does not depend on its batch, so the
    scan is one batch."""
    check_metric(metric)
    if metric == "jr" and scenario.path.graph() is None:
        raise PathError(f"metric 'jr' (Eq. 38) needs a path that is a graph y(x); "
                        f"{scenario.name!r} is not: use 'rms'")
    robots = [replace(scenario.robot, mu=float(m)) for m in mus]
    errors = []
    size = engines.get("analytic").batch_size
    for start in range(0, len(robots), size):
        trajs = run_batch([replace(scenario, robot=r) for r in robots[start:start + size]])
        errors += [trailer_error(scenario.path, tr, metric, settle) for tr in trajs]
        if progress is not None:
            progress(len(trajs))
    return np.array(errors)


def optimal_mu(
    scenario: Scenario, metric: str = "rms", *, scan: Sequence[float] | None = None,
    xatol: float = 1e-3, settle: float = 0.0, progress: Callable[[int], None] | None = None,
) -> OptimalMu:
    """The mu in [min(scan), max(scan)] that minimises the trailer's error on ``scenario``
    (slip-free plant; link length, path and everything else as in the scenario).

    Parameters
    ----------
    scenario:
        The run; its ``robot.mu`` is ignored.
    metric:
        ``"rms"`` (cross-track RMS [m]) or ``"jr"`` (J_r, Eq. 38 [m^2]).
    scan:
        The mu of the coarse scan (at least 3, increasing, all < 1); default 23 evenly
        spaced over :data:`MU_BOUNDS`.
    xatol:
        Absolute tolerance on mu of the refinement.
    settle:
        Tractor arc length [m] before which samples are not scored (see
        :func:`trailer_error`).
    progress:
        ``progress(k)``, called after every k runs finished (each batch of the scan, then
        each run of the refinement).

    Notes
    -----
    The refinement searches between the scan neighbours of the best scan point, so it finds
    the global minimum when the error has one minimum per scan interval; the scan is kept
    as part of the result to show that.
    """
    check_metric(metric)
    check_settle(scenario, settle)
    mus = np.linspace(*MU_BOUNDS, 23) if scan is None else np.asarray(scan, dtype=float)
    if mus.ndim != 1 or len(mus) < 3 or np.any(np.diff(mus) <= 0.0) or mus[-1] >= 1.0:
        raise ParameterError(f"optimal_mu: scan = {scan!r} must hold at least 3 increasing "
                             "values of mu, all < 1")
    errors = scan_errors(scenario, mus, metric, settle, progress)
    if not np.isfinite(errors).any():
        raise ArithmeticError(f"optimal_mu: every run of the scan on {scenario.name!r} failed "
                              f"or ended before the tractor reached settle = {settle:g} m")
    best = int(np.argmin(errors))
    left, right = mus[max(best - 1, 0)], mus[min(best + 1, len(mus) - 1)]

    def refined(m: float) -> float:
        error = trailer_error_at(scenario, m, metric, settle=settle)
        if progress is not None:
            progress(1)
        return error

    res = minimize_scalar(refined, bounds=(left, right), method="bounded",
                          options={"xatol": xatol})
    mu, error = (float(res.x), float(res.fun)) if res.fun <= errors[best] else \
        (float(mus[best]), float(errors[best]))
    return OptimalMu(mu=mu, error=error, metric=metric, settle=float(settle),
                     scan_mu=tuple(float(m) for m in mus),
                     scan_error=tuple(float(e) for e in errors), evaluations=int(res.nfev),
                     xatol=float(xatol))


#: How a train's offsets combine into the one number its gears minimise: the sum of the
#: trailers' errors, or the largest.
OBJECTIVES = ("sum", "max")
#: Default tolerance on each mu_k of the train's search (the final simplex's size) and the
#: initial simplex's step from the start along each hitch.
GEARS_XATOL = 1e-2
GEARS_STEP = 0.25
#: Most closed-loop runs one search of a train's gears may ask for (scipy's ``maxfev``).
GEARS_MAX_RUNS = 200


def check_objective(name: str) -> str:
    """Return ``name`` if it is one of :data:`OBJECTIVES`, else raise ParameterError."""
    if name not in OBJECTIVES:
        raise ParameterError(owner="optimal_gears", field="objective", value=name,
                             valid=f"one of {', '.join(OBJECTIVES)}")
    return name


def check_trailers(count: int) -> int:
    """Return ``count`` if it is a number of trailers (an integer >= 1), else raise
    ParameterError."""
    return require_trailer_count("optimal_gears", count)


def with_gears(scenario: Scenario, mus: Sequence[float]) -> Scenario:
    """``scenario``'s robot pulling ``len(mus)`` copies of its own trailer, hitch k geared
    ``mus[k]`` (the robot's ``mu`` the first; any trailers of the scenario replaced)."""
    own = scenario.robot.topology.trailers[0]
    return replace(with_mu(scenario, mus[0]),
                   trailers=tuple(replace(own, mu=float(m)) for m in mus[1:]))


def combine(errors: Sequence[float], objective: str) -> float:
    """The train's error: the ``objective`` (:data:`OBJECTIVES`) of its trailers' ``errors``
    (+inf where any is)."""
    return float(sum(errors) if check_objective(objective) == "sum" else max(errors))


class TrainErrors:
    """Each trailer's :func:`trailer_error` on ``scenario`` with the gears of a vector
    (:func:`with_gears`, one closed-loop run of the slip-free plant), remembered: a vector
    asked again (a search with another objective, a table of fixed gears) costs no run.
    ``runs`` counts the runs made; ``progress(1)`` is called after each. :meth:`tractor`
    tells the tractor's own error in the same run (the controller models one trailer, so
    the trailers behind it move the tractor off its path too)."""

    def __init__(self, scenario: Scenario, metric: str = "rms", settle: float = 0.0,
                 progress: Callable[[int], None] | None = None) -> None:
        self.scenario, self.metric = scenario, check_metric(metric)
        self.settle = check_settle(scenario, settle)
        self.progress = progress
        self.runs = 0
        self._known: dict[tuple[float, ...], tuple[tuple[float, ...], float]] = {}

    def __call__(self, mus: Sequence[float]) -> tuple[float, ...]:
        """The errors of trailers 0 .. len(mus) - 1 with gears ``mus``."""
        return self._run(mus)[0]

    def tractor(self, mus: Sequence[float]) -> float:
        """The tractor's cross-track RMS [m] after ``settle`` with gears ``mus`` (+inf where
        the run did not cover its path; always RMS, whatever the metric)."""
        return self._run(mus)[1]

    def _run(self, mus: Sequence[float]) -> tuple[tuple[float, ...], float]:
        key = tuple(float(m) for m in mus)
        if key not in self._known:
            sc = with_gears(self.scenario, key)
            traj = run_scenario(sc)
            trailers = tuple(trailer_error(sc.path, traj, self.metric, self.settle, k)
                             for k in range(len(key)))
            tractor = math.inf if not covered_path(traj) else float(np.sqrt(np.mean(
                np.square(cross_track(sc.path, traj.tractor_xy()[traj["s"] >= self.settle])))))
            self._known[key] = (trailers, tractor)
            self.runs += 1
            if self.progress is not None:
                self.progress(1)
        return self._known[key]


@dataclass(frozen=True)
class OptimalGears:
    """Result of :func:`optimal_gears`.

    ``mu`` (hitch 0 first) minimises ``error``, the ``objective`` of the trailers'
    ``errors`` (in the unit of ``metric``), locally: from ``start``, within
    :data:`MU_BOUNDS` on every hitch. ``iterations`` and ``evaluations`` are the
    Nelder-Mead search's; ``converged``: it stopped because its simplex shrank to within
    ``xatol`` of ``mu`` on every hitch (``spread``, the final simplex's largest distance from
    ``mu`` along any hitch), not on its budget of runs. ``at_bound`` says, per hitch,
    whether its gear lies within ``xatol`` of :data:`MU_BOUNDS`: the error may fall further
    outside them.
    """

    mu: tuple[float, ...]
    errors: tuple[float, ...]
    error: float
    objective: str
    metric: str
    settle: float
    start: tuple[float, ...]
    iterations: int
    evaluations: int
    converged: bool
    spread: float
    xatol: float
    at_bound: tuple[bool, ...]


def optimal_gears(
    errors: TrainErrors, start: Sequence[float], objective: str = "sum", *,
    xatol: float = GEARS_XATOL, step: float = GEARS_STEP, max_runs: int = GEARS_MAX_RUNS,
) -> OptimalGears:
    """The gears (mu_0 .. mu_{N-1}) of a train of N = ``len(start)`` copies of the
    scenario's trailer that minimise its ``objective`` (:data:`OBJECTIVES`) of the trailers'
    errors (``errors``, :class:`TrainErrors`, which holds the scenario, the metric and the
    settle).

    Nelder-Mead (scipy, bounded by :data:`MU_BOUNDS` on every hitch) from ``start``, its
    first simplex ``start`` and ``start`` moved by ``step`` along each hitch towards lower
    gears (away from the open-loop unstable mu > 1/2, ``docs/model.md`` section 8; forward
    where the lower bound is too near), until its simplex lies within ``xatol`` of its
    best vertex on every hitch (``fatol`` is not used: a run that fails scores +inf,
    :func:`trailer_error`, and a vertex there is simply the worst). It is a local search:
    the gears it returns are the best near ``start`` (a train that fails or leaves the path
    over a region of gears walls the search in); :func:`optimal_mu` on one trailer, whose
    scan covers :data:`MU_BOUNDS`, gives the start the study and the command use.

    Raises ParameterError for a bad ``objective`` or ``start`` (a gear outside
    :data:`MU_BOUNDS`), ArithmeticError where every run of the first simplex failed.
    """
    check_objective(objective)
    x0 = np.asarray(start, dtype=float)
    lo, hi = MU_BOUNDS
    if x0.ndim != 1 or len(x0) < 1 or not np.all((x0 >= lo) & (x0 <= hi)):
        raise ParameterError(owner="optimal_gears", field="start", value=tuple(start),
                             valid=f"at least one mu, each in [{lo:g}, {hi:g}]")
    simplex = [x0] + [x0 + np.where(np.arange(len(x0)) == k,
                                    -step if x0[k] - step >= lo else step, 0.0)
                      for k in range(len(x0))]

    def train(mus: np.ndarray) -> float:
        return combine(errors(mus), objective)

    if not any(math.isfinite(train(x)) for x in simplex):
        raise ArithmeticError(f"optimal_gears: every run of the first simplex about mu = "
                              f"({', '.join(f'{m:.4g}' for m in x0)}) on "
                              f"{errors.scenario.name!r} failed or left the path (with the "
                              f"{errors.scenario.actuator} actuators)")
    res = minimize(train, x0, method="Nelder-Mead", bounds=[MU_BOUNDS] * len(x0),
                   options={"initial_simplex": np.array(simplex), "xatol": xatol,
                            "fatol": math.inf, "maxfev": max_runs})
    mu = tuple(float(m) for m in res.x)
    spread = float(np.max(np.abs(res.final_simplex[0] - res.x)))
    return OptimalGears(mu=mu, errors=errors(mu), error=float(res.fun), objective=objective,
                        metric=errors.metric, settle=errors.settle,
                        start=tuple(float(m) for m in x0), iterations=int(res.nit),
                        evaluations=int(res.nfev), converged=bool(res.success),
                        spread=spread, xatol=float(xatol),
                        at_bound=tuple(bool(min(m - lo, hi - m) <= xatol) for m in mu))


def check_settle(scenario: Scenario, settle: float) -> float:
    """Return ``settle`` [m] if it is a tractor arc length on the scenario's path, in
    [0, path length), else raise ParameterError."""
    length = scenario.path.length
    if isinstance(settle, bool) or not isinstance(settle, int | float) \
            or not (math.isfinite(settle) and 0.0 <= settle < length):
        raise ParameterError(
            f"is out of range: must be in [0, {length:.6g}) m, a tractor arc length on the "
            f"{scenario.name!r} path, so that samples remain after it", owner="optimal_mu",
            field="settle", value=settle, valid=f"in [0, {length:.6g})")
    return float(settle)


def circle_mu(radius: float, link: float) -> float:
    """The mu that puts the trailer on the tractor's circle in steady state: 1/2 for any
    link length a < 2R.

    With P and Q both on the circle of radius R about C, the triangle C-Q-P is isosceles
    (|CQ| = |CP| = R, |QP| = a). Let 2 alpha be its angle at C, so sin(alpha) = a / (2R).
    The velocity of each point on the circle is perpendicular to its radius, so the chord QP
    makes the angle alpha with the trailer's velocity at Q and with the tractor's heading at
    P (equal base angles pi/2 - alpha): beta = alpha (Definition 1). The headings theta0 and
    theta are the tangent directions at Q and P, which differ by the central angle: phi =
    theta - theta0 = 2 alpha. Hence beta = phi / 2, mu = 1/2, whatever a. In the formulas of
    :meth:`~ttwr_mj.core.model.SlipFreeModel.circle_steady_state`: sin(phi) / cos(phi/2) =
    2 sin(phi/2) = a / R and R0 = a sin(phi/2) + sqrt(R^2 - a^2 cos^2(phi/2)) = R. The chord
    exists for a < 2R (at a = 2R, beta = pi/2, the model's singularity). The paper states the
    sufficient condition a < R (Section 6.3).
    """
    if not (math.isfinite(radius) and radius > 0.0):
        raise ParameterError(f"circle_mu: radius = {radius!r} must be a finite number > 0")
    if not (math.isfinite(link) and 0.0 < link < 2.0 * radius):
        raise ParameterError(
            f"circle_mu: link = {link!r} m must be in (0, 2R) = (0, {2.0 * radius!r}) m: "
            "the chord QP of the circle is at most its diameter"
        )
    return 0.5
