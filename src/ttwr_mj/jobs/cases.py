"""The cases of a sweep: what a case function returns (:class:`Outcome`), how a kind of sweep
runs its cases (:class:`Sweep`), the cases' keys, their files, and the call of a case function
on a worker (:func:`execute`, within its wall-clock limit).

Each case is identified by :func:`case_key`, a hash of its full configuration and of the
package and MuJoCo versions. Its record is written atomically (:mod:`ttwr_mj.jobs.files`) to
``OUT/cases/<key>.json`` and sealed with a SHA-256 checksum (:func:`write_case`); a file that
does not parse, lacks the schema, names another key or fails its checksum is *corrupt*
(:func:`read_case` returns None); a valid one whose metrics lack a name the sweep says its
cases record (:attr:`Sweep.metrics`) is *stale* (:func:`stale`). The runner that schedules
the calls is :mod:`ttwr_mj.jobs.sweep`.
"""

from __future__ import annotations

import hashlib
import json
import math
import signal
import threading
import time
from collections.abc import Callable, Collection, Hashable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ttwr_mj import __version__
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.trajectory import Status
from ttwr_mj.jobs.files import atomic_write_text

SCHEMA = "ttwr-mj.case/1"
CASES_DIR = "cases"
#: Statuses of a run whose execution failed (retried on resume): not the physical regimes,
#: nor ``diverged``, which a deterministic rerun repeats.
RETRY_STATUSES = frozenset({Status.ERROR, Status.TIMEOUT})
#: Most cases of one sweep: its plan, case files and records stay in memory and on one disk.
MAX_CASES = 1_000_000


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
        Most cases a call steps at once: the slots of its batch, each refilled with the
        call's next case as its case ends (slot refill); the case function reads it as
        :func:`batch_slots`.
    queue:
        Batches' worth of cases a call holds: at most ``queue * batch_size`` cases, queued
        onto its ``batch_size`` slots (1: every case of a call has a slot from the start).
    timeout_s:
        Wall-clock limit per case [s].
    max_attempts:
        Runs of an ``error`` or ``timeout`` case, the first included, before resume leaves it.
    metrics:
        ``metrics(config)``: the metric names every run of that configuration records (the
        case function's; module-level). A case's key names the package's version, not its
        code, so a case file written by an earlier case function of the same version may
        lack some: such a record is stale (:func:`stale`) and resume runs it again. None:
        any record is taken.
    """

    name: str
    run: CaseFunction
    group: Callable[[Mapping[str, Any]], Hashable] | None = None
    batch_size: int = 16
    queue: int = 1
    timeout_s: float = 900.0
    max_attempts: int = 3
    metrics: Callable[[Mapping[str, Any]], Collection[str]] | None = None

    def __post_init__(self) -> None:
        for name in ("batch_size", "queue", "max_attempts"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise SweepError("must be an integer >= 1", owner="Sweep", field=name,
                                 value=value, valid="an integer >= 1")
        if not (isinstance(self.timeout_s, int | float) and self.timeout_s > 0.0
                and math.isfinite(self.timeout_s)):
            raise SweepError("must be a number > 0", owner="Sweep", field="timeout_s",
                             value=self.timeout_s, valid="a finite number > 0")


@dataclass(frozen=True)
class Case:
    """One case of a sweep: its key and its configuration."""

    key: str
    config: dict[str, Any]


@dataclass(frozen=True)
class SweepResult:
    """The records of every case of a sweep (in the order of the configurations) and what
    this call did: cases run, skipped as finished, and found corrupt or stale (and so
    rerun)."""

    records: list[dict[str, Any]]
    ran: int
    skipped: int
    corrupt: int
    stale: int = 0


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


def stale(record: Mapping[str, Any], sweep: Sweep) -> list[str]:
    """The metric names of ``sweep`` (:attr:`Sweep.metrics`) that the valid ``record`` lacks,
    sorted; empty when it has them all, when the sweep names none, and for a run whose
    execution failed (``error``, ``timeout``: it records no metrics)."""
    if sweep.metrics is None or Status(record["status"]) in RETRY_STATUSES:
        return []
    return sorted(set(sweep.metrics(record["config"])) - set(record["metrics"]))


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


def batch_slots() -> int | None:
    """The most cases the call running in this thread steps at once (its sweep's
    ``batch_size``: the slots of its batch, :func:`ttwr_mj.sim.run.run_batch`), or None."""
    return getattr(_here, "slots", None)


class CaseTimeout(TimeoutError):
    """A call ran past its wall-clock limit."""


def _on_alarm(signum: int, frame: Any) -> None:
    raise CaseTimeout("SIGALRM")


def execute(run: CaseFunction, configs: list[dict[str, Any]], limit_s: float,
            slots: int | None = None) -> tuple[list[Outcome], float]:
    """Run ``run(configs)`` within ``limit_s`` seconds, on ``slots`` slots (what
    :func:`batch_slots` reads); return the outcomes and the wall time.

    An exception gives every case status ``error`` with ``"Type: message"``; running past
    the limit (``SIGALRM`` on a main thread, or a :class:`TimeoutError` the case function
    raised on reading :func:`deadline`) gives ``timeout``.
    """
    start = time.monotonic()
    _here.deadline = start + limit_s
    _here.slots = slots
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
        _here.deadline = _here.slots = None
    return outcomes, time.monotonic() - start


def execute_calls(run: CaseFunction, calls: list[tuple[list[dict[str, Any]], float]],
                  slots: int | None = None) -> list[tuple[list[Outcome], float]]:
    """One task: :func:`execute` of each call ``(configs, limit_s)`` in turn, on ``slots``
    slots."""
    return [execute(run, configs, limit, slots) for configs, limit in calls]
