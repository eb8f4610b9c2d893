"""What every benchmark shares: the median timer, the CPU clock, where and on what the numbers
were measured, and the benchmark record (``bench.json``) they are written to.

A record holds each benchmark's named measurements at its top level, beside ``quick``,
``machine``, ``settings``, ``provenance`` (the last run's) and ``measured`` (the run of each
benchmark); :func:`write` merges a run into an earlier record (a run of ``--only`` some
benchmarks keeps the others' figures). A figure no benchmark
measures any more leaves the top level for the record's ``history``: a list
of ``{name, value, date, commit, mujoco, why}``, the date, commit and MuJoCo version being
those of the record it was measured in: as the record is read, those of :data:`RETIRED`
(with why), and as it is written, those a benchmark measured at its earlier run (``measured``
lists each run's ``figures``) and no benchmark of this run measured. History is never
dropped.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time
from collections.abc import Callable, Iterable
from dataclasses import replace
from pathlib import Path
from typing import Any

import mujoco

from ttwr_mj.core.errors import OutputError
from ttwr_mj.jobs.files import atomic_write_json
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.provenance import provenance, results_format
from ttwr_mj.sim.run import run_batch
from ttwr_mj.sim.scenario import Scenario

#: Figures whose every measurement is kept in the record's ``trend`` (name -> list of
#: {value, date, commit, mj_step_raw_steps_per_s}), with the raw stepping rate of the same
#: run (None if the run did not measure it): the machine's speed then, since a trend across
#: runs mixes the code's speed and the machine's.
TRENDS = ("grid_vectorised_s",)
#: [s] The runs of :func:`batch_steps` are cut here.
BATCH_T_END = 5.0
#: Figures the benchmarks no longer measure, each with why; an earlier record's value moves
#: into its ``history`` when the record is next written.
RETIRED = {
    "closed_loop_fused_ratio": (
        "raw mj_step / the closed loop of the mujoco benchmark fused into one function "
        "(bench.fused_loop: the runner, Eq. 17-28 and MujocoPlant.advance inlined): dropped by "
        "issue 25, a third copy of the controller and the plant; the benchmarks time only "
        "what users run"),
    "validate_worker_start_s": (
        "the seconds a fresh process took to import the module of validate's runs and figures "
        "and exit: replaced at 7ed960f by validate_worker_ready_s, when a worker of "
        "ttwr-mj validate is ready counted from the command's start (its fork server imports "
        "beside the command), which validate_speedup_bound now uses"),
}
#: Why a figure that a benchmark measured at its earlier run and no benchmark of the
#: current run measured leaves the top level (:func:`write`), unless :data:`RETIRED` says.
UNMEASURED = "measured at the {bench} benchmark's earlier run, not by this run's benchmarks"


def timed(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Median wall time [s] of ``repeat`` calls of fn, and the last result."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def batch_steps(scenario: Scenario, engine: str, cases: int, quick: bool) -> float:
    """Control periods per second, summed over the cases, of ``cases`` copies of
    ``scenario`` run as one batch on ``engine`` (:func:`ttwr_mj.sim.run.run_batch`), the
    median of 3 (1 with ``quick``); runs cut at :data:`BATCH_T_END` s (1 s with ``quick``):
    the figure is a rate, and the first seconds of a preset exercise every part of the loop."""
    sc = replace(scenario, t_end=min(scenario.t_end, 1.0 if quick else BATCH_T_END))
    seconds, trajs = timed(lambda: run_batch([sc] * cases, engine), 1 if quick else 3)
    return float(sum(tr["t"][-1] for tr in trajs) / sc.control_period / seconds)


def cpu_seconds() -> float:
    """User + system CPU time [s] of this process and of its finished children."""
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def header(quick: bool, command_line: str | None) -> dict[str, Any]:
    """The record's keys beside the measurements: ``quick``, :func:`machine`,
    :func:`settings` and the provenance of ``command_line``."""
    return {"quick": quick, "machine": machine(), "settings": settings(),
            "provenance": provenance(command_line)}


def settings() -> dict[str, Any]:
    """What the benchmarks ran: the cycloid preset's MuJoCo settings, control period and
    drives (every benchmark's model), and the offscreen GL backend with its renderer."""
    sc = preset("cycloid")
    return {"scenario": "cycloid", "mujoco": sc.mujoco.to_dict(),
            "control_period_s": sc.control_period, "actuator": sc.actuator,
            "gl": {"MUJOCO_GL": os.environ.get("MUJOCO_GL"), "renderer": _gl_renderer()}}


def _gl_renderer() -> str | None:
    """The OpenGL renderer string of an offscreen context (None where none can be made)."""
    try:
        context = mujoco.GLContext(16, 16)
        context.make_current()
        from OpenGL import GL

        renderer = GL.glGetString(GL.GL_RENDERER)
        context.free()
        return renderer.decode() if renderer else None
    except Exception:  # no GL backend: the render benchmark reports it on its own
        return None


def machine() -> dict[str, Any]:
    """Where the numbers were measured: the CPU's model name (Linux: /proc/cpuinfo; None
    elsewhere), the cores, the architecture and Python."""
    return {"cpu": _cpu_model(), "cpu_count": os.cpu_count(), "machine": platform.machine(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version()}


def _cpu_model() -> str | None:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None


def read(path: Path, what: str) -> dict[str, Any]:
    """The benchmark record at ``path`` ({} where there is none), its :data:`RETIRED` figures
    moved into its ``history`` (:func:`retire`).

    Raises
    ------
    OutputError
        ``path`` holds something other than a benchmark record (``what`` names it).
    ConfigError
        A record of a results format this code does not read (``docs/migrations.md``).
    """
    try:
        record = json.loads(path.read_text()) if path.exists() else {}
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise OutputError(f"{what} holds something other than a benchmark record "
                          f"({exc}): give a new file or an earlier bench.json") from None
    if not isinstance(record, dict) or not isinstance(record.get("history", []), list):
        raise OutputError(f"{what} holds JSON that is not a benchmark record: give a "
                          "new file or an earlier bench.json")
    if record:
        results_format(record, what)  # version 1 records: their retired figures move below
    return retire(record)


def retire(record: dict[str, Any]) -> dict[str, Any]:
    """``record`` with each :data:`RETIRED` figure at its top level moved to the end of its
    ``history``, with the date, commit and MuJoCo version of the record's provenance."""
    return _to_history(record, {name: RETIRED[name] for name in RETIRED if name in record},
                       record.get("provenance", {}))


def _to_history(record: dict[str, Any], why: dict[str, str], source: dict[str, Any]
                ) -> dict[str, Any]:
    """``record`` with each figure of ``why`` (name -> why) moved from its top level to the
    end of its ``history``, with the date, commit and MuJoCo version of the provenance
    ``source`` it was measured in."""
    if not why:
        return record
    made = {"date": source.get("date"), "commit": source.get("source", {}).get("commit"),
            "mujoco": source.get("versions", {}).get("mujoco")}
    out = {key: value for key, value in record.items() if key not in why}
    out["history"] = [*record.get("history", []),
                      *({"name": name, "value": record[name], **made, "why": text}
                        for name, text in why.items())]
    return out


def write(path: Path, what: str, head: dict[str, Any],
          measurements: Iterable[tuple[str, dict[str, Any]]]) -> None:
    """Write the record at ``path``: the earlier one (:func:`read`, checked before the first
    measurement is taken), updated with ``head`` (:func:`header`) and then with each of
    ``measurements``, (benchmark name, figures), as it comes.

    ``measured`` maps each benchmark's name to where its figures were measured (the date,
    commit, command and MuJoCo version of ``head``'s provenance) and their names
    (``figures``), so that a record merged from runs of ``--only`` some benchmarks names the
    run of every figure, not only the last run's. A figure a benchmark of this run measured
    at its earlier run and no benchmark of this run measured moves into the ``history``
    (:data:`UNMEASURED`, with the provenance of that earlier run), so that the top level
    holds no figure a rerun left behind. Each measurement of a :data:`TRENDS` figure is
    appended to its ``trend``, never dropped."""
    record = read(path, what)
    record.update(head)
    source = head.get("provenance", {})
    made = {"date": source.get("date"), "commit": source.get("source", {}).get("commit"),
            "command": source.get("command"),
            "mujoco": source.get("versions", {}).get("mujoco")}
    this_run: dict[str, Any] = {}
    before: dict[str, dict[str, Any]] = {}  # each benchmark of this run: its earlier run
    for name, figures in measurements:
        record.update(figures)
        this_run.update(figures)
        before[name] = record.get("measured", {}).get(name, {})
        record["measured"] = {**record.get("measured", {}),
                              name: {**made, "figures": sorted(figures)}}
        trend = record.get("trend", {})
        for figure in TRENDS:
            if figure in figures:
                point = {"value": figures[figure], "date": made["date"],
                         "commit": made["commit"],
                         "mj_step_raw_steps_per_s": this_run.get("mj_step_raw_steps_per_s")}
                record["trend"] = trend = {**trend, figure: [*trend.get(figure, []), point]}
    for name, run in before.items():
        left = [f for f in run.get("figures", []) if f in record and f not in this_run]
        record = _to_history(record, dict.fromkeys(left, UNMEASURED.format(bench=name)), {
            "date": run.get("date"), "source": {"commit": run.get("commit")},
            "versions": {"mujoco": run.get("mujoco")}})
    atomic_write_json(path, record)
