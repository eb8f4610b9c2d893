"""Crash-safe parameter sweeps, generic over a case function, run locally or on Dask.

A sweep is a list of case configurations (JSON-ready dicts) and a :class:`Sweep`: the
function that runs a list of cases and returns one :class:`Outcome` each, and how cases may
be grouped into one call (a batch).

Case files
----------
Each case is identified by :func:`case_key`, a hash of its full configuration and of the
package and MuJoCo versions. Its result is written by the coordinating process, atomically
(:mod:`ttwr_mj.core.files`: temporary file, flush, fsync, rename), to ``OUT/cases/<key>.json``: the
schema tag, key, configuration, versions, status, message, metrics, attempts and wall time,
sealed with a SHA-256 checksum of all of it. Aggregates are built by reading the case files
of the sweep's keys (:func:`collect`), never by appending to a shared file, so a sweep killed
at any instant leaves only whole case files behind. A file that does not parse, lacks the
schema, names another key or fails its checksum is *corrupt*: it is rerun, never read as a
result.

Resume
------
Without ``resume`` every case runs (files are overwritten). With ``resume`` a case with a
valid file is skipped, unless its status is ``error`` or ``timeout`` (a failure of the run's
execution: an exception, a lost worker, the wall clock) and it has had fewer than
``Sweep.max_attempts`` attempts: then it runs again. The physical regimes (``ok``,
``slipped``, ``lost``, ``stalled``, ``incomplete``, ``singular``) are results, and
``diverged`` (a numerical failure or unphysical state) is deterministic: running such a case
again gives the same record, so neither is retried. Missing and corrupt cases run.

Execution
---------
Calls are grouped into tasks (one call a task, or several consecutive calls once a sweep
has more than :data:`MAX_TASKS` calls), submitted to an executor a window at a time (at most
``max(MIN_IN_FLIGHT, IN_FLIGHT_PER_SLOT x slots)`` tasks in flight, the next one as one
finishes), and their outcomes written as they complete; so a 10^6-case study is 10^4 tasks
of which the scheduler holds about a thousand (``docs/dask.md``, "How it scales"). By default
the executor is a pool of ``workers`` processes (forked from a fork server; all cores by
default) that die with the process that started them: each watches it
(:func:`_watch_parent`) and exits when it ends, even by SIGKILL, removing the named
semaphores of the pool's queues (:func:`_orphaned`: nothing left for multiprocessing's
resource tracker to warn of), after which the fork server and the resource tracker exit
too; the workers ignore Ctrl-C, and an interrupted sweep terminates them before it returns
(``KeyboardInterrupt`` propagates; the finished cases are on disk for ``resume``). With
``scheduler`` the same calls go to Dask distributed: ``"local"`` starts a
``LocalCluster`` of ``workers`` single-threaded processes, ``"tcp://HOST:PORT"`` connects to an
existing scheduler. Dask is imported only then (``pip install -e '.[cluster]'``). Every call
runs through :func:`execute`, which turns exceptions into ``error`` outcomes with their
message and enforces the wall-clock limit ``Sweep.timeout_s`` per case (``k * timeout_s``
for a call of k cases): by ``SIGALRM`` where the call runs on a process's main thread (the
local pool), and cooperatively everywhere (Dask runs calls on worker threads): a case
function reads :func:`deadline` and raises :class:`TimeoutError` once past it. Either way the
cases of the call get status ``timeout``.

Bad input (no cases, duplicate cases, a configuration that is not JSON, a bad worker count, an
unreachable scheduler, Dask missing) raises :class:`SweepError` before any case starts and
before anything is written.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import multiprocessing
import os
import queue
import select
import signal
import sys
import threading
import time
from collections.abc import Callable, Hashable, Iterator, Mapping, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from tqdm import tqdm

from ttwr_mj import __version__
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.files import atomic_write_text
from ttwr_mj.core.trajectory import Status

SCHEMA = "ttwr-mj.case/1"
CASES_DIR = "cases"
#: Statuses of a run whose execution failed (retried on resume): not the physical regimes,
#: nor ``diverged``, which a deterministic rerun repeats.
RETRY_STATUSES = frozenset({Status.ERROR, Status.TIMEOUT})
#: Modules the local pool's fork server imports once (with the case function's module, where
#: the server can import it), so that its workers start without importing them.
PRELOAD = ("mujoco", "ttwr_mj.sim.run")
#: Most cases of one sweep: its plan, case files and records stay in memory and on one disk.
MAX_CASES = 1_000_000
#: Seconds to wait for a Dask scheduler before calling it unreachable.
CONNECT_TIMEOUT_S = 5.0
#: Most tasks of one sweep: calls are merged into tasks of several calls beyond it, so that
#: a 10^6-case study of single-case calls is 10^4 tasks (docs/dask.md, "How it scales").
MAX_TASKS = 10_000
#: Tasks kept submitted per worker slot, and at least: the others wait in this process and
#: go as tasks finish, so the scheduler holds a few thousand tasks, not every one of them.
IN_FLIGHT_PER_SLOT = 4
MIN_IN_FLIGHT = 1024


class SweepError(ParameterError):
    """A sweep cannot start: no cases, duplicates, bad workers, no scheduler or no Dask."""


@dataclass(frozen=True)
class Outcome:
    """What a case function returns for one case."""

    status: Status
    metrics: Mapping[str, Any] = field(default_factory=dict)  # JSON-ready
    message: str = ""


CaseFunction = Callable[[list[dict[str, Any]]], list[Outcome]]


@dataclass(frozen=True)
class Sweep:
    """How to run the cases of one kind of sweep.

    Attributes
    ----------
    name:
        Label of the progress bar.
    run:
        ``run(configs) -> outcomes``, one per configuration, in order. A module-level
        function: it is pickled by reference to the worker processes.
    group:
        ``group(config)``: cases with equal values may run in one call (a batch); None runs
        every case alone. Module-level, like ``run``.
    batch_size:
        Most cases per call.
    timeout_s:
        Wall-clock limit per case [s].
    max_attempts:
        Runs of an ``error`` or ``timeout`` case, the first included, before resume leaves it.
    """

    name: str
    run: CaseFunction
    group: Callable[[Mapping[str, Any]], Hashable] | None = None
    batch_size: int = 16
    timeout_s: float = 900.0
    max_attempts: int = 3

    def __post_init__(self) -> None:
        for name in ("batch_size", "max_attempts"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SweepError(f"Sweep.{name} = {value!r} must be an integer >= 1")
        if not (isinstance(self.timeout_s, int | float) and self.timeout_s > 0.0
                and math.isfinite(self.timeout_s)):
            raise SweepError(f"Sweep.timeout_s = {self.timeout_s!r} must be a number > 0")


@dataclass(frozen=True)
class Case:
    """One case of a sweep: its key and its configuration."""

    key: str
    config: dict[str, Any]


@dataclass(frozen=True)
class SweepResult:
    """The records of every case of a sweep (in the order of the configurations) and what
    this call did: cases run, skipped as finished, and found corrupt (and so rerun)."""

    records: list[dict[str, Any]]
    ran: int
    skipped: int
    corrupt: int


def _canonical(obj: Any) -> bytes:
    return json.dumps(obj, sort_keys=True, separators=(",", ":")).encode("utf-8")


def case_versions() -> dict[str, str]:
    """The versions a case's key depends on: the package and MuJoCo."""
    import mujoco

    return {"ttwr_mj": __version__, "mujoco": mujoco.__version__}


