"""The optimal gear per hitch of a train, and the last trailer's offset against N
(``docs/trains.md``; ``ttwr-mj trains``, files ``gears.json``, ``offsets.json``,
``offsets.png``).

compute (:func:`preset_gears`, :func:`fixed_offsets`: closed-loop runs of the slip-free
plant, on a pool of worker processes by :func:`compute`) -> verdicts (:func:`verdicts`:
whether 1/2 stays optimal on each hitch) -> figure and files (:func:`offsets_figure`,
:func:`write`).

The trains are each preset's robot pulling N copies of its own trailer
(:func:`~ttwr_mj.studies.optimal.with_gears`), driven by the paper's controller with the
paper's torque sources (:data:`ACTUATOR`: the presets' motors, sized for one trailer,
saturate on the cycloid with three, and the gears would then answer for the drives). The
error of a trailer is its cross-track RMS (:data:`METRIC`), after the first lap on the
circle (:func:`settle_of`: the steady circles of ``docs/model.md`` section 10) and over
the whole path on the others, as the one-trailer optimum scores it. Per preset:

- the one-trailer optimum (:func:`~ttwr_mj.studies.optimal.optimal_mu`, a scan of
  :data:`SCAN` gears over :data:`~ttwr_mj.studies.optimal.MU_BOUNDS` then Brent);
- for each N of :data:`TRAINS`: the errors at mu = 0 and at 1/2 on every hitch, and the
  optimum of each objective (:func:`~ttwr_mj.studies.optimal.optimal_gears`, Nelder-Mead to
  :data:`XATOL`) from the best of the one-trailer optimum, 0 and 1/2 on every hitch;
- for each N of :data:`OFFSET_TRAINS`: the last trailer's error at mu = 0 and at 1/2.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from dataclasses import asdict, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ttwr_mj.core.curves import Circle
from ttwr_mj.jobs.files import atomic_write_json
from ttwr_mj.jobs.pool import LocalExecutor
from ttwr_mj.output.figures import pyplot, save_figure
from ttwr_mj.sim.config import PRESETS, preset
from ttwr_mj.sim.provenance import provenance
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.optimal import (
    MU_BOUNDS,
    OBJECTIVES,
    TrainErrors,
    combine,
    optimal_gears,
    optimal_mu,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "ACTUATOR",
    "FILES",
    "FIXED",
    "METRIC",
    "OFFSET_TRAINS",
    "SCAN",
    "TRAINS",
    "XATOL",
    "compute",
    "fixed_offsets",
    "offsets_figure",
    "preset_gears",
    "settle_of",
    "train_scenario",
    "verdicts",
    "write",
]

#: The trains whose gears are searched, and those whose offsets at fixed gears are drawn.
TRAINS = (2, 3)
OFFSET_TRAINS = (1, 2, 3, 4, 5)
#: The drives of every run: the paper's unlimited torque sources (module notes).
ACTUATOR = "ideal"
#: Each trailer's error: cross-track RMS [m].
METRIC = "rms"
#: Gears of the one-trailer scan; tolerance on each mu (one trailer's Brent and the
#: train's simplex); most runs of one train's search per objective.
SCAN = 12
XATOL = 2e-2
MAX_RUNS = 60
#: ``--quick`` (tests): one preset, the trains of two, fewer and coarser runs.
QUICK = {"presets": ("cycloid",), "trains": (2,), "offset_trains": (1, 2), "scan": 4,
         "xatol": 0.2, "max_runs": 6}
#: The files :func:`write` writes.
FILES = ("gears.json", "offsets.json", "offsets.png")
#: The one-trailer answer on a circle (docs/model.md section 10).
HALF = 0.5
#: The fixed gears, the same on every hitch, by the names the files give them.
FIXED = {"zero": 0.0, "half": HALF}


def settle_of(scenario: Scenario) -> float:
    """Tractor arc length [m] before which the errors are not scored: one lap on a circle
    (the steady state), none on the other paths."""
    return 2.0 * math.pi * scenario.path.radius if isinstance(scenario.path, Circle) else 0.0


def train_scenario(name: str) -> Scenario:
    """The preset ``name`` driven by :data:`ACTUATOR`."""
    return replace(preset(name), actuator=ACTUATOR)


def _finite(x: float) -> float | None:
    """``x``, or None (JSON null) for a run that failed or left the path (+inf)."""
    return float(x) if math.isfinite(x) else None


def fixed_offsets(name: str, trailers: int) -> dict[str, Any]:
    """Each trailer's error on the preset ``name`` with ``trailers`` trailers at mu = 0 and
    at 1/2 on every hitch (two runs, :data:`FIXED`): ``{"zero": [...], "half": [...]}`` [m],
    None where a run failed or left the path, and the tractor's (``tractor``)."""
    cpu = time.process_time()
    sc = train_scenario(name)
    errors = TrainErrors(sc, METRIC, settle_of(sc))
    return {**{key: [_finite(e) for e in errors([m] * trailers)] for key, m in FIXED.items()},
            "tractor": {key: _finite(errors.tractor([m] * trailers))
                        for key, m in FIXED.items()},
            "cpu_s": time.process_time() - cpu}


