"""The tyre-force plant against the slip-free plant (``docs/tyre.md``): the numbers its page
quotes, made by one command (``ttwr-mj tyre``).

- **The deviation at friction 1** (:func:`deviations`): each preset on the slip-free plant and
  on the tyre plant at the published points of the tyres' stiffness (the soft end, the
  defaults and the stiff end of :data:`PUBLISHED`), the whole runs, one batch per preset; the
  measure of ``ttwr-mj validate --engine analytic tyre``
  (:func:`ttwr_mj.core.metrics.deviation`).
- **The convergence rate** (:func:`ladder`, :func:`fit_slope`): the stiff end and
  :data:`STIFFER` multiples of it (both stiffnesses scaled together, so C_x / C_alpha and the
  relaxation length stay), on the first :data:`LADDER_T_END` seconds of each preset (the
  stiffest rungs need more Runge-Kutta substeps, which the whole batch then takes); the slope
  of log deviation against log C with its interval, about -1.
- **The onsets** (:func:`~ttwr_mj.studies.tyre.onset.tyre_onset`) against the Coulomb
  estimate, within the creep tolerance.
- **Steady cornering** (:func:`cornering`): the trailer's lateral slip and slip angle on the
  circle at the defaults against the linear-tyre formula, and its radius against the
  slip-free one moved out by a alpha_0.

compute: :func:`run_study` -> verdicts: :func:`fit_slope`, :func:`cornering` -> figure and
markdown: :mod:`~ttwr_mj.studies.tyre.report`; :func:`write` puts them in a folder.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ttwr_mj.core.curves import Circle
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import circle_steady_state, contact_metrics, deviation
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.plants.tyre.params import TyreParams
from ttwr_mj.sim.engines import ANALYTIC, TYRE
from ttwr_mj.sim.provenance import provenance
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.cross_validation import TYRE_RANGE
from ttwr_mj.studies.tyre.onset import check_grid, tyre_onset
from ttwr_mj.studies.tyre.report import write_files

_DEFAULTS = {f.name: f.default for f in fields(TyreParams)}
#: The published points of the tyres' stiffnesses [N/rad, N] (``docs/tyre.md``, "Parameters"):
#: the soft and the stiff end of the range the sources give and the defaults between them.
PUBLISHED: dict[str, dict[str, float]] = {
    "soft": TYRE_RANGE["soft"],
    "defaults": {k: float(_DEFAULTS[k]) for k in ("cornering_stiffness",
                                                  "longitudinal_stiffness")},
    "stiff": TYRE_RANGE["stiff"],
}
#: The ladder's rungs above the published range: multiples of its stiff end.
STIFFER = (3.0, 10.0, 30.0)
#: The largest multiple (its batch takes 6 substeps at x100, about 18 at x1000: the cost).
MAX_STIFFER = 1000.0
#: The ladder's runs [s]: the first seconds of each preset (the ramp and the first turns),
#: which keeps the batch at the stiffest rung's substeps within about two minutes.
LADDER_T_END = 5.0
#: The slope's interval: a two-sided confidence level of the least-squares fit.
CONFIDENCE = 0.95
#: The tyre runs' contact metrics a row keeps (:func:`ttwr_mj.core.metrics.contact_metrics`).
CONTACT = ("max_lateral_slip_mps", "max_longitudinal_slip_mps", "max_friction_use")
#: The steady cornering's preset.
CORNERING = "circle"


def rung_name(multiple: float) -> str:
    """The name of a ladder rung: ``stiff`` or ``stiff-x<multiple>`` (no space: a quote's key
    names it, ``tests/test_quotes.py``)."""
    return "stiff" if multiple == 1.0 else f"stiff-x{multiple:g}"


def check_stiffer(multiples: Sequence[float]) -> list[float]:
    """The ladder's multiples of the stiff end: at least two (the fit of three rungs has an
    interval), each > 1 and <= :data:`MAX_STIFFER`; ParameterError naming ``--stiffer``."""
    bad = [m for m in multiples if not (math.isfinite(m) and 1.0 < m <= MAX_STIFFER)]
    if bad or len(multiples) < 2:
        raise ParameterError(
            f"--stiffer = {list(multiples)!r} is out of range: two or more multiples of the "
            f"stiff end of the published range, each in (1, {MAX_STIFFER:g}]"
            + (f" ({bad[0]!r} is not)" if bad else ""))
    return sorted(float(m) for m in multiples)


def with_tyres(scenario: Scenario, stiffness: Mapping[str, float]) -> Scenario:
    """``scenario`` with the tyre plant's stiffnesses set."""
    return scenario.with_settings(TYRE.name, **{k: float(v) for k, v in stiffness.items()})