def case_key(config: Mapping[str, Any], versions: Mapping[str, str]) -> str:
    """A 20-hex-digit SHA-256 of the configuration and the versions (canonical JSON)."""
    return hashlib.sha256(_canonical({"config": config, "versions": versions})).hexdigest()[:20]


def plan(configs: Sequence[Mapping[str, Any]], versions: Mapping[str, str]) -> list[Case]:
    """The cases of ``configs``, keyed; raises :class:`SweepError` for an empty list or one
    longer than :data:`MAX_CASES`, a configuration that is not a JSON object of finite
    values, or a case given twice."""
    if not configs:
        raise SweepError("the sweep has no cases: every list of values must be non-empty")
    if len(configs) > MAX_CASES:
        raise SweepError(f"the sweep has {len(configs)} cases: it must have at most "
                         f"{MAX_CASES:g}")
    cases, seen = [], {}
    for i, config in enumerate(configs):
        try:
            text = json.dumps(config, sort_keys=True, allow_nan=False)
        except (TypeError, ValueError) as exc:
            raise SweepError(f"case {i}: configuration {config!r} is not JSON: {exc}") from None
        plain = json.loads(text)
        if not isinstance(plain, dict):
            raise SweepError(f"case {i}: configuration {config!r} must be a mapping")
        key = case_key(plain, versions)
        if key in seen:
            brief = {k: v for k, v in plain.items() if not isinstance(v, dict | list)}
            raise SweepError(f"case {i} repeats case {seen[key]} (every case must differ): "
                             f"{json.dumps(brief)}")
        seen[key] = i
        cases.append(Case(key, plain))
    return cases


