"""Crash-safe parameter sweeps, generic over a case function, run locally or on Dask.

A sweep is a list of case configurations (JSON-ready dicts) and a
:class:`~ttwr_mj.jobs.cases.Sweep`: the function that runs a list of cases and returns one
:class:`~ttwr_mj.jobs.cases.Outcome` each, and how cases may be grouped into one call: up to
``queue`` batches' worth of cases, which the case function steps ``batch_size`` at a time
(:func:`~ttwr_mj.jobs.cases.batch_slots`), each slot of its batch taking the call's next
case as its case ends (slot refill, :func:`ttwr_mj.sim.run.run_batch`).

Case files
----------
Each case is identified by :func:`~ttwr_mj.jobs.cases.case_key`, a hash of its full
configuration and of the package and MuJoCo versions. Its result is written by the
coordinating process, atomically (:mod:`ttwr_mj.jobs.files`: temporary file, flush, fsync,
rename), to ``OUT/cases/<key>.json``: the schema tag, key, configuration, versions, status,
message, metrics, attempts and wall time, sealed with a SHA-256 checksum of all of it.
Aggregates are built by reading the case files of the sweep's keys
(:func:`~ttwr_mj.jobs.cases.collect`), never by appending to a shared file, so a sweep killed
at any instant leaves only whole case files behind. A file that does not parse, lacks the
schema, names another key or fails its checksum is *corrupt*: it is rerun, never read as a
result.

Resume
------
Without ``resume`` every case runs (files are overwritten). With ``resume`` a case with a
valid file is skipped, unless its status is ``error`` or ``timeout`` (a failure of the run's
execution: an exception, a lost worker, the wall clock) and it has had fewer than
``Sweep.max_attempts`` attempts: then it runs again. The physical regimes (``ok``,
``slipped``, ``lost``, ``stalled``, ``incomplete``, ``jackknifed``) are results, and
``diverged`` (a numerical failure or unphysical state) is deterministic: running such a case
again gives the same record, so neither is retried. Missing and corrupt cases run, and so do
stale ones: a valid file whose metrics lack a name the sweep's cases record
(:attr:`~ttwr_mj.jobs.cases.Sweep.metrics`), written by an earlier case function under the
same package version (the key names the version, not the code).

Execution
---------
Calls are grouped into tasks (one call a task, or several consecutive calls once a sweep
has more than :data:`MAX_TASKS` calls), submitted to an executor a window at a time (at most
``max(MIN_IN_FLIGHT, IN_FLIGHT_PER_SLOT x slots)`` tasks in flight, the next one as one
finishes), and their outcomes written as they complete; so a 10^6-case study is 10^4 tasks
of which the scheduler holds about a thousand (``docs/dask.md``, "How it scales"). By default
the executor is a pool of ``workers`` processes (forked from a fork server; all cores by
default) that die with the process that started them (:mod:`ttwr_mj.jobs.pool`); the workers
ignore Ctrl-C, and an interrupted sweep terminates them before it returns
(``KeyboardInterrupt`` propagates; the finished cases are on disk for ``resume``). With
``scheduler`` the same calls go to Dask distributed: ``"local"`` starts a
``LocalCluster`` of ``workers`` single-threaded processes, ``"tcp://HOST:PORT"`` connects to an
existing scheduler. Dask is imported only then (``pip install -e '.[cluster]'``). Every call
runs through :func:`~ttwr_mj.jobs.cases.execute`, which turns exceptions into ``error``
outcomes with their message and enforces the wall-clock limit ``Sweep.timeout_s`` per case
(``k * timeout_s`` for a call of k cases): by ``SIGALRM`` where the call runs on a process's
main thread (the local pool), and cooperatively everywhere (Dask runs calls on worker
threads): a case function reads :func:`~ttwr_mj.jobs.cases.deadline` and raises
:class:`TimeoutError` once past it. Either way the cases of the call get status ``timeout``.

Bad input (no cases, duplicate cases, a configuration that is not JSON, a bad worker count, an
unreachable scheduler, Dask missing) raises :class:`~ttwr_mj.jobs.cases.SweepError` before any
case starts and before anything is written.
"""