def one_trailer(name: str, scan: int, xatol: float) -> dict[str, Any]:
    """The one-trailer optimum on the preset ``name`` (:func:`optimal_mu`)."""
    cpu = time.process_time()
    sc = train_scenario(name)
    opt = optimal_mu(sc, METRIC, scan=np.linspace(*MU_BOUNDS, scan), xatol=xatol,
                     settle=settle_of(sc))
    return {"mu": opt.mu, "error": _finite(opt.error), "at_edge": opt.at_edge,
            "evaluations": opt.evaluations + len(opt.scan_mu), "xatol": opt.xatol,
            "cpu_s": time.process_time() - cpu}


def preset_gears(name: str, trailers: int, one: float, xatol: float = XATOL,
                 max_runs: int = MAX_RUNS) -> dict[str, Any]:
    """The gears of the preset ``name`` with ``trailers`` trailers: the errors at mu = 0,
    1/2 and at ``one`` (the one-trailer optimum) on every hitch, and for each objective the
    optimum from the best of the three (JSON-ready, module notes)."""
    cpu = time.process_time()
    sc = train_scenario(name)
    errors = TrainErrors(sc, METRIC, settle_of(sc))
    starts = {**FIXED, "one_trailer": one}
    fixed = {key: [_finite(e) for e in errors([m] * trailers)] for key, m in starts.items()}
    tractor = {key: _finite(errors.tractor([m] * trailers)) for key, m in starts.items()}
    out: dict[str, Any] = {"scenario": name, "trailers": trailers, "at": fixed,
                           "tractor_at": tractor, "objectives": {}}
    for objective in OBJECTIVES:
        scores = {key: combine(errors([m] * trailers), objective) for key, m in starts.items()}
        best = min(scores, key=scores.get)
        if not math.isfinite(scores[best]):
            out["objectives"][objective] = {"mu": None, "start": None,
                                            "note": "every start failed or left the path"}
            continue
        opt = optimal_gears(errors, [starts[best]] * trailers, objective, xatol=xatol,
                            max_runs=max_runs)
        out["objectives"][objective] = {
            **{k: v for k, v in asdict(opt).items() if k not in ("errors", "error")},
            "start_from": best, "errors": [_finite(e) for e in opt.errors],
            "error": _finite(opt.error),
            "error_at": {key: _finite(s) for key, s in scores.items()},
            "tractor": _finite(errors.tractor(opt.mu)),
        }
    out["runs"], out["cpu_s"] = errors.runs, time.process_time() - cpu
    return out


