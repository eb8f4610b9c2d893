"""Where a sweep's calls run: a pool of local worker processes that die with the process that
started them (:class:`LocalExecutor`), or a Dask distributed client (:class:`DaskExecutor`).

The local workers are forked from a fork server (all cores by default). Each watches its
coordinator (:func:`_watch_parent`) and exits when it ends, even by SIGKILL, removing the named
semaphores of the pool's queues (:func:`_orphaned`: nothing left for multiprocessing's resource
tracker to warn of), after which the fork server and the resource tracker exit too; the
workers ignore Ctrl-C, and :meth:`LocalExecutor.close` with ``abort`` terminates them. Dask is
imported only for a ``scheduler`` (``pip install -e '.[cluster]'``): ``"local"`` starts a
``LocalCluster``, ``"tcp://HOST:PORT"`` connects to a running scheduler, and a cluster object
(``SLURMCluster``, ...) is used and left running.
"""

from __future__ import annotations

import multiprocessing
import multiprocessing.forkserver
import os
import select
import signal
import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import Future, ProcessPoolExecutor
from typing import Any, Protocol

from ttwr_mj.jobs.cases import SweepError

#: Seconds to wait for a Dask scheduler before calling it unreachable.
CONNECT_TIMEOUT_S = 5.0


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
    server imports the modules ``preload`` when it starts (the first call in a process
    decides what the server holds), so that its workers start without importing them."""
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(preload))
    return context


def start_server(preload: Sequence[str]) -> None:
    """Start the fork server of this process's local workers now, importing ``preload``
    (:func:`worker_context`), so that its imports run beside this process's own instead of
    after them: a pool made later forks its workers, their modules imported, at once. Once
    it runs, the server keeps what it holds (a later ``preload`` is not imported)."""
    worker_context(preload)
    multiprocessing.forkserver.ensure_running()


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
