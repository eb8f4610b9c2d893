"""The main job: each paper scenario on both plants, compared.

compute (:func:`validate_scenario`: both runs, their metrics and their deviation) -> verdicts
(each run's status) -> figures and markdown (:func:`scenario_figures`,
:func:`summary_markdown`); :func:`validate` runs every scenario and writes the folder.

:func:`validate` makes its runs (one per scenario and engine) on every core (by default):
in this process and on a pool of worker processes for the others
(:class:`ttwr_mj.jobs.pool.LocalExecutor`), the longest first (the engines with contacts),
and draws each scenario's figures while the pool runs the others. A run is
:func:`ttwr_mj.sim.run.run_scenario` wherever it runs, so the files are those of the runs made
one by one, bit for bit (``tests/studies/test_validation.py``). The runs cannot share a
batch: the three scenarios differ in their path, and one scenario's two runs in their engine.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator, Sequence
from concurrent.futures import Future
from contextlib import closing
from pathlib import Path
from typing import Any

from tqdm import tqdm

from ttwr_mj.core.metrics import contact_metrics, deviation, path_metrics
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.jobs.files import atomic_write_json, atomic_write_text
from ttwr_mj.jobs.pool import LocalExecutor, check_workers
from ttwr_mj.output.figures import (
    path_figure,
    plt,
    save_figure,
    scenario_title,
    time_series_figure,
)
from ttwr_mj.output.tables import markdown_table
from ttwr_mj.sim.engines import get, names
from ttwr_mj.sim.provenance import provenance
from ttwr_mj.sim.run import run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.ensemble import convergence_note


def default_engines() -> list[str]:
    """The engines validated by default: the first registered slip-free engine and the first
    with contacts (their capabilities; ``analytic`` and ``mujoco``), the pair whose deviation
    :func:`validate_scenario` reports."""
    return [next(n for n in names() if want(get(n).capabilities))
            for want in (lambda c: c.slip_free, lambda c: c.contacts)]


def validate_scenario(scenario: Scenario, engines: Sequence[str]) -> tuple[dict, dict]:
    """Run one scenario on each engine, in this process; return (summary entry,
    trajectories by engine) (:func:`scenario_entry`)."""
    runs = {engine: run_scenario(scenario, engine) for engine in engines}
    return scenario_entry(scenario, runs), runs


def scenario_entry(scenario: Scenario, runs: dict[str, Trajectory]) -> dict[str, Any]:
    """The summary entry of one scenario from its runs (trajectories by engine, in the order
    of the engines): each run's metrics under its engine's name and, with a slip-free run and
    one with contacts, their ``deviation`` and the latter's largest slip and gear residual."""
    entry: dict[str, Any] = {"scenario": scenario.describe()}
    for engine, traj in runs.items():
        metrics = path_metrics(scenario.path, traj, scenario.speed_target)
        metrics.update(contact_metrics(traj))
        metrics["message"] = traj.message
        entry[engine] = metrics
    twin, contact_run = _slip_free(runs), _with_contacts(runs)
    if twin is not None and contact_run is not None:
        entry["deviation"] = deviation(runs[twin], runs[contact_run])
        contact = entry[contact_run]
        entry["max_lateral_slip_mps"] = contact.get("max_lateral_slip_mps")
        entry["max_gear_residual_rad"] = contact.get("max_gear_residual_rad")
    return entry


def _runs(jobs: Sequence[tuple[Scenario, str]], workers: int | None
          ) -> Iterator[Trajectory]:
    """:func:`run_scenario` of each (scenario, engine) of ``jobs``, yielded in their order,
    made by ``workers`` processes (at most one per job): this one and a pool of the others.
    The longest jobs (on an engine with contacts) go first: to an idle worker of the pool,
    else to this process whenever the next result is not ready (the pool's start and its
    first imports overlap this process's first run). One worker: one by one, here."""
    workers = min(check_workers(workers), len(jobs))
    if workers == 1:
        yield from (run_scenario(*job) for job in jobs)
        return
    # the fork server imports only the runner, not the figures' matplotlib: it starts sooner
    executor = LocalExecutor(workers - 1, preload=[run_scenario.__module__])
    try:
        waiting = deque(sorted(range(len(jobs)),
                               key=lambda i: not get(jobs[i][1]).capabilities.contacts))
        made: dict[int, Any] = {}  # job -> its trajectory, or the pool's future of it

        def feed() -> None:
            busy = sum(isinstance(v, Future) and not v.done() for v in made.values())
            for _ in range(min(workers - 1 - busy, len(waiting))):
                job = waiting.popleft()
                made[job] = executor.submit(run_scenario, *jobs[job])

        for i in range(len(jobs)):
            feed()
            while waiting and (i not in made
                               or (isinstance(made[i], Future) and not made[i].done())):
                job = waiting.popleft()
                made[job] = run_scenario(*jobs[job])
                feed()
            value = made.pop(i)
            yield value.result() if isinstance(value, Future) else value
    finally:
        executor.close(abort=True)


def _slip_free(runs: dict[str, Any]) -> str | None:
    """The first engine of ``runs`` whose plant is the slip-free model, or None."""
    return next((e for e in runs if get(e).capabilities.slip_free), None)