def verdicts(gears: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """For each train and objective: whether each hitch's optimum is 1/2 (within the
    search's final spread plus its tolerance) and how much the optimum gains on all-1/2."""
    out = []
    for g in gears:
        for objective, opt in g["objectives"].items():
            if opt["mu"] is None:
                out.append({"scenario": g["scenario"], "trailers": g["trailers"],
                            "objective": objective, "half_optimal": None})
                continue
            band = opt["spread"] + opt["xatol"]
            half = opt["error_at"]["half"]
            out.append({
                "scenario": g["scenario"], "trailers": g["trailers"], "objective": objective,
                "band": band,
                "half_optimal": [abs(m - HALF) <= band for m in opt["mu"]],
                "gain_over_half": None if half is None or opt["error"] is None
                else 1.0 - opt["error"] / half,
            })
    return out


def compute(presets: Sequence[str] = PRESETS, *, trains: Sequence[int] = TRAINS,
            offset_trains: Sequence[int] = OFFSET_TRAINS, scan: int = SCAN,
            xatol: float = XATOL, max_runs: int = MAX_RUNS, workers: int = 2
            ) -> dict[str, Any]:
    """Every run of the study on ``workers`` processes: the one-trailer optima and the fixed
    offsets first, each preset's trains once its one-trailer optimum is known."""
    longest = sorted(presets, key=lambda name: -train_scenario(name).duration)
    executor = LocalExecutor(workers, preload=[__name__])
    try:  # the longest runs first, so that the workers end together
        ones = {name: executor.submit(one_trailer, name, scan, xatol) for name in longest}
        fixed = {(name, n): executor.submit(fixed_offsets, name, n) for name in longest
                 for n in sorted(offset_trains, reverse=True) if n not in trains}
        gears: dict[tuple[str, int], Future] = {}
        waiting = dict(ones)
        while waiting:
            done, _ = wait(waiting.values(), return_when=FIRST_COMPLETED)
            for name in [k for k, f in waiting.items() if f in done]:
                mu = waiting.pop(name).result()["mu"]
                for n in sorted(trains, reverse=True):
                    gears[(name, n)] = executor.submit(preset_gears, name, n, mu, xatol,
                                                       max_runs)
        results = {"one_trailer": {name: f.result() for name, f in ones.items()},
                   "fixed": {key: f.result() for key, f in fixed.items()},
                   "gears": [gears[(name, n)].result() for name in presets for n in trains]}
    except BaseException:
        executor.close(abort=True)
        raise
    executor.close()
    for g in results["gears"]:  # the trains searched have their fixed gears' errors (their
        # runs' time is the search's)
        results["fixed"][(g["scenario"], g["trailers"])] = {
            **{k: g["at"][k] for k in FIXED},
            "tractor": {k: g["tractor_at"][k] for k in FIXED}, "cpu_s": 0.0}
    return results


def offsets(results: dict[str, Any]) -> list[dict[str, Any]]:
    """The last trailer's error against N per preset: at mu = 0, at 1/2 and at the optimum
    of the sum (the one-trailer optimum for N = 1)."""
    rows = []
    for (name, n), fixed in sorted(results["fixed"].items()):
        row = {"scenario": name, "trailers": n, "mu_0": fixed["zero"][-1],
               "mu_half": fixed["half"][-1], "optimum": None,
               "tractor_mu_0": fixed["tractor"]["zero"],
               "tractor_mu_half": fixed["tractor"]["half"]}
        if n == 1:
            row["optimum"] = results["one_trailer"][name]["error"]
        for g in results["gears"]:
            opt = g["objectives"]["sum"]
            if (g["scenario"], g["trailers"]) == (name, n) and opt["mu"] is not None:
                row["optimum"] = opt["errors"][-1]
        rows.append(row)
    return rows


def offsets_figure(rows: Sequence[dict[str, Any]]) -> Figure:
    """The last trailer's offset against N, one panel per preset (log scale); the N at which
    no run stayed on the path are named in the panel."""
    names = list(dict.fromkeys(r["scenario"] for r in rows))
    fig, axes = pyplot().subplots(1, len(names), figsize=(4.2 * len(names), 3.6), squeeze=False)
    styles = {"mu_0": ("mu = 0", "o-"), "mu_half": ("mu = 1/2", "s-"),
              "optimum": ("optimum (sum)", "^--")}
    for ax, name in zip(axes[0], names, strict=True):
        mine = [r for r in rows if r["scenario"] == name]
        for key, (label, style) in styles.items():
            pts = [(r["trailers"], r[key]) for r in mine if r[key] is not None]
            if pts:
                ax.semilogy(*zip(*pts, strict=True), style, label=label)
        lost = [r["trailers"] for r in mine if all(r[key] is None for key in styles)]
        if lost:
            ax.text(0.5, 0.5, f"N = {', '.join(map(str, lost))}: every run left the path",
                    transform=ax.transAxes, ha="center", fontsize=8)
        ax.set_title(name)
        ax.set_xlabel("trailers N")
        ax.set_xticks(sorted({r["trailers"] for r in mine}))
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("last trailer's cross-track RMS [m]")
    axes[0][0].legend()
    fig.tight_layout()
    return fig


def write(out: str | Path, command: str, quick: bool = False, workers: int = 2
          ) -> dict[str, Any]:
    """Run the study (``quick``: :data:`QUICK`) and write :data:`FILES` into ``out``;
    return the gears' record."""
    out = Path(out)
    options: dict[str, Any] = dict(QUICK) if quick else {
        "presets": PRESETS, "trains": TRAINS, "offset_trains": OFFSET_TRAINS, "scan": SCAN,
        "xatol": XATOL, "max_runs": MAX_RUNS}
    results = compute(options["presets"], trains=options["trains"],
                      offset_trains=options["offset_trains"], scan=options["scan"],
                      xatol=options["xatol"], max_runs=options["max_runs"], workers=workers)
    settings = {**{k: list(v) if isinstance(v, tuple) else v for k, v in options.items()},
                "actuator": ACTUATOR, "metric": METRIC, "mu_bounds": list(MU_BOUNDS),
                "settle_m": {name: settle_of(train_scenario(name))
                             for name in options["presets"]}}
    made = provenance(command)
    cpu = sum(r["cpu_s"] for r in [*results["one_trailer"].values(),
                                    *results["fixed"].values(), *results["gears"]])
    record = {"settings": settings, "cpu_s": cpu, "one_trailer": results["one_trailer"],
              "gears": results["gears"], "verdicts": verdicts(results["gears"]),
              "provenance": made}
    rows = offsets(results)
    atomic_write_json(out / "gears.json", record)
    atomic_write_json(out / "offsets.json", {"settings": settings, "offsets": rows,
                                             "provenance": made})
    save_figure(offsets_figure(rows), out / "offsets.png")
    return record