from __future__ import annotations

import itertools
import queue
import sys
from collections.abc import Hashable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

from ttwr_mj.core.trajectory import Status
from ttwr_mj.jobs.cases import (
    CASES_DIR,
    RETRY_STATUSES,
    Case,
    Outcome,
    Sweep,
    SweepResult,
    case_path,
    case_versions,
    collect,
    execute_calls,
    plan,
    read_case,
    stale,
    write_case,
)
from ttwr_mj.jobs.pool import Executor, check_workers, open_executor

__all__ = [
    "IN_FLIGHT_PER_SLOT",
    "MAX_TASKS",
    "MIN_IN_FLIGHT",
    "run_sweep",
]

#: Most tasks of one sweep: calls are merged into tasks of several calls beyond it, so that
#: a 10^6-case study of single-case calls is 10^4 tasks (docs/dask.md, "How it scales").
MAX_TASKS = 10_000
#: Tasks kept submitted per worker slot, and at least: the others wait in this process and
#: go as tasks finish, so the scheduler holds a few thousand tasks, not every one of them.
IN_FLIGHT_PER_SLOT = 4
MIN_IN_FLIGHT = 1024


# ---------------------------------------------------------------------------- coordinator
def _pending(out: Path, cases: Sequence[Case], resume: bool,
             sweep: Sweep) -> tuple[list[tuple[Case, int]], int, int, int]:
    """(case, attempt number) of the cases to run, and the counts skipped, corrupt and
    stale."""
    todo, skipped, corrupt, old = [], 0, 0, 0
    for case in cases:
        if not resume:
            todo.append((case, 1))
            continue
        record = read_case(out, case.key)
        if record is None:
            corrupt += case_path(out, case.key).exists()
            todo.append((case, 1))
        elif stale(record, sweep):
            old += 1
            todo.append((case, 1))
        elif Status(record["status"]) in RETRY_STATUSES \
                and record["attempts"] < sweep.max_attempts:
            todo.append((case, record["attempts"] + 1))
        else:
            skipped += 1
    return todo, skipped, corrupt, old


