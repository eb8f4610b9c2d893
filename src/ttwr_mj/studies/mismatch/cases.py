"""A model-mismatch Monte Carlo, computed: the design of its cases, the case function the
crash-safe sweep runner calls, and the numbers each case reports.

Every case runs the nominal scenario with the paper's controller computed from the *nominal*
robot, on a plant whose parameters are drawn from their spreads
(:mod:`~ttwr_mj.studies.mismatch.spreads`): the batched slip-free plant
or the batched MuJoCo plant (:func:`ttwr_mj.sim.run.run_batch`, on any registered engine),
with ``controller_robot`` = the nominal robot.

Design
------
The unit coordinates come from one scrambled, seeded Sobol' sequence of dimension 2d (d
sampled parameters; :func:`unit_design`): its first d columns are the matrix A, the other d
the matrix B. The Monte Carlo cases are the N rows of A (N is ``--cases``); the sensitivity
analysis adds Saltelli's design (Saltelli et al. 2010): the rows of B and, per parameter i,
the rows of AB_i (A with column i taken from B), N (d + 1) runs more. One more case runs the
nominal robot. The first N points of the sequence do not depend on N (a sequence drawn to
the next power of two and cut), so a larger N extends a smaller one with the same seed, and
its finished cases are skipped on ``--resume``; the index convergence
(:func:`~ttwr_mj.studies.mismatch.stats.index_convergence`) reads the indices of every
smaller N off the same runs.

The one-at-a-time runs (``oat``) spread one parameter alone: per named parameter i, N runs
with the nominal robot except parameter i, drawn from column i of A (the same values the
Monte Carlo cases draw for it).

Every run records, besides its metrics, the tractor's largest distance to the path
(``peak_offset_m``) and the status it has when judged with the widest path tolerance of the
failure curve (``status_tolerant``, :data:`WIDEST_TOLERANCE`): with those two, the run's
status at any tolerance up to that one is known without running it again
(:func:`status_at`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import contact_metrics, path_metrics
from ttwr_mj.core.regime import CRITERIA, judge
from ttwr_mj.core.trajectory import Status, Trajectory
from ttwr_mj.jobs.cases import MAX_CASES, Outcome, Sweep, batch_slots, deadline
from ttwr_mj.sim import engines
from ttwr_mj.sim.config import named_scenario
from ttwr_mj.sim.run import run_batch
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.mismatch.spreads import (
    Spread,
    SpreadValue,
    check_scale,
    plant_scenario,
    resolve_spreads,
)

#: The statuses of a run that stayed on the path: it rolled (``ok``) or slipped to the end,
#: or was still moving along it when its time limit ended it (``incomplete``: ``--t-end``
#: shorter than the path takes).
FINISHED = frozenset({Status.OK, Status.SLIPPED, Status.INCOMPLETE})


def finished(status: str | Status) -> bool:
    """Whether a run with ``status`` finished on the path (:data:`FINISHED`); any other run
    (lost, stalled, diverged, jackknifed, an error or a timeout) counts as a failure of the
    controller or of the run."""
    return Status(status) in FINISHED


#: The widest path tolerance [m] of the failure curve (``stats.TOLERANCES``): every run is
#: judged again with it (``status_tolerant``), so that its status at any tolerance up to
#: this one follows from its peak offset (:func:`status_at`).
WIDEST_TOLERANCE = 0.5
#: The statuses :func:`ttwr_mj.core.regime.judge` gives a run whose loop ended normally: only
#: these depend on the path tolerance; a run that stopped on a failure keeps its status.
JUDGED = frozenset({Status.OK, Status.SLIPPED, Status.LOST, Status.STALLED, Status.INCOMPLETE})


def status_at(tolerance: float, status: str, peak_offset: float | None,
              status_tolerant: str | None) -> Status:
    """The status a run would have been judged with at the path ``tolerance`` [m] (at most
    :data:`WIDEST_TOLERANCE`), from its recorded ``status`` (at the default tolerance),
    ``peak_offset`` [m] and ``status_tolerant``: ``lost`` when its tractor got farther than
    ``tolerance`` from the path, else its status at the widest tolerance (the judgement of a
    run that stays within the tolerance does not depend on it:
    :func:`ttwr_mj.core.regime.judge`). A run that stopped on a failure keeps its status."""
    if not 0.0 < tolerance <= WIDEST_TOLERANCE:
        raise ParameterError(f"tolerance {tolerance!r} is out of range: must be in "
                             f"(0, {WIDEST_TOLERANCE:g}] m")
    if Status(status) not in JUDGED or peak_offset is None or status_tolerant is None:
        return Status(status)
    return Status.LOST if peak_offset > tolerance else Status(status_tolerant)


#: The tracking metrics of every run [m], [m/s]; a plant with contacts adds the contact ones.
TRACKING_METRICS = ("tractor_cross_track_max_m", "tractor_cross_track_rms_m",
                    "trailer_cross_track_max_m", "trailer_cross_track_rms_m",
                    "speed_error_rms_mps")
CONTACT_METRICS = ("max_lateral_slip_mps", "max_longitudinal_slip_mps", "max_friction_use")


def metrics_of(engine: str) -> tuple[str, ...]:
    """The metrics a run on ``engine`` reports (and the summary describes)."""
    return TRACKING_METRICS + (CONTACT_METRICS if engines.get(engine).capabilities.contacts
                               else ())


@dataclass(frozen=True)
class MonteCarlo:
    """One Monte Carlo of one scenario on one engine, validated (:func:`plan_monte_carlo`).

    ``source`` names the scenario (a preset or a scenario file), ``cases`` is N, ``spreads``
    the sampled intervals, ``sensitivity`` whether Saltelli's design runs too, ``t_end`` the
    time limit at speed scale 1 (None: the scenario's), ``oat`` the parameters spread one
    at a time (N runs each), ``convergence`` the base samples (each <= N) at which the
    indices are computed again from the nested design (no more runs).
    """

    source: str
    engine: str
    cases: int
    seed: int
    spreads: tuple[Spread, ...]
    spread_scale: float
    sensitivity: bool
    t_end: float | None
    nominal: Scenario
    oat: tuple[str, ...] = ()
    convergence: tuple[int, ...] = ()

    @property
    def parameters(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.spreads)

    @property
    def metrics(self) -> tuple[str, ...]:
        return metrics_of(self.engine)

    @property
    def runs(self) -> int:
        """Runs of the plan: the nominal robot and N, or N (d + 2) with ``sensitivity``,
        and N per one-at-a-time parameter."""
        return 1 + self.cases * ((len(self.spreads) + 2 if self.sensitivity else 1)
                                 + len(self.oat))

    def configs(self) -> list[dict[str, Any]]:
        """One JSON-ready configuration per run: the nominal robot, the N rows of A, then
        (with ``sensitivity``) those of B and of each AB_i, then the N one-at-a-time runs of
        each parameter of ``oat`` (design ``OAT``: the nominal values but that parameter's,
        from its column of A). A configuration holds the sampled values and ``setup``, the
        nominal scenario's full description: the case's identity."""
        a, b, ab = unit_design(len(self.spreads), self.cases, self.seed)
        setup = json.loads(json.dumps(self.nominal.describe()))
        common = {"study": "monte-carlo", "scenario": self.nominal.name, "source": self.source,
                  "engine": self.engine, "t_end": self.t_end, "seed": self.seed,
                  "setup": setup}

        def config(design: str, row: int, unit: np.ndarray | None,
                   parameter: str | None = None) -> dict[str, Any]:
            if unit is None:
                values = {s.name: s.nominal for s in self.spreads}
            else:
                values = {s.name: s.value(float(u)) if np.isfinite(u) else s.nominal
                          for s, u in zip(self.spreads, unit, strict=True)}
            return {**common, "design": design, "parameter": parameter, "row": row,
                    "values": values}

        out = [config("nominal", 0, None)]
        out += [config("A", j, a[j]) for j in range(self.cases)]
        if self.sensitivity:
            out += [config("B", j, b[j]) for j in range(self.cases)]
            for i, s in enumerate(self.spreads):
                out += [config("AB", j, ab[i, j], s.name) for j in range(self.cases)]
        for name in self.oat:
            i = self.parameters.index(name)
            alone = np.full_like(a, np.nan)  # NaN: the nominal value
            alone[:, i] = a[:, i]
            out += [config("OAT", j, alone[j], name) for j in range(self.cases)]
        return out


def unit_design(d: int, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Saltelli's matrices in the unit cube from one scrambled Sobol' sequence of dimension
    2d (seeded): A = its first d columns, B the others, AB[i] = A with column i of B.

    Returns
    -------
    A, B : ndarray (n, d)
    AB : ndarray (d, n, d)
    """
    from scipy.stats import qmc

    sobol = qmc.Sobol(2 * d, scramble=True, seed=np.random.default_rng(seed))
    points = sobol.random_base2(max(0, math.ceil(math.log2(n))))[:n]  # no unbalanced draw
    a, b = points[:, :d], points[:, d:]
    ab = np.repeat(a[None], d, axis=0)
    for i in range(d):
        ab[i, :, i] = b[:, i]
    return a, b, ab


def nominal_scenario(source: str, t_end: float | None) -> Scenario:
    """The scenario ``source`` (a preset or a scenario file) with the time limit ``t_end``."""
    sc = named_scenario(source)
    return sc if t_end is None else replace(sc, t_end=t_end)


def plan_monte_carlo(
    source: str, engine: str, cases: int, seed: int, *,
    spreads: Mapping[str, SpreadValue] | None = None, spread_scale: float = 1.0,
    sensitivity: bool = True, t_end: float | None = None, oat: Sequence[str] = (),
    convergence: Sequence[int] = (),
) -> MonteCarlo:
    """Validate a Monte Carlo before anything runs.

    Parameters
    ----------
    source:
        A preset name or a scenario file (``*.toml``): the nominal scenario.
    engine:
        A registered engine (:func:`ttwr_mj.sim.engines.names`).
    cases:
        N, the Monte Carlo cases.
    seed:
        Seed of the sampler (and of the bootstrap).
    spreads:
        Spreads that replace the defaults (:func:`~ttwr_mj.studies.mismatch.spreads.
        resolve_spreads`), e.g. from a spread file.
    spread_scale:
        Multiplies every spread about the nominal value (0: the nominal robot in every case).
    sensitivity:
        Run Saltelli's design too (N (d + 1) runs more) for the Sobol' indices.
    t_end:
        Time limit [s] at speed scale 1; None: the scenario's.
    oat:
        Sampled parameters to spread one at a time (N runs each, the rest nominal).
    convergence:
        Base samples n, 2 <= n <= ``cases``, at which the Sobol' indices are given too
        (from the first n rows of the design; needs ``sensitivity``).

    Raises
    ------
    ParameterError
        An unknown engine or scenario, ``cases`` not an integer >= 2 or more runs than
        :data:`~ttwr_mj.jobs.cases.MAX_CASES`, ``seed`` not an
        integer >= 0, a bad ``t_end``, spread or scale, an ``oat`` parameter that is not
        sampled (or named twice), a ``convergence`` rung that is not an integer in
        [2, cases] (or without ``sensitivity``), or a case whose parameters no plant
        can take (on MuJoCo: a tractor centre of mass so far off P that the yaw inertia about
        it is not positive, :func:`ttwr_mj.plants.mujoco.mjcf.tractor_com_yaw_inertia`).
    ConfigError
        A bad scenario file.
    """
    if engine not in engines.names():
        raise ParameterError(f"--engine {engine!r} is not one of {', '.join(engines.names())}")
    if isinstance(cases, bool) or not isinstance(cases, int) or cases < 2:
        raise ParameterError(f"--cases {cases!r} is out of range: must be an integer >= 2 "
                             "(the intervals need at least two cases)")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ParameterError(f"--seed {seed!r} is out of range: must be an integer >= 0")
    scale = check_scale(spread_scale)
    nominal = nominal_scenario(source, t_end)
    sampled = resolve_spreads(nominal, engine, spreads, scale)
    names = [s.name for s in sampled]
    for name in oat:
        if name not in names or list(oat).count(name) > 1:
            raise ParameterError(f"--oat {name!r}: must name each parameter once, one of the "
                                 f"sampled ones ({', '.join(names)})")
    for n in convergence:
        if isinstance(n, bool) or not isinstance(n, int) or not 2 <= n <= cases \
                or not sensitivity:
            raise ParameterError(f"--convergence {n!r} is out of range: must be an integer "
                                 f"in [2, {cases}] (--cases), with the sensitivity analysis")
    plan = MonteCarlo(source=source, engine=engine, cases=cases, seed=seed, spreads=sampled,
                      spread_scale=scale, sensitivity=sensitivity, t_end=t_end,
                      nominal=nominal, oat=tuple(oat),
                      convergence=tuple(sorted(set(convergence))))
    if plan.runs > MAX_CASES:
        per_case = plan.runs // cases
        raise ParameterError(
            f"--cases {cases!r} is out of range: must be <= {(MAX_CASES - 1) // per_case} "
            f"({per_case} runs a case here, and a study runs at most {MAX_CASES:g} cases)")
    for config in plan.configs():
        sc = plant_scenario(nominal, config["values"])
        try:
            engines.check_scenario(sc, engine)
        except ParameterError as exc:
            raise ParameterError(f"case {config['design']} {config['row']} "
                                 f"{config['values']}: {exc}") from None
    return plan


def nominal_of(config: Mapping[str, Any]) -> Scenario:
    """The nominal scenario of a case; raises ParameterError if it no longer matches
    ``setup`` (the preset changed since the Monte Carlo was planned)."""
    nominal = nominal_scenario(config["source"], config["t_end"])
    if json.loads(json.dumps(nominal.describe())) != config["setup"]:
        raise ParameterError(f"the {config['scenario']!r} scenario differs from the one the "
                             "Monte Carlo was planned with: plan it again")
    return nominal


def group_of(config: Mapping[str, Any]) -> tuple:
    """The cases of one Monte Carlo share the nominal scenario and run as batches."""
    return (config["source"], config["engine"], config["t_end"])


def run_mismatch_cases(configs: list[dict[str, Any]]) -> list[Outcome]:
    """The case function of :data:`MISMATCH_SWEEP`: the configurations' plants as one batch
    (on the sweep's slots, refilled), every case driven by the controller of the nominal
    robot."""
    first = configs[0]
    nominal = nominal_of(first)
    if any(c["setup"] != first["setup"] or group_of(c) != group_of(first) for c in configs):
        raise ParameterError("run_mismatch_cases: the cases of one call must share their "
                             "nominal scenario and engine")
    plants = [plant_scenario(nominal, c["values"]) for c in configs]
    trajs = run_batch(plants, first["engine"], deadline=deadline(),
                      controller_robot=nominal.robot, slots=batch_slots())
    return [Outcome(status=tr.status, message=tr.message,
                    metrics=case_metrics(tr, nominal, first["engine"])) for tr in trajs]


def metric_names(config: Mapping[str, Any]) -> tuple[str, ...]:
    """The metrics every run of ``config`` records (:func:`case_metrics`): resume runs a
    case file lacking one again (:attr:`ttwr_mj.jobs.cases.Sweep.metrics`)."""
    return ("t_end_s", "s_end_m", "peak_offset_m", "status_tolerant",
            *metrics_of(config["engine"]))


#: Calls of up to 2 batches' worth of cases on their slots, as the friction sweep's; the
#: batch size is the engine's (:func:`sweep_of`), MuJoCo's here.
MISMATCH_SWEEP = Sweep(name="monte-carlo", run=run_mismatch_cases, group=group_of,
                       batch_size=engines.MUJOCO.batch_size, queue=2, timeout_s=600.0,
                       metrics=metric_names)


def sweep_of(engine: str, batch: int | None = None) -> Sweep:
    """:data:`MISMATCH_SWEEP` with the batch size of ``engine`` (its
    :attr:`~ttwr_mj.sim.engines.Engine.batch_size`) or ``batch``."""
    size = engines.get(engine).batch_size if batch is None else batch
    return replace(MISMATCH_SWEEP, batch_size=size)


def case_metrics(traj: Trajectory, nominal: Scenario, engine: str) -> dict[str, Any]:
    """The numbers of one run, JSON-ready: where it ended (``t_end_s``, ``s_end_m``) and,
    for a run that finished physically, the metrics of :func:`metrics_of`: cross-track errors
    of P and Q from the target curve (:func:`ttwr_mj.core.metrics.path_metrics`), the RMS
    speed error, and on a plant with contacts the largest lateral and longitudinal wheel slip and
    friction use (:func:`ttwr_mj.core.metrics.contact_metrics`). A run that stopped early gets None
    for every metric: its shorter record must not read as good tracking. Every run also
    records ``peak_offset_m``, the tractor's largest distance to the path (the one
    :func:`ttwr_mj.core.regime.judge` compares with the path tolerance; None for an empty
    run), and ``status_tolerant``, its status judged with the path tolerance
    :data:`WIDEST_TOLERANCE` (:func:`status_at`)."""
    regime = traj.meta.get("regime", {})
    tolerant, path = traj, nominal.path
    rejudge, names = traj.status in JUDGED, metrics_of(engine)
    # the tractor's nearest path points, once for the judgement and the path metrics
    near = path.nearest(traj.tractor_xy()) if len(traj) and (rejudge or finished(traj.status)) \
        else None
    if rejudge:  # judged from scratch, as the runner judges an ended loop
        tolerant = judge(path, Trajectory(traj.data, traj.meta, Status.OK, ""),
                         replace(CRITERIA, path_tolerance=WIDEST_TOLERANCE), near=near)
    out: dict[str, Any] = {"t_end_s": float(traj["t"][-1]), "s_end_m": float(traj["s"][-1]),
                           "peak_offset_m": regime.get("tractor_off_path_max_m"),
                           "status_tolerant": str(tolerant.status)}
    if not finished(traj.status):
        return {**out, **dict.fromkeys(names)}
    pm = path_metrics(path, traj, nominal.speed_target, near)
    values = {
        "tractor_cross_track_max_m": pm["tractor"]["cross_track_max_m"],
        "tractor_cross_track_rms_m": pm["tractor"]["cross_track_rms_m"],
        "trailer_cross_track_max_m": pm["trailer"]["cross_track_max_m"],
        "trailer_cross_track_rms_m": pm["trailer"]["cross_track_rms_m"],
        "speed_error_rms_mps": pm["speed_error_rms_mps"],
        **contact_metrics(traj),
    }
    return {**out, **{k: float(values[k]) for k in names}}