def compare(scenario: Scenario, rungs: Mapping[str, Mapping[str, float]]
            ) -> tuple[list[dict[str, Any]], Trajectory, dict[str, Trajectory]]:
    """Run ``scenario`` on the slip-free plant and, as one batch, on the tyre plant at each
    rung (name -> stiffnesses); the rows (scenario, rung, stiffnesses, deviations, status),
    the slip-free run and the tyre runs by rung; a row holds the :data:`CONTACT` metrics of
    its tyre run too."""
    twin = run_scenario(scenario, ANALYTIC.name)
    runs = dict(zip(rungs, run_batch([with_tyres(scenario, s) for s in rungs.values()],
                                     TYRE.name), strict=True))
    rows = [{"scenario": scenario.name, "rung": name, **dict(rungs[name]),
             **deviation(twin, traj), **{k: contact_metrics(traj)[k] for k in CONTACT},
             "status": traj.status.value, "t_end_s": scenario.t_end}
            for name, traj in runs.items()]
    return rows, twin, runs


def ladder_rungs(multiples: Sequence[float]) -> dict[str, dict[str, float]]:
    """The stiff end and ``multiples`` of it (both stiffnesses scaled together)."""
    stiff = PUBLISHED["stiff"]
    return {rung_name(m): {k: m * v for k, v in stiff.items()} for m in (1.0, *multiples)}


def fit_slope(stiffness: Sequence[float], deviation_m: Sequence[float],
              confidence: float = CONFIDENCE) -> dict[str, float]:
    """The least-squares slope of log deviation against log stiffness and its two-sided
    ``confidence`` interval (Student's t with n - 2 degrees of freedom), from n >= 3 points
    with every value > 0."""
    c, dev = np.asarray(stiffness, float), np.asarray(deviation_m, float)
    good = np.all(np.isfinite(c) & (c > 0.0)) and np.all(np.isfinite(dev) & (dev > 0.0))
    if len(c) < 3 or len(c) != len(dev) or not good:
        raise ParameterError(f"fit_slope: {len(c)} stiffnesses and {len(dev)} deviations: "
                             "three or more of each, every value finite and > 0")
    x, y = np.log(c), np.log(dev)
    from scipy import stats

    fit = stats.linregress(x, y)
    half = float(stats.t.ppf(0.5 + confidence / 2.0, len(x) - 2) * fit.stderr)
    return {"slope": float(fit.slope), "low": float(fit.slope - half),
            "high": float(fit.slope + half), "points": len(x), "confidence": confidence}