def _with_contacts(runs: dict[str, Any]) -> str | None:
    """The first engine of ``runs`` whose plant has contacts, or None."""
    return next((e for e in runs if get(e).capabilities.contacts), None)


def scenario_figures(scenario: Scenario, runs: dict[str, Trajectory]) -> dict[str, plt.Figure]:
    """``<scenario>_paths.png`` (target and each plant's paths) and, with a run of a plant
    with contacts, ``<scenario>_slip.png`` (lateral slip and, where the plant has one, the
    gear residual over time: the tyre plant's gear is exact)."""
    title = scenario_title(scenario, list(runs))
    out = {f"{scenario.name}_paths.png": path_figure(scenario.path, runs, title)}
    engine = _with_contacts(runs)
    if engine is not None:
        traj = runs[engine]
        slip = [c for c in traj.columns if c.startswith("lat_slip_")]
        panels = [(slip, "|lateral slip| [m/s]"), (["gear_residual"], "|beta - mu phi| [rad]")]
        panels = [(cols, label) for cols, label in panels if set(cols) <= set(traj.columns)]
        out[f"{scenario.name}_slip.png"] = time_series_figure(
            traj, [cols for cols, _ in panels], [label for _, label in panels],
            title=f"{scenario.name} ({get(engine).title}): slip"
                  f"{' and gear residual' if len(panels) > 1 else ''}",
            log=[True] * len(panels))
    return out


def summary_markdown(summary: dict[str, dict]) -> str:
    """The ten-second table of ``summary.md``."""
    header = ["scenario", "plant", "status", "tractor max [m]", "trailer max [m]",
              "trailer RMS [m]", "J_r [m^2]", "dev. tractor [m]", "dev. trailer [m]",
              "max lat. slip [m/s]", "max gear residual [rad]"]
    rows = []
    for name, entry in summary.items():
        compared = _with_contacts({e: entry[e] for e in entry if e in names()})
        for engine in (e for e in names() if e in entry):
            m = entry[engine]
            dev = entry.get("deviation", {}) if engine == compared else {}
            rows.append([
                name, engine, m["status"], m["tractor"]["cross_track_max_m"],
                m["trailer"]["cross_track_max_m"], m["trailer"]["cross_track_rms_m"],
                m["trailer"]["J_r"], dev.get("tractor_max_m"), dev.get("trailer_max_m"),
                m.get("max_lateral_slip_mps"), m.get("max_gear_residual_rad"),
            ])
    ran = {e: None for entry in summary.values() for e in entry if e in names()}
    pair = " and the ".join(get(e).title for e in (_slip_free(ran), _with_contacts(ran))
                            if e is not None)
    text = "# Validation of the paper's scenarios\n\n"
    text += ("Cross-track errors are distances to the target curve (extended by its end "
             f"tangents); deviations are the largest distances between the {pair} paths at "
             "equal tractor arc length. Produced by `ttwr-mj validate`.\n\n")
    text += markdown_table(header, rows)
    circles = [(n, e) for n, e in summary.items()
               if any("circle" in e.get(eng, {}) for eng in names())]
    if circles:
        text += "\nSteady state on the circle (mean over the last lap):\n\n"
        rows = [[n, eng, e[eng]["circle"]["trailer_radius_m"], e[eng]["circle"]["hitch_angle_rad"]]
                for n, e in circles for eng in names() if "circle" in e.get(eng, {})]
        text += markdown_table(["scenario", "plant", "trailer radius [m]", "hitch angle [rad]"],
                               rows)
    return text


#: The files :func:`validate` writes (patterns; relative to its folder).
FILES = ("summary.json", "summary.md", "*_paths.png", "*_slip.png")
#: Every run here is below the onset (friction 1): one run is the answer, and the ladder's
#: below-onset ensembles show it (results/convergence/).
CONVERGED = convergence_note(["every column and status"], [])


def validate(
    scenarios: Sequence[Scenario], engines: Sequence[str], out: str | Path,
    progress: bool | None = None, command: str | None = None, workers: int | None = None,
) -> dict[str, dict]:
    """Validate every scenario and write ``summary.json`` (with the provenance of
    ``command``, :func:`ttwr_mj.sim.provenance.provenance`), ``summary.md`` and the plots.

    The runs go to ``workers`` processes (default: all cores, at most one per run; see the
    module notes); ``workers = 1`` makes them one by one in this process."""
    out = Path(out)
    summary: dict[str, dict] = {}
    bar = tqdm(scenarios, desc="validate", unit="scenario",
               disable=None if progress is None else not progress)
    jobs = [(scenario, engine) for scenario in scenarios for engine in engines]
    with closing(_runs(jobs, workers)) as runs:
        for scenario in bar:
            bar.set_postfix_str(scenario.name)
            trajs = {engine: next(runs) for engine in engines}
            summary[scenario.name] = scenario_entry(scenario, trajs)
            for name, figure in scenario_figures(scenario, trajs).items():
                save_figure(figure, out / name)
    atomic_write_json(out / "summary.json", {**summary, "convergence": CONVERGED,
                                             "provenance": provenance(command)})
    atomic_write_text(out / "summary.md", summary_markdown(summary))
    return summary