# ---------------------------------------------------------------------------- case files
def case_path(out: Path, key: str) -> Path:
    return Path(out) / CASES_DIR / f"{key}.json"


def seal(record: Mapping[str, Any]) -> dict[str, Any]:
    """``record`` with its ``checksum``: SHA-256 of the canonical JSON of everything else."""
    body = {k: v for k, v in record.items() if k != "checksum"}
    return {**body, "checksum": hashlib.sha256(_canonical(body)).hexdigest()}


def write_case(out: Path, case: Case, versions: Mapping[str, str], outcome: Outcome,
               attempts: int, wall_s: float) -> dict[str, Any]:
    """Write the case file of ``case`` atomically; return the record."""
    record = seal({
        "schema": SCHEMA, "key": case.key, "config": case.config, "versions": dict(versions),
        "status": str(outcome.status), "message": outcome.message,
        "metrics": dict(outcome.metrics), "attempts": attempts, "wall_s": wall_s,
    })
    atomic_write_text(case_path(out, case.key), json.dumps(record, indent=1, sort_keys=True)
                      + "\n")
    return record


def read_case(out: Path, key: str) -> dict[str, Any] | None:
    """The valid record of case ``key``, or None if its file is missing or corrupt."""
    try:
        record = json.loads(case_path(out, key).read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    if not isinstance(record, dict) or record.get("schema") != SCHEMA \
            or record.get("key") != key or seal(record) != record:
        return None
    try:
        Status(record["status"])
        if case_key(record["config"], record["versions"]) != key:
            return None
    except (KeyError, ValueError, TypeError):
        return None
    return record


def collect(out: Path, cases: Sequence[Case]) -> list[dict[str, Any]]:
    """The records of ``cases`` read from their files; raises RuntimeError for any missing."""
    records = [read_case(out, c.key) for c in cases]
    missing = [c.key for c, r in zip(cases, records, strict=True) if r is None]
    if missing:
        raise RuntimeError(f"{len(missing)} case files missing or corrupt in "
                           f"{Path(out) / CASES_DIR}: {', '.join(missing[:5])}")
    return records  # type: ignore[return-value]


# ---------------------------------------------------------------------------- on a worker
_here = threading.local()


def deadline() -> float | None:
    """The ``time.monotonic()`` by which the call running in this thread must end, or None."""
    return getattr(_here, "deadline", None)


class CaseTimeout(TimeoutError):
    """A call ran past its wall-clock limit."""


def _on_alarm(signum: int, frame: Any) -> None:
    raise CaseTimeout("SIGALRM")


def execute(run: CaseFunction, configs: list[dict[str, Any]],
            limit_s: float) -> tuple[list[Outcome], float]:
    """Run ``run(configs)`` within ``limit_s`` seconds; return the outcomes and the wall time.

    An exception gives every case status ``error`` with ``"Type: message"``; running past
    the limit (``SIGALRM`` on a main thread, or a :class:`TimeoutError` the case function
    raised on reading :func:`deadline`) gives ``timeout``.
    """
    start = time.monotonic()
    _here.deadline = start + limit_s
    alarm = threading.current_thread() is threading.main_thread() and hasattr(signal,
                                                                              "setitimer")
    previous = None
    if alarm:
        previous = signal.signal(signal.SIGALRM, _on_alarm)
        signal.setitimer(signal.ITIMER_REAL, limit_s)
    n = len(configs)
    try:
        outcomes = list(run(configs))
        if len(outcomes) != n or not all(isinstance(o, Outcome) for o in outcomes):
            raise TypeError(f"the case function returned {len(outcomes)} items for {n} cases, "
                            "not one Outcome each")
    except TimeoutError:
        outcomes = [Outcome(Status.TIMEOUT, message=f"the call of {n} case(s) ran past its "
                                                    f"wall-clock limit of {limit_s:g} s")] * n
    except Exception as exc:  # any failure of the cases is reported, not raised
        outcomes = [Outcome(Status.ERROR, message=f"{type(exc).__name__}: {exc}")] * n
    finally:
        if alarm:
            signal.setitimer(signal.ITIMER_REAL, 0.0)
            signal.signal(signal.SIGALRM, previous)
        _here.deadline = None
    return outcomes, time.monotonic() - start


# ---------------------------------------------------------------------------- executors
class Executor(Protocol):
    """What the sweep needs of an executor (a process pool or a Dask client)."""

    #: Calls it runs at once (worker processes, or the Dask workers' threads at its start).
    slots: int

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        """A future of ``fn(*args)``: ``result()``, ``add_done_callback(fn)``."""
        ...

    def close(self, abort: bool = False) -> None: ...


def worker_context(preload: Sequence[str] = ()) -> Any:
    """The multiprocessing context of the local workers: the ``forkserver`` context, whose
    server imports ``PRELOAD`` and ``preload`` when it starts (the first call in a process
    decides what the server holds)."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([*PRELOAD, *preload])
    return context


def _watch_parent(parent: int, semaphores: Sequence[str] = ()) -> None:
    """Block until process ``parent`` has ended, then remove the pool's ``semaphores``
    (:func:`_orphaned`) and end this process at once.

    A pool's workers wait on queues whose write ends they hold themselves, and each holds the
    fork server's liveness pipe, so without this they, the fork server and the resource
    tracker would outlive a killed coordinator forever. A pidfd (Linux >= 5.3) wakes at the
    parent's exit; elsewhere the parent is polled every half second.
    """
    try:
        handle = os.pidfd_open(parent)
    except ProcessLookupError:
        _orphaned(semaphores)
    except (AttributeError, OSError):  # no pidfd on this system: poll
        while True:
            time.sleep(0.5)
            try:
                os.kill(parent, 0)
            except ProcessLookupError:
                _orphaned(semaphores)
    select.select([handle], [], [])
    _orphaned(semaphores)


def _orphaned(semaphores: Sequence[str]) -> None:
    """End a worker whose coordinator has ended, after removing the named semaphores of the
    pool's queues: the coordinator made them (the fork server's workers open them by name)
    and would have removed them on closing the pool, but a SIGKILL leaves them to the
    resource tracker, which warns of leaked semaphores. Each worker tries; the one whose
    unlink succeeds tells the tracker, so that it has nothing left to clean up."""
    from multiprocessing import resource_tracker, synchronize

    for name in semaphores:
        try:
            synchronize.sem_unlink(name)
        except OSError:  # another worker was first
            continue
        resource_tracker.unregister(name, "semaphore")
    os._exit(1)


def _start_worker(parent: int, semaphores: Sequence[str] = ()) -> None:
    """Initializer of a local worker: ignore Ctrl-C (the coordinator stops the pool) and exit
    as soon as the coordinator ``parent`` ends, removing the pool's ``semaphores``
    (:func:`_watch_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    threading.Thread(target=_watch_parent, args=(parent, semaphores),
                     name="watch-coordinator", daemon=True).start()


def _semaphores(pool: ProcessPoolExecutor) -> tuple[str, ...]:
    """The names of the semaphores of ``pool``'s call and result queues (the locks and the
    bounded semaphore of a ``multiprocessing`` queue; named where workers are not forked)."""
    queues = [getattr(pool, "_call_queue", None), getattr(pool, "_result_queue", None)]
    locks = [getattr(q, attr, None) for q in queues for attr in ("_rlock", "_wlock", "_sem")]
    names = [getattr(getattr(lock, "_semlock", None), "name", None) for lock in locks]
    return tuple(name for name in names if name)


class LocalExecutor:
    """A pool of ``workers`` processes, each call on a worker's main thread.

    Workers are forked from a single-threaded fork server (``forkserver``: no threads of this
    process are copied), which imports ``preload`` once, so a new pool starts in milliseconds
    after the first. They die with this process (:func:`_start_worker`).
    """

    def __init__(self, workers: int, preload: Sequence[str] = ()) -> None:
        self.slots = workers
        self._pool = ProcessPoolExecutor(workers, mp_context=worker_context(preload),
                                         initializer=_start_worker, initargs=(os.getpid(),))
        # the queues exist once the pool does, its workers start at the first submit: each
        # learns the names of the queues' semaphores, to remove them if this process is
        # killed (ProcessPoolExecutor has no public way to pass them)
        self._pool._initargs = (os.getpid(), _semaphores(self._pool))

    def submit(self, fn: Callable[..., Any], *args: Any) -> Future:
        return self._pool.submit(fn, *args)


    def close(self, abort: bool = False) -> None:
        """Wait for the running calls and stop the workers; ``abort``: terminate them first
        (an interrupted sweep does not wait for its running calls)."""
        if abort:
            # ProcessPoolExecutor has no public way to stop running calls before Python 3.14
            # (terminate_workers); its worker processes are in _processes
            for process in list((getattr(self._pool, "_processes", None) or {}).values()):
                process.terminate()
        self._pool.shutdown(wait=True, cancel_futures=True)


class DaskExecutor:
    """A Dask distributed client: of a new ``LocalCluster`` (``scheduler="local"``, ``workers``
    single-threaded processes), of the scheduler at the address ``scheduler``, or of a
    cluster object the caller made and keeps (anything with a ``scheduler_address``:
    dask-jobqueue's ``SLURMCluster`` and ``PBSCluster``, a ``LocalCluster``;
    ``docs/dask.md``), which it leaves running.

    Raises
    ------
    SweepError
        When Dask is not installed or the scheduler cannot be reached within
        ``CONNECT_TIMEOUT_S``.
    """

    def __init__(self, scheduler: Any, workers: int) -> None:
        try:
            from dask import distributed
        except ImportError as exc:
            raise SweepError(f"--scheduler {scheduler!r} needs Dask distributed, which is not "
                             f"installed ({exc}): pip install -e '.[cluster]'") from None
        self._distributed = distributed
        self._cluster = None
        if scheduler == "local":
            # the scheduler's HTTP server on a free port (None still takes 8787, and warns
            # where another cluster of this machine holds it)
            self._cluster = distributed.LocalCluster(
                n_workers=workers, threads_per_worker=1, processes=True,
                dashboard_address=":0", silence_logs=40)
            scheduler = self._cluster
        address = getattr(scheduler, "scheduler_address", scheduler)
        try:
            self._client = distributed.Client(address, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise SweepError(f"cannot reach the Dask scheduler at --scheduler {address!r} "
                             f"within {CONNECT_TIMEOUT_S:g} s: {exc}") from None
        self.slots = sum(self._client.nthreads().values())  # 0 for a cluster still starting

    def submit(self, fn: Callable[..., Any], *args: Any) -> Any:
        return self._client.submit(fn, *args, pure=False)


    def close(self, abort: bool = False) -> None:
        self._client.close()
        if self._cluster is not None:
            self._cluster.close()


def check_workers(workers: int | None) -> int:
    """``workers``, or all cores for None; raises :class:`SweepError` unless an integer >= 1."""
    if workers is None:
        return os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise SweepError(f"--workers = {workers!r} must be an integer >= 1")
    return workers


def open_executor(workers: int, scheduler: Any, preload: Sequence[str] = ()) -> Executor:
    """The local pool (``scheduler`` None; its fork server imports the modules ``preload``)
    or a Dask client (see :class:`DaskExecutor`: ``"local"``, an address or a cluster)."""
    if scheduler is None:
        return LocalExecutor(workers, preload)
    if hasattr(scheduler, "scheduler_address"):
        return DaskExecutor(scheduler, workers)
    if not isinstance(scheduler, str) or not scheduler.strip():
        raise SweepError(f"--scheduler = {scheduler!r} must be 'local' or an address "
                         "such as tcp://HOST:8786")
    return DaskExecutor(scheduler, workers)


# ---------------------------------------------------------------------------- coordinator
def _pending(out: Path, cases: Sequence[Case], resume: bool,
             max_attempts: int) -> tuple[list[tuple[Case, int]], int, int]:
    """(case, attempt number) of the cases to run, and the counts skipped and corrupt."""
    todo, skipped, corrupt = [], 0, 0
    for case in cases:
        if not resume:
            todo.append((case, 1))
            continue
        record = read_case(out, case.key)
        if record is None:
            corrupt += case_path(out, case.key).exists()
            todo.append((case, 1))
        elif Status(record["status"]) in RETRY_STATUSES and record["attempts"] < max_attempts:
            todo.append((case, record["attempts"] + 1))
        else:
            skipped += 1
    return todo, skipped, corrupt


def _calls(todo: Sequence[tuple[Case, int]], sweep: Sweep,
           workers: int) -> list[list[tuple[Case, int]]]:
    """The pending cases in calls: by group (in order of first appearance), each group split
    into calls of at most ``batch_size`` cases and of sizes that differ by at most one (40
    cases at 32 a call: 20 + 20, not 32 + 8). A sweep of fewer groups than ``workers`` splits
    them further, so that every worker gets a call (one group of 18 on 2 workers: 9 + 9)."""
    groups: dict[Hashable, list[tuple[Case, int]]] = {}
    for i, item in enumerate(todo):
        groups.setdefault(i if sweep.group is None else sweep.group(item[0].config),
                          []).append(item)
    share = -(-workers // max(len(groups), 1))  # calls per group that occupy every worker
    calls = []
    for members in groups.values():
        parts = min(len(members), max(-(-len(members) // sweep.batch_size), share))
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


def execute_calls(run: CaseFunction, calls: list[tuple[list[dict[str, Any]], float]]
                  ) -> list[tuple[list[Outcome], float]]:
    """One task: :func:`execute` of each call ``(configs, limit_s)`` in turn."""
    return [execute(run, configs, limit) for configs, limit in calls]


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
                ([c.config for c, _ in call], sweep.timeout_s * len(call)) for call in task])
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
        todo, skipped, corrupt = _pending(out, cases, resume, sweep.max_attempts)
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
                       corrupt=corrupt)
