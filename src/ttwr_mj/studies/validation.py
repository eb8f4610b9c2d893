"""The main job: each paper scenario on both plants, compared.

compute (:func:`validate_scenario`: both runs, their metrics and their deviation) -> verdicts
(each run's status) -> figures and markdown (:func:`scenario_figures`,
:func:`summary_markdown`); :func:`validate` runs every scenario and writes the folder.

:func:`validate` makes its runs (one per scenario and engine) on every core (by default):
in this process and on a pool of worker processes for the others
(:class:`ttwr_mj.jobs.pool.LocalExecutor`), the longest first (the engines with contacts),
and draws each scenario's figures, one task a figure on whichever process is free, as soon
as its runs are in. A run is :func:`ttwr_mj.sim.run.run_scenario` wherever it runs (its
metrics, :func:`run_metrics`, made beside it), and a figure :func:`scenario_figures`, so the
files are those of the runs made one by one, bit for bit
(``tests/studies/test_validation.py``). The runs cannot share a batch: the three scenarios
differ in their path, and one scenario's two runs in their engine.
"""

from __future__ import annotations

import threading
from collections import deque
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, wait
from pathlib import Path
from typing import TYPE_CHECKING, Any

from tqdm import tqdm

from ttwr_mj.core.metrics import contact_metrics, deviation, path_metrics
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.jobs.files import atomic_write_json, atomic_write_text
from ttwr_mj.jobs.pool import LocalExecutor, check_workers
from ttwr_mj.output.figures import (
    path_figure,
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

if TYPE_CHECKING:
    from matplotlib.figure import Figure


#: What the workers of :func:`validate`'s pool import, in their fork server, before their
#: first run: this module (the runs and the figures). ``ttwr-mj validate`` starts that server
#: as it starts (``ttwr_mj.cli.WORKER_MODULES``), so that its imports run beside the
#: command's own.
WORKER_MODULES = (__name__,)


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
    metrics = {engine: run_metrics(scenario, traj) for engine, traj in runs.items()}
    return scenario_entry(scenario, runs, metrics), runs


def run_metrics(scenario: Scenario, traj: Trajectory) -> dict[str, Any]:
    """The metrics of one run of ``scenario`` as its summary entry lists them: its path
    metrics, its contact metrics and its message."""
    metrics = path_metrics(scenario.path, traj, scenario.speed_target)
    metrics.update(contact_metrics(traj))
    metrics["message"] = traj.message
    return metrics


def _measured_run(scenario: Scenario, engine: str) -> tuple[Trajectory, dict[str, Any]]:
    """A run of :func:`validate`'s queue: the run and its :func:`run_metrics`, made where
    the run is made."""
    traj = run_scenario(scenario, engine)
    return traj, run_metrics(scenario, traj)


def scenario_entry(scenario: Scenario, runs: dict[str, Trajectory],
                   metrics: dict[str, dict[str, Any]]) -> dict[str, Any]:
    """The summary entry of one scenario from its runs (trajectories by engine, in the order
    of the engines) and their :func:`run_metrics` by engine: each run's metrics under its
    engine's name and, with a slip-free run and one with contacts, their ``deviation`` and
    the latter's largest slip and gear residual."""
    entry: dict[str, Any] = {"scenario": scenario.describe()}
    for engine in runs:
        entry[engine] = metrics[engine]
    twin, contact_run = _slip_free(runs), _with_contacts(runs)
    if twin is not None and contact_run is not None:
        entry["deviation"] = deviation(runs[twin], runs[contact_run])
        contact = entry[contact_run]
        entry["max_lateral_slip_mps"] = contact.get("max_lateral_slip_mps")
        entry["max_gear_residual_rad"] = contact.get("max_gear_residual_rad")
    return entry


def _draw(scenario: Scenario, runs: dict[str, Trajectory], out: Path, name: str) -> None:
    """Write the figure ``name`` of one scenario's runs into ``out`` (:func:`scenario_figures`)."""
    for file, figure in scenario_figures(scenario, runs, [name]).items():
        save_figure(figure, out / file)


def _make(scenarios: Sequence[Scenario], engines: Sequence[str], out: Path,
          workers: int | None,
          done: Callable[[Scenario, dict[str, Trajectory], dict[str, dict[str, Any]]], None]
          ) -> None:
    """Make every run of ``scenarios`` on ``engines`` with its metrics (:func:`run_scenario`,
    :func:`run_metrics`) and draw each scenario's figures into ``out`` (:func:`_draw`, a task
    per figure) once its runs are in, on ``workers`` processes (at most one per run): this
    one and a pool of the others. ``done(scenario, runs, metrics)`` is called here as each
    scenario's runs are in, in any order, with their trajectories and metrics by engine.

    The tasks wait in one queue: the runs, the longest first (on an engine with contacts),
    and each scenario's figures ahead of them as soon as its runs are in. A worker of the
    pool takes the next task the moment it finishes one: its future's callback keeps the
    result, queues the figures a finished scenario now allows and submits the next task, so
    no worker waits for this process to look. This process takes the next task whenever it
    is free. One worker: all here, one by one."""
    jobs = [(scenario, engine) for scenario in scenarios for engine in engines]
    workers = min(check_workers(workers), len(jobs))
    made: dict[int, Trajectory] = {}  # job -> its trajectory
    measured: dict[int, dict[str, Any]] = {}  # job -> its run_metrics
    queue: deque[tuple[str, int, str]] = deque(
        ("run", j, "") for j in sorted(range(len(jobs)),
                                       key=lambda j: not get(jobs[j][1]).capabilities.contacts))
    lock = threading.RLock()  # the queue, the results, the pool's tasks (callbacks take them)
    running: dict[Future, tuple[str, int, str]] = {}
    complete: list[int] = []  # scenarios whose runs are in, not yet passed to ``done``
    failed: list[Future] = []  # pool tasks that raised: raised here
    executor = LocalExecutor(workers - 1, preload=WORKER_MODULES) if workers > 1 else None

    def runs_of(s: int, kept: dict[int, Any] = made) -> dict[str, Any]:
        """Scenario ``s``'s trajectories (or, from ``measured``, metrics) by engine."""
        return {e: kept[s * len(engines) + k] for k, e in enumerate(engines)}

    def call(task: tuple[str, int, str]) -> tuple[Callable[..., Any], tuple[Any, ...]]:
        kind, i, name = task
        if kind == "run":
            return _measured_run, jobs[i]
        return _draw, (scenarios[i], runs_of(i), out, name)

    def keep(task: tuple[str, int, str], value: Any) -> None:
        """Keep a task's result and queue the figures of a scenario whose runs are now all
        in (under ``lock``)."""
        kind, i, _ = task
        if kind != "run":
            return
        made[i], measured[i] = value
        s = i // len(engines)
        if all(s * len(engines) + k in made for k in range(len(engines))):
            complete.append(s)
            queue.extendleft(("draw", s, name) for name in
                             reversed(figure_names(scenarios[s], engines)))

    def landed(future: Future) -> None:
        """A pool task ended (its future's callback): keep its result, hand out the next."""
        with lock:
            task = running.pop(future, None)
            if task is None:  # the pool is closing
                return
            if future.cancelled() or future.exception() is not None:
                failed.append(future)
            else:
                keep(task, future.result())
        feed()

    def feed() -> None:
        """Give the pool's idle workers the next tasks."""
        with lock:
            while executor is not None and queue and not failed \
                    and sum(not f.done() for f in running) < workers - 1:
                task = queue.popleft()
                fn, args = call(task)
                future = executor.submit(fn, *args)
                running[future] = task
                future.add_done_callback(landed)

    try:
        feed()
        while True:
            with lock:
                if failed:
                    failed[0].result()  # raises the task's error here
                ready, complete[:] = complete[:], []
                task = queue.popleft() if queue and not ready else None
                pending = list(running)
            for s in ready:
                done(scenarios[s], runs_of(s), runs_of(s, measured))
            if task is not None:
                fn, args = call(task)
                value = fn(*args)
                with lock:
                    keep(task, value)
                feed()
            elif not ready:
                if not pending:
                    return
                wait(pending, return_when=FIRST_COMPLETED)
    finally:
        if executor is not None:
            with lock:
                queue.clear()  # no callback submits once the pool is closing
                running.clear()
            executor.close(abort=True)


def _slip_free(runs: Iterable[str]) -> str | None:
    """The first engine of ``runs`` (engine names, or runs by engine) whose plant is the
    slip-free model, or None."""
    return next((e for e in runs if get(e).capabilities.slip_free), None)


def _with_contacts(runs: Iterable[str]) -> str | None:
    """The first engine of ``runs`` (engine names, or runs by engine) whose plant has
    contacts, or None."""
    return next((e for e in runs if get(e).capabilities.contacts), None)


def figure_names(scenario: Scenario, engines: Sequence[str]) -> list[str]:
    """The files of :func:`scenario_figures` of ``scenario``'s runs on ``engines``."""
    slip = [f"{scenario.name}_slip.png"] if _with_contacts(engines) is not None else []
    return [f"{scenario.name}_paths.png", *slip]


def scenario_figures(scenario: Scenario, runs: dict[str, Trajectory],
                     names: Sequence[str] | None = None) -> dict[str, Figure]:
    """``<scenario>_paths.png`` (target and each plant's paths) and, with a run of a plant
    with contacts, ``<scenario>_slip.png`` (lateral slip and, where the plant has one, the
    gear residual over time: the tyre plant's gear is exact); only those of ``names``
    (:func:`figure_names`) when given."""
    wanted = figure_names(scenario, list(runs)) if names is None else names
    out = {}
    if f"{scenario.name}_paths.png" in wanted:
        title = scenario_title(scenario, list(runs))
        out[f"{scenario.name}_paths.png"] = path_figure(scenario.path, runs, title)
    engine = _with_contacts(runs)
    if engine is not None and f"{scenario.name}_slip.png" in wanted:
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
    entries: dict[str, dict] = {}
    with tqdm(total=len(scenarios), desc="validate", unit="scenario",
              disable=None if progress is None else not progress) as bar:
        def done(scenario: Scenario, runs: dict[str, Trajectory],
                 metrics: dict[str, dict[str, Any]]) -> None:
            entries[scenario.name] = scenario_entry(scenario, runs, metrics)
            bar.set_postfix_str(scenario.name)
            bar.update()

        _make(scenarios, engines, out, workers, done)
    summary = {scenario.name: entries[scenario.name] for scenario in scenarios}
    atomic_write_json(out / "summary.json", {**summary, "convergence": CONVERGED,
                                             "provenance": provenance(command)})
    atomic_write_text(out / "summary.md", summary_markdown(summary))
    return summary
