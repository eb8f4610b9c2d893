"""The paper's controller against the position-feedback baseline
(:class:`ttwr_mj.core.tracking.PoseTracker`) on the paper's three paths, on both plants, on
the bare floor (friction 1) and across an ice patch (``ttwr-mj controllers``).

compute (:func:`compare_controllers`: every run and its metrics) -> verdicts
(:func:`verdicts`: which controller tracks closer, or a tie within the runs' tie bands; which
returns to the path after the slip)
-> figure and markdown (:func:`error_figure`, :func:`report_markdown`); :func:`write`
writes the folder: ``runs.json``, ``runs.csv``, ``REPORT.md`` and ``cross_track.png``.

The grounds: ``floor`` is each preset as it ships (friction 1); ``ice`` adds one ground patch
of the size and friction of ``scenarios/ice-patch.toml`` (0.8 m along the path, 1.2 m across,
friction 0.05) centred on the path at half its length and turned with the path's heading
there (:func:`placed_patch`). On the cycloid that rule gives the file's patch (the top of the
arch, heading 0) to 2e-16 m and 5e-16 rad, and the file's patch itself is used: a slip is a
sharp event (before the baseline held its integrators only beyond rounding, that difference
alone moved its largest error from 5.1 to 8.2 mm; ``docs/choices.md``, "Controllers"). On
the circle's three laps the robot crosses the patch three times. The slip-free plant ignores
patches, so it runs the floor only.

Returning to the path: a run that slipped (:func:`ttwr_mj.core.regime.slipping`) returns
when the tractor's cross-track error comes back within :data:`RETURN_TOLERANCE` of the path
at some sample after its last slipping sample.

A user's controller (``--controller FILE.py:ClassName``, :func:`with_user`) joins the
comparison as a third controller, named by its class: every case runs it too, the figure
draws it, and each verdict's closer controller is the closest of all three (the ratios stay
the paper's over the baseline's).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import cross_track, path_metrics
from ttwr_mj.core.params import GroundPatch
from ttwr_mj.core.regime import slip_summary, slipping
from ttwr_mj.core.trajectory import APPLIED_COLUMNS, FAILURES, Trajectory
from ttwr_mj.jobs.files import atomic_write_json, atomic_write_text
from ttwr_mj.output.figures import pyplot, save_figure
from ttwr_mj.output.tables import csv_text, markdown_table
from ttwr_mj.sim import engines
from ttwr_mj.sim.config import PRESETS, load_scenario, preset, scenario_file
from ttwr_mj.sim.engines import ANALYTIC, MUJOCO
from ttwr_mj.sim.loader import NAMED, ControllerClass, resolve
from ttwr_mj.sim.provenance import provenance, write_sidecar
from ttwr_mj.sim.run import run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.ensemble import convergence_note
from ttwr_mj.studies.verdicts import (
    PAST_ONSET,
    PAST_ONSET_BAND,
    SLIP_FREE_BAND,
    TIE_WORD,
    closest,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure

#: The controllers compared: the paper's (None) and the baseline.
CONTROLLERS = {"paper": None, "baseline": NAMED["baseline"]}
#: The grounds: the bare floor, and the floor with the ice patch.
GROUNDS = ("floor", "ice")
#: The shipped scenario whose patch the ``ice`` ground copies.
ICE_FILE = "ice-patch"
#: [m] within which a tractor that slipped counts as back on the path: three times the
#: largest cross-track error of either controller on the bare MuJoCo floor of the cycloid
#: (0.57 mm each, measured while writing).
RETURN_TOLERANCE = 2e-3
#: The runs on the bare floor are below the onset (one run is the answer); those across the
#: ice patch skid: one run each, past the onset (qualitative: read them against the ice-patch
#: sweep's ensembles).
CONVERGED = convergence_note(["runs[ground=none]", "verdicts on the bare floor"],
                             ["runs[ground=ice]", "verdicts across the ice patch"])


def ice_patch(scenario: Scenario) -> GroundPatch:
    """The ice patch of the ``ice`` ground on ``scenario``'s path (module notes): that of
    :data:`ICE_FILE` on its own path, its copy at half the path's length on any other."""
    ice = load_scenario(scenario_file(ICE_FILE))
    if scenario.path.describe() == ice.path.describe():
        return ice.ground.patches[0]
    return placed_patch(ice.ground.patches[0], scenario.path)