def slopes(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per scenario of the ladder's ``rows``, the fitted slopes of the tractor's and the
    trailer's deviation against the cornering stiffness (C_x moves in proportion)."""
    out = []
    for name in dict.fromkeys(r["scenario"] for r in rows):
        mine = [r for r in rows if r["scenario"] == name]
        c = [r["cornering_stiffness"] for r in mine]
        tractor = fit_slope(c, [r["tractor_max_m"] for r in mine])
        trailer = fit_slope(c, [r["trailer_max_m"] for r in mine])
        out.append({"scenario": name, **tractor, "trailer_slope": trailer["slope"],
                    "trailer_low": trailer["low"], "trailer_high": trailer["high"]})
    return out


def cornering(scenario: Scenario, twin: Trajectory, traj: Trajectory) -> dict[str, Any]:
    """The steady cornering check on a circle (``docs/tyre.md``, "Steady cornering"), over
    the last lap: the trailer's measured lateral slip u (the mean of its two wheels') and
    slip angle atan(u / v0) against the linear-tyre formula
    u = -m_R v0 omega (v0^2 - omega^2 d^2 / 4) / (2 C_alpha v0), with omega and v0 = omega R_Q
    of the slip-free run; and the trailer's radius against the slip-free one plus
    a |alpha_0| (the axle's slip angle swung over the link, to first order; the tractor's own
    creep is not in it)."""
    if not isinstance(scenario.path, Circle):
        raise ParameterError(f"cornering: scenario {scenario.name!r} is not on a circle")
    robot, tyre = scenario.robot, scenario.settings_for(TYRE.name)
    lap = 2.0 * math.pi * scenario.path.radius
    slip_free = circle_steady_state(scenario.path, twin)
    last = twin["s"] >= twin["s"][-1] - lap
    omega = float(np.mean(twin["omega"][last]))
    v0 = omega * slip_free["trailer_radius_m"]
    load = (robot.trailer_mass + 2.0 * robot.wheel_mass) * v0 * omega
    u = -load * (v0 ** 2 - omega ** 2 * robot.track ** 2 / 4.0) / (
        2.0 * tyre.cornering_stiffness * v0)
    mine = traj["s"] >= traj["s"][-1] - lap
    measured = float(np.mean(0.5 * (traj["lat_slip_trailer_right"][mine]
                                    + traj["lat_slip_trailer_left"][mine])))
    radius = circle_steady_state(scenario.path, traj)["trailer_radius_m"]
    alpha = math.atan(u / v0)
    predicted_radius = slip_free["trailer_radius_m"] + robot.link_length * abs(alpha)
    return {"scenario": scenario.name, "v0_mps": v0, "omega_radps": omega,
            "lateral_slip_mps": measured, "lateral_slip_formula_mps": u,
            "slip_angle_rad": math.atan(measured / v0), "slip_angle_formula_rad": alpha,
            "trailer_radius_m": radius,
            "trailer_radius_slip_free_m": slip_free["trailer_radius_m"],
            "trailer_radius_formula_m": predicted_radius,
            "cornering_stiffness": tyre.cornering_stiffness}


def run_study(scenarios: Sequence[Scenario], multiples: Sequence[float] = STIFFER, *,
              ladder_t_end: float = LADDER_T_END, points: int = 8, rounds: int = 2,
              progress: bool = False) -> dict[str, Any]:
    """Every part of the study on ``scenarios`` (the presets; the cornering check on the
    circle among them), JSON-ready: the deviations at the published points, the ladder's
    rows (runs cut at ``ladder_t_end`` [s] or their own end, the earlier) and slopes, the
    onsets (``points`` and ``rounds`` of :func:`~ttwr_mj.studies.tyre.onset.tyre_onset`)
    and the cornering check (None without the circle)."""
    multiples = check_stiffer(multiples)
    if not (math.isfinite(ladder_t_end) and ladder_t_end > 0.0):
        raise ParameterError(f"--ladder-t-end = {ladder_t_end!r} is out of range: the "
                             "ladder's runs [s], a finite number > 0")
    check_grid(points, rounds)
    published, ladder, onsets, turn = [], [], [], None
    for sc in scenarios:
        if progress:
            print(f"tyre: {sc.name}", flush=True)
        rows, twin, runs = compare(sc, PUBLISHED)
        published += rows
        if sc.name == CORNERING:
            turn = cornering(sc, twin, runs["defaults"])
        short = replace(sc, t_end=min(sc.t_end, ladder_t_end))
        ladder += compare(short, ladder_rungs(multiples))[0]
        onsets.append(tyre_onset(sc, points=points, rounds=rounds).summary())
    return {"published": PUBLISHED, "stiffer": multiples, "ladder_t_end_s": ladder_t_end,
            "deviation": published, "ladder": ladder, "slopes": slopes(ladder),
            "onsets": onsets, "cornering": turn}


#: The files :func:`write` writes (patterns, relative to its folder).
FILES = ("summary.json", "summary.md", "convergence.png")


def write(out: str | Path, study: Mapping[str, Any], command: str | None = None
          ) -> dict[str, Any]:
    """Write ``summary.json`` (the study with the provenance of ``command``), ``summary.md``
    and ``convergence.png`` (:mod:`~ttwr_mj.studies.tyre.report`); return the summary."""
    return write_files(Path(out), {**study, "provenance": provenance(command)})