def _calls(todo: Sequence[tuple[Case, int]], sweep: Sweep,
           workers: int) -> list[list[tuple[Case, int]]]:
    """The pending cases in calls: by group (in order of first appearance), each group split
    into calls of at most ``queue * batch_size`` cases and of sizes that differ by at most
    one (40 cases at 32 a call: 20 + 20, not 32 + 8). A sweep of fewer groups than
    ``workers`` splits them further, so that every worker gets a call (one group of 18 on 2
    workers: 9 + 9)."""
    groups: dict[Hashable, list[tuple[Case, int]]] = {}
    for i, item in enumerate(todo):
        groups.setdefault(i if sweep.group is None else sweep.group(item[0].config),
                          []).append(item)
    share = -(-workers // max(len(groups), 1))  # calls per group that occupy every worker
    calls = []
    for members in groups.values():
        parts = min(len(members),
                    max(-(-len(members) // (sweep.queue * sweep.batch_size)), share))
        bounds = [len(members) * k // parts for k in range(parts + 1)]
        calls += [members[a:b] for a, b in itertools.pairwise(bounds)]
    return calls


def _tasks(calls: Sequence[Any], max_tasks: int = MAX_TASKS) -> list[list[Any]]:
    """``calls`` in order, as at most ``max_tasks`` tasks of consecutive calls (one call a
    task while they are fewer; sizes that differ by at most one)."""
    n = len(calls)
    parts = min(n, max_tasks)
    bounds = [n * k // parts for k in range(parts + 1)] if parts else [0]
    return [list(calls[a:b]) for a, b in itertools.pairwise(bounds)]


def _submitted(executor: Executor, sweep: Sweep, tasks: Sequence[list[list[tuple[Case, int]]]]
               ) -> Iterator[tuple[list[list[tuple[Case, int]]], Any]]:
    """Each task with its future as it finishes, submitting ahead only a window of
    ``max(MIN_IN_FLIGHT, IN_FLIGHT_PER_SLOT x slots)`` tasks, topped up by half a window
    once half of it has finished: a Dask scheduler is slow to take 10^5 tasks at once
    (dask/distributed#2181), and this process holds the rest as plain lists. A finished
    future is found by its done callback (a queue), not by scanning the running ones."""
    window = max(MIN_IN_FLIGHT, IN_FLIGHT_PER_SLOT * executor.slots)
    waiting = iter(tasks)
    running: dict[Any, list[list[tuple[Case, int]]]] = {}
    finished: queue.SimpleQueue = queue.SimpleQueue()
    while True:
        room = window - len(running)
        for task in itertools.islice(waiting, room):
            future = executor.submit(execute_calls, sweep.run, [
                ([c.config for c, _ in call], sweep.timeout_s * len(call)) for call in task],
                sweep.batch_size)
            running[future] = task
            future.add_done_callback(finished.put)
            room -= 1
        if not running:
            return
        top_up = window // 2 if room == 0 else 0  # room left: nothing is waiting any more
        while len(running) > top_up:
            future = finished.get()
            yield running.pop(future), future


def run_sweep(
    sweep: Sweep, configs: Sequence[Mapping[str, Any]], out: str | Path, *,
    workers: int | None = None, scheduler: Any = None, resume: bool = False,
    progress: bool | None = None,
) -> SweepResult:
    """Run the cases of ``configs`` not yet finished and return every case's record.

    Parameters
    ----------
    sweep:
        The case function and how to group, time and retry cases.
    configs:
        One JSON-ready mapping per case (the full configuration: it is the case's identity).
    out:
        The sweep folder; case files go to ``out/cases/``.
    workers:
        Processes of the local pool or of a Dask LocalCluster (default: all cores).
    scheduler:
        None (local pool), ``"local"`` (a Dask LocalCluster), a Dask scheduler address or a
        Dask cluster object (``SLURMCluster``, ``PBSCluster``, ``LocalCluster``: anything
        with a ``scheduler_address``; the caller keeps and closes it).
    resume:
        Skip finished cases, retry failed ones (see the module notes).
    progress:
        Show a progress bar (rate and ETA, on stderr); None: only on a terminal.

    Returns
    -------
    SweepResult
        Records read back from the case files, in the order of ``configs``.

    Raises
    ------
    SweepError
        Bad input, before anything is written.
    """
    versions = case_versions()
    cases = plan(configs, versions)
    workers = check_workers(workers)
    out = Path(out)
    executor = open_executor(workers, scheduler, preload=[sweep.run.__module__])
    finished = False
    try:
        todo, skipped, corrupt, old = _pending(out, cases, resume, sweep)
        (out / CASES_DIR).mkdir(parents=True, exist_ok=True)
        with tqdm(total=len(todo), desc=sweep.name, unit="case", file=sys.stderr,
                  disable=None if progress is None else not progress, smoothing=0.1) as bar:
            tasks = _tasks(_calls(todo, sweep, max(workers, executor.slots)))
            for task, future in _submitted(executor, sweep, tasks):
                try:
                    results = future.result()
                except Exception as exc:  # the worker died (pool broken, Dask lost it)
                    failed = Outcome(Status.ERROR, message=f"the worker failed: "
                                                           f"{type(exc).__name__}: {exc}")
                    results = [([failed] * len(call), float("nan")) for call in task]
                for call, (outcomes, wall) in zip(task, results, strict=True):
                    for (case, attempt), outcome in zip(call, outcomes, strict=True):
                        write_case(out, case, versions, outcome, attempt, wall / len(call))
                    bar.update(len(call))
        finished = True
    finally:
        executor.close(abort=not finished)
    return SweepResult(records=collect(out, cases), ran=len(todo), skipped=skipped,
                       corrupt=corrupt, stale=old)