def placed_patch(template: GroundPatch, path: Any) -> GroundPatch:
    """``template`` centred on ``path`` at half its length, turned with its heading there."""
    half = 0.5 * path.length
    x, y = (float(c) for c in path.position(half))
    return replace(template, center=(x, y), yaw=float(path.heading(half)))


def with_user(spec: str | None) -> dict[str, str | None]:
    """:data:`CONTROLLERS` and, with ``spec`` (``--controller``), the user's controller,
    named by its class (``ClassName``).

    Raises
    ------
    ParameterError
        ``spec`` names a controller compared already (``paper``, ``baseline``) or its class
        has the name of one.
    ConfigError
        The controller does not load (:func:`~ttwr_mj.sim.loader.resolve`,
        :class:`~ttwr_mj.sim.loader.ControllerClass`).
    """
    if spec is None:
        return dict(CONTROLLERS)
    source = resolve(spec)
    name = None if source is None else source.rpartition(":")[2]
    if source in CONTROLLERS.values() or name in CONTROLLERS:
        raise ParameterError(f"--controller {spec!r} is compared already: the comparison "
                             f"runs {' and '.join(CONTROLLERS)}; give your own class")
    ControllerClass(source)  # loads and builds it: refused here, before any run
    return {**CONTROLLERS, name: source}


def case_scenario(path: str, ground: str, controller: str, t_end: float | None = None,
                  controllers: Mapping[str, str | None] = CONTROLLERS) -> Scenario:
    """The preset ``path`` on ``ground`` driven by ``controller`` (a key of ``controllers``,
    by default :data:`CONTROLLERS`), with ``t_end`` [s] if given."""
    sc = preset(path)
    source = controllers[controller]
    changes: dict[str, Any] = {
        "controller_class": None if source is None else ControllerClass(source)}
    if ground == "ice":
        changes["ground"] = replace(sc.ground, patches=(ice_patch(sc),))
    if t_end is not None:
        changes["t_end"] = t_end
    return replace(sc, **changes)


def recovery(path: Any, traj: Trajectory) -> dict[str, Any]:
    """How the tractor came back after the run's last slip: ``slipped`` (any sample
    slipping), ``slip_end_s`` (its last slipping sample), ``returned`` (None without a slip)
    and ``return_s`` (the first later sample within :data:`RETURN_TOLERANCE`, or None)."""
    slip = slipping(traj)
    if not slip.any():
        return {"slipped": False, "slip_end_s": None, "returned": None, "return_s": None}
    last = int(np.flatnonzero(slip)[-1])
    error = cross_track(path, traj.tractor_xy())[last + 1:]
    back = np.flatnonzero(error <= RETURN_TOLERANCE)
    t = traj["t"]
    return {"slipped": True, "slip_end_s": float(t[last]), "returned": bool(back.size),
            "return_s": float(t[last + 1 + back[0]]) if back.size else None}


def run_metrics(scenario: Scenario, traj: Trajectory) -> dict[str, Any]:
    """The numbers of one run: cross-track RMS and max of tractor and trailer, the RMS of
    the applied torques (both wheels), status, path covered, slip time, recovery."""
    metrics = path_metrics(scenario.path, traj)
    torques = np.concatenate([traj[c] for c in APPLIED_COLUMNS])
    return {
        "status": str(traj.status), "message": traj.message,
        "path_covered": traj.meta["regime"]["path_covered"],
        "tractor_rms_m": metrics["tractor"]["cross_track_rms_m"],
        "tractor_max_m": metrics["tractor"]["cross_track_max_m"],
        "trailer_rms_m": metrics["trailer"]["cross_track_rms_m"],
        "trailer_max_m": metrics["trailer"]["cross_track_max_m"],
        "torque_rms_nm": float(np.sqrt(np.mean(np.square(torques)))),
        "slip_time_s": slip_summary(traj)["slip_time_s"],
        **recovery(scenario.path, traj),
    }


def compare_controllers(paths: Sequence[str] = PRESETS, *, t_end: float | None = None,
                        controllers: Mapping[str, str | None] = CONTROLLERS,
                        ) -> tuple[list[dict[str, Any]], dict[tuple, Trajectory]]:
    """Run every (path, plant, ground, controller) case, for each controller of
    ``controllers`` (:func:`with_user`); the rows (JSON-ready) and the trajectories by
    (path, engine, ground, controller)."""
    rows, runs = [], {}
    for path in paths:
        for engine in (ANALYTIC.name, MUJOCO.name):
            grounds = GROUNDS if engines.get(engine).capabilities.patches else ("floor",)
            for ground in grounds:
                for controller in controllers:
                    sc = case_scenario(path, ground, controller, t_end, controllers)
                    traj = run_scenario(sc, engine)
                    runs[path, engine, ground, controller] = traj
                    rows.append({"path": path, "engine": engine, "ground": ground,
                                 "controller": controller, **run_metrics(sc, traj)})
    return rows, runs


def tie_band(row: Mapping[str, Any], body: str) -> float:
    """The tie band [m] of a run's largest cross-track error of ``body`` (``tractor`` or
    ``trailer``; :mod:`ttwr_mj.studies.verdicts`): 0 on the slip-free plant; on a plant with
    contacts the ladder's numerical spread past the onset when the run slipped or ended in
    a regime past it, else the slip-free relative band times the error."""
    if engines.get(row["engine"]).capabilities.slip_free:
        return 0.0
    if row["slipped"] or row["status"] in PAST_ONSET:
        return PAST_ONSET_BAND[body]
    return SLIP_FREE_BAND[body] * row[f"{body}_max_m"]


def verdicts(rows: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (path, plant, ground): which controller keeps the tractor and the trailer closest
    to the path (by the max; ``tie`` when the runner-up is within the two runs' tie bands,
    :func:`tie_band`), the paper's max over the baseline's, and which of them returned after
    a slip."""
    out = []
    keys = list(dict.fromkeys((r["path"], r["engine"], r["ground"]) for r in rows))
    for key in keys:
        pair = {r["controller"]: r for r in rows if (r["path"], r["engine"], r["ground"]) == key}
        paper, base = pair["paper"], pair["baseline"]
        failed = [c for c, r in pair.items() if r["status"] in FAILURES]
        entry = {"path": key[0], "engine": key[1], "ground": key[2], "failed": failed}
        for body in ("tractor", "trailer"):
            p, b = paper[f"{body}_max_m"], base[f"{body}_max_m"]
            entry[f"closer_{body}"] = closest(
                {c: r[f"{body}_max_m"] for c, r in pair.items()},
                {c: tie_band(r, body) for c, r in pair.items()})
            entry[f"{body}_max_ratio"] = p / b if b > 0.0 else math.inf
        entry["returned"] = {c: r["returned"] for c, r in pair.items()}
        out.append(entry)
    return out


def error_figure(paths: Sequence[str], runs: dict[tuple, Trajectory]) -> Figure:
    """The tractor's cross-track error over time on the ice patch (MuJoCo), one panel per
    path, every controller of ``runs``, the return tolerance dashed."""
    fig, axes = pyplot().subplots(len(paths), 1, figsize=(8, 2.6 * len(paths)), squeeze=False)
    for ax, path in zip(axes[:, 0], paths, strict=True):
        curve = preset(path).path
        for controller in dict.fromkeys(k[3] for k in runs if k[0] == path):
            traj = runs[path, MUJOCO.name, "ice", controller]
            ax.semilogy(traj["t"], np.maximum(cross_track(curve, traj.tractor_xy()), 1e-6),
                        label=controller)
        ax.axhline(RETURN_TOLERANCE, color="grey", ls="--", lw=0.8)
        ax.set_title(f"{path}: MuJoCo, ice patch")
        ax.set_ylabel("tractor cross-track [m]")
        ax.legend()
    axes[-1, 0].set_xlabel("t [s]")
    fig.tight_layout()
    return fig


def _returned(row: dict[str, Any]) -> str:
    if row["returned"] is None:
        return "no slip"
    if row["returned"]:
        return f"yes, {row['return_s'] - row['slip_end_s']:.2f} s after"
    return "no"


def _closer(name: str) -> str:
    return ("a tie (within the runs' tie bands)" if name == TIE_WORD
            else f"closer with the {name}")


def report_markdown(rows: Sequence[dict[str, Any]], verdict: Sequence[dict[str, Any]],
                    command: str) -> str:
    """``REPORT.md``: the table of every run and the verdicts."""
    header = ["path", "plant", "ground", "controller", "status", "tractor RMS [m]",
              "tractor max [m]", "trailer RMS [m]", "trailer max [m]", "torque RMS [N m]",
              "back on the path after the slip"]
    table = [[r["path"], r["engine"], r["ground"], r["controller"], r["status"],
              r["tractor_rms_m"], r["tractor_max_m"], r["trailer_rms_m"], r["trailer_max_m"],
              r["torque_rms_nm"], _returned(r)] for r in rows]
    text = "# The paper's controller against the position-feedback baseline\n\n"
    text += (f"Produced by `{command}`. Cross-track errors are distances to the target curve "
             "(extended by its end tangents), over the whole run; the torque RMS is that of "
             "the torques the drives applied, both wheels. The baseline is "
             "`ttwr_mj.core.tracking.PoseTracker` (Kanayama's pose tracking with PI velocity "
             "loops). The ice patch: 0.8 m x 1.2 m of friction 0.05 across the path at half "
             "its length (on the cycloid, `scenarios/ice-patch.toml`'s). Back on the path: "
             f"the tractor within {RETURN_TOLERANCE * 1e3:g} mm of the path after its last "
             "slipping sample. Closer: the smaller largest cross-track error, a tie when the two "
             "differ by less than the runs' tie bands (none on the slip-free plant; on MuJoCo "
             "the convergence ladder's spread, docs/convergence.md, \"Tie bands\").\n\n")
    text += markdown_table(header, table)
    text += "\n## Verdicts\n\n"
    for v in verdict:
        back = ", ".join(f"{c}: {'no slip' if r is None else 'back' if r else 'not back'}"
                         for c, r in v["returned"].items())
        failed = f"; failed: {', '.join(v['failed'])}" if v["failed"] else ""
        text += (f"- {v['path']}, {v['engine']}, {v['ground']}: "
                 f"tractor {_closer(v['closer_tractor'])} (paper/baseline max = "
                 f"{v['tractor_max_ratio']:.3g}), trailer {_closer(v['closer_trailer'])} "
                 f"({v['trailer_max_ratio']:.3g}); {back}{failed}\n")
    return text


COLUMNS = ("path", "engine", "ground", "controller", "status", "path_covered",
           "tractor_rms_m", "tractor_max_m", "trailer_rms_m", "trailer_max_m",
           "torque_rms_nm", "slip_time_s", "slipped", "slip_end_s", "returned", "return_s")


#: The files :func:`write` writes (its folder holds these and nothing else).
FILES = ("runs.json", "runs.csv", "runs.meta.json", "REPORT.md", "cross_track.png")


def write(out: str | Path, command: str, paths: Sequence[str] = PRESETS, *,
          t_end: float | None = None, controllers: Mapping[str, str | None] = CONTROLLERS,
          ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Run the comparison of ``controllers`` (:func:`with_user`) and write ``runs.json``,
    ``runs.csv`` (with ``runs.meta.json``), ``REPORT.md`` and ``cross_track.png`` into
    ``out``; return the rows and the verdicts."""
    out = Path(out)
    rows, runs = compare_controllers(paths, t_end=t_end, controllers=controllers)
    verdict = verdicts(rows)
    save_figure(error_figure(paths, runs), out / "cross_track.png")
    atomic_write_json(out / "runs.json", {"runs": rows, "verdicts": verdict,
                                          "return_tolerance_m": RETURN_TOLERANCE,
                                          "convergence": CONVERGED,
                                          "provenance": provenance(command)})
    atomic_write_text(out / "runs.csv", csv_text(COLUMNS, rows))
    user = {} if dict(controllers) == CONTROLLERS else {"controllers": dict(controllers)}
    write_sidecar(out / "runs.csv", command, {"paths": list(paths), "t_end": t_end,
                                              "return_tolerance_m": RETURN_TOLERANCE, **user})
    atomic_write_text(out / "REPORT.md", report_markdown(rows, verdict, command))
    return rows, verdict
