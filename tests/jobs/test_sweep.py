"""Stories of the crash-safe sweep runner: one atomic file per case, resume after a crash,
corrupt files rerun, bounded retries, timeouts, the same aggregate on Dask, and bad input
rejected before anything is written.

The runner is generic: most stories use the toy case function of this file (it squares
``x``, sleeps, or raises as its configuration says); the crash and Dask stories run the real
friction sweep on a tiny grid.
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from dataclasses import replace
from pathlib import Path

import pytest

from ttwr_mj.cli import main
from ttwr_mj.core.trajectory import Status
from ttwr_mj.jobs import sweep as sweep_module
from ttwr_mj.jobs.cases import (
    CASES_DIR,
    Outcome,
    Sweep,
    SweepError,
    case_key,
    case_versions,
    read_case,
    write_case,
)
from ttwr_mj.jobs.sweep import run_sweep
from ttwr_mj.output.tables import csv_text
from ttwr_mj.studies.friction.cases import FRICTION_SWEEP, friction_configs
from ttwr_mj.studies.friction.onset import sweep_aggregate
from ttwr_mj.studies.mismatch.cases import plan_monte_carlo, sweep_of
from ttwr_mj.studies.mismatch.stats import case_rows, csv_columns

ROOT = Path(__file__).resolve().parents[2]


def toy_cases(configs: list[dict]) -> list[Outcome]:
    """Square x; sleep ``sleep`` seconds first; raise if ``fail``."""
    out = []
    for c in configs:
        time.sleep(c.get("sleep", 0.0))
        if c.get("fail"):
            raise ValueError(f"case x = {c['x']} was told to fail")
        out.append(Outcome(Status.OK, {"y": c["x"] ** 2}))
    return out


TOY = Sweep(name="toy", run=toy_cases)


def toy_cases_with_cube(configs: list[dict]) -> list[Outcome]:
    """The toy case function of a later version of the code: it records x cubed too."""
    return [Outcome(o.status, {**o.metrics, "cube": c["x"] ** 3})
            for o, c in zip(toy_cases(configs), configs, strict=True)]


def toy_metric_names(config: dict) -> tuple[str, ...]:
    return ("y", "cube")


def batch_sizes(configs: list[dict]) -> list[Outcome]:
    """Each case reports how many cases shared its call."""
    return [Outcome(Status.OK, {"batch": len(configs)}) for _ in configs]


def _files(out: Path) -> list[Path]:
    return sorted((out / CASES_DIR).glob("*.json"))


def test_each_case_is_one_file_named_by_its_hash_and_the_aggregate_reads_them(
        tmp_path: Path) -> None:
    configs = [{"x": x} for x in range(5)]
    result = run_sweep(TOY, configs, tmp_path, workers=2)
    versions = case_versions()
    assert set(versions) == {"ttwr_mj", "mujoco"}
    keys = [case_key(c, versions) for c in configs]
    assert [f.stem for f in _files(tmp_path)] == sorted(keys)
    assert [r["key"] for r in result.records] == keys  # in the order of the configurations
    assert [r["metrics"]["y"] for r in result.records] == [0, 1, 4, 9, 16]
    assert {r["status"] for r in result.records} == {"ok"}
    assert (result.ran, result.skipped, result.corrupt) == (5, 0, 0)
    # the key covers the whole configuration and the versions
    assert case_key({"x": 1}, versions) != case_key({"x": 1, "extra": 0}, versions)
    assert case_key({"x": 1}, versions) != case_key({"x": 1}, {**versions, "mujoco": "0"})


def test_a_monte_carlo_interrupted_and_resumed_under_slot_refill_writes_the_same_cases_csv(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    # 9 slip-free runs (the nominal and 8 sampled) on 2 slots, calls of at most 2 batches'
    # worth: 3 calls of 3, each refilling a slot. Ctrl-C (KeyboardInterrupt) after the 4th
    # case file, in the middle of the second call; the resumed sweep runs the 5 others in
    # calls of 2 and 3, in other slots and with other neighbours than the first time.
    plan = plan_monte_carlo("cycloid", "analytic", 8, 0, sensitivity=False, t_end=1.0)
    sweep = replace(sweep_of("analytic", 2), queue=2)
    configs = plan.configs()

    ran = []

    def cases_csv(out: Path, **kwargs) -> str:
        result = run_sweep(sweep, configs, out, workers=1, progress=False, **kwargs)
        ran.append(result.ran)
        return csv_text(csv_columns(plan), case_rows(result.records))

    whole = cases_csv(tmp_path / "whole")
    written = []

    def interrupt_after_four(*args, **kwargs):
        if len(written) == 4:
            raise KeyboardInterrupt
        written.append(write_case(*args, **kwargs))

    with monkeypatch.context() as m:
        m.setattr(sweep_module, "write_case", interrupt_after_four)
        with pytest.raises(KeyboardInterrupt):
            cases_csv(tmp_path / "killed")
    assert len(_files(tmp_path / "killed")) == 4
    assert cases_csv(tmp_path / "killed", resume=True) == whole  # byte for byte
    assert ran == [9, 5]


def test_a_group_larger_than_a_batch_is_split_into_calls_of_even_size(tmp_path: Path) -> None:
    # 40 cases of one group at most 32 a call: two calls of 20, not 32 + 8; the 3 cases of
    # the other group share one call.
    sweep = Sweep(name="sizes", run=batch_sizes, group=lambda c: c["g"], batch_size=32)
    configs = [{"g": 0, "x": x} for x in range(40)] + [{"g": 1, "x": x} for x in range(3)]
    records = run_sweep(sweep, configs, tmp_path, workers=1).records
    assert [r["metrics"]["batch"] for r in records] == [20] * 40 + [3] * 3


def test_a_sweep_of_fewer_groups_than_workers_still_gives_every_worker_a_call(
        tmp_path: Path) -> None:
    sweep = Sweep(name="sizes", run=batch_sizes, group=lambda c: c["g"], batch_size=32)
    one_group = [{"g": 0, "x": x} for x in range(18)]
    records = run_sweep(sweep, one_group, tmp_path / "a", workers=2).records
    assert [r["metrics"]["batch"] for r in records] == [9] * 18
    records = run_sweep(sweep, one_group[:1], tmp_path / "b", workers=2).records
    assert [r["metrics"]["batch"] for r in records] == [1]  # a call holds at least one case


def test_resume_skips_finished_cases_and_retries_failed_ones_a_bounded_number_of_times(
        tmp_path: Path) -> None:
    sweep = replace(TOY, max_attempts=2)
    configs = [{"x": 1}, {"x": 2, "fail": True}]
    first = run_sweep(sweep, configs, tmp_path, workers=1)
    failed = first.records[1]
    assert failed["status"] == "error"
    assert failed["message"] == "ValueError: case x = 2 was told to fail"
    assert failed["attempts"] == 1
    second = run_sweep(sweep, configs, tmp_path, workers=1, resume=True)
    assert (second.ran, second.skipped) == (1, 1)  # only the failed case ran again
    assert second.records[1]["attempts"] == 2
    assert second.records[0] == first.records[0]  # the finished case's file is untouched
    third = run_sweep(sweep, configs, tmp_path, workers=1, resume=True)
    assert (third.ran, third.skipped) == (0, 2)  # attempts exhausted: left as an error
    assert third.records[1]["status"] == "error"


def test_a_corrupt_or_half_written_case_file_is_detected_and_rerun(tmp_path: Path) -> None:
    configs = [{"x": x} for x in range(4)]
    clean = run_sweep(TOY, configs, tmp_path, workers=1).records
    files = {r["key"]: tmp_path / CASES_DIR / f"{r['key']}.json" for r in clean}
    half, edited, gone = (files[r["key"]] for r in clean[:3])
    half.write_bytes(half.read_bytes()[:40])  # a write cut short
    record = json.loads(edited.read_text())
    record["metrics"]["y"] = 123  # a result changed by hand: the checksum no longer matches
    edited.write_text(json.dumps(record))
    gone.unlink()
    assert read_case(tmp_path, clean[0]["key"]) is None
    assert read_case(tmp_path, clean[1]["key"]) is None
    resumed = run_sweep(TOY, configs, tmp_path, workers=1, resume=True)
    assert (resumed.ran, resumed.skipped, resumed.corrupt) == (3, 1, 2)
    assert [r["metrics"] for r in resumed.records] == [r["metrics"] for r in clean]


def test_a_case_file_of_an_earlier_case_function_is_stale_and_runs_again(
        tmp_path: Path) -> None:
    # the case files of TOY (y only) under the same package version, so the same keys; the
    # case function now also records the cube and says so: resume runs the two files that
    # lack it again and keeps the one the new function wrote
    configs = [{"x": x} for x in range(3)]
    run_sweep(TOY, configs, tmp_path, workers=1)
    newer = Sweep(name="toy", run=toy_cases_with_cube, metrics=toy_metric_names)
    run_sweep(newer, configs[:1], tmp_path, workers=1)
    resumed = run_sweep(newer, configs, tmp_path, workers=1, resume=True)
    assert (resumed.ran, resumed.skipped, resumed.corrupt, resumed.stale) == (2, 1, 0, 2)
    assert [r["metrics"] for r in resumed.records] == [{"y": x * x, "cube": x ** 3}
                                                      for x in range(3)]
    again = run_sweep(newer, configs, tmp_path, workers=1, resume=True)
    assert (again.ran, again.skipped, again.stale) == (0, 3, 0)


def test_a_case_past_its_wall_clock_limit_times_out_and_the_others_finish(
        tmp_path: Path) -> None:
    sweep = replace(TOY, timeout_s=0.5)
    result = run_sweep(sweep, [{"x": 3}, {"x": 4, "sleep": 60.0}], tmp_path, workers=2)
    ok, late = result.records
    assert ok["status"] == "ok" and ok["metrics"] == {"y": 9}
    assert late["status"] == "timeout"
    assert "wall-clock limit of 0.5 s" in late["message"]
    assert late["wall_s"] < 30.0  # stopped, not waited for


@pytest.mark.parametrize(("configs", "kwargs", "match"), [
    ([], {}, "the sweep has no cases"),
    ([{"x": 1}, {"x": 1}], {}, r"case 1 repeats case 0"),
    ([{"x": float("nan")}], {}, "is not JSON"),
    ([{"x": 1}], {"workers": 0}, r"--workers = 0 must be an integer >= 1"),
    ([{"x": 1}], {"scheduler": " "}, r"--scheduler = ' ' must be 'local' or an address"),
])
def test_bad_input_is_rejected_before_any_case_starts_and_nothing_is_written(
        configs: list, kwargs: dict, match: str, tmp_path: Path) -> None:
    out = tmp_path / "sweep"
    with pytest.raises(SweepError, match=match):
        run_sweep(TOY, configs, out, **kwargs)
    assert not out.exists()


def _script(*args: str, **popen: object) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(ROOT / "scripts" / "sweep_friction.py"), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **popen)


GRID = ["--scenario", "circle", "--friction", "0.03:1:6", "--speed-scale", "1",
        "--t-end", "1.5", "--batch", "1", "--workers", "1", "--members", "3", "--no-refine"]


@pytest.mark.slow
def test_a_sweep_killed_half_way_resumes_without_losing_or_duplicating_a_case(
        tmp_path: Path) -> None:
    killed, whole = tmp_path / "killed", tmp_path / "whole"
    proc = _script(*GRID, "--out", str(killed), start_new_session=True)
    deadline = time.monotonic() + 120.0
    while len(_files(killed)) < 2 and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the script and its worker, mid-sweep
    proc.communicate()
    survivors = {f.stem: f.read_bytes() for f in _files(killed)}
    assert 2 <= len(survivors) < 6, "the kill came too late to test a resume"
    assert not (killed / "cases.csv").exists()

    resumed = _script(*GRID, "--out", str(killed), "--resume")
    stdout, stderr = resumed.communicate(timeout=300)
    assert resumed.returncode == 0, stderr
    runs = re.search(r"6 cases on the grid, (\d+) runs with the onsets' refinement and the "
                     r"ensembles: (\d+) run, (\d+) already finished", stdout)
    assert runs is not None, stdout
    total, ran, skipped = map(int, runs.groups())
    assert (ran, skipped) == (total - len(survivors), len(survivors)) and total > 6
    assert len(_files(killed)) == total
    assert {f.stem: f.read_bytes() for f in _files(killed) if f.stem in survivors} == survivors

    uninterrupted = _script(*GRID, "--out", str(whole))
    _, stderr = uninterrupted.communicate(timeout=300)
    assert uninterrupted.returncode == 0, stderr
    assert "case/s" not in stderr  # no progress bar when stderr is not a terminal
    assert (killed / "cases.csv").read_text() == (whole / "cases.csv").read_text()
    onsets = [json.loads((folder / "onset.json").read_text()) for folder in (killed, whole)]
    for onset in onsets:  # the provenance names the run (its command line, its date)
        onset.pop("provenance")
    assert onsets[0] == onsets[1]


@pytest.mark.slow
def test_a_sweep_on_a_dask_local_cluster_gives_the_aggregate_of_the_local_runner(
        tmp_path: Path) -> None:
    configs = friction_configs(["circle"], [0.03, 1.0], [1.0, 2.0], t_end=0.5)
    local = run_sweep(FRICTION_SWEEP, configs, tmp_path / "local", workers=2)
    dask = run_sweep(FRICTION_SWEEP, configs, tmp_path / "dask", workers=2, scheduler="local")
    assert [r["key"] for r in dask.records] == [r["key"] for r in local.records]
    assert sweep_aggregate(dask.records) == sweep_aggregate(local.records)


@pytest.mark.parametrize(("args", "match"), [
    (["--friction", "0,1"], "--friction '0,1': 0.0 is out of range: each value must be a "
                            "finite number > 0"),
    (["--friction", "-0.5,1"], "--friction '-0.5,1': -0.5 is out of range"),  # not argparse's
    (["--friction", "0.5,1,0.5"], "--friction '0.5,1,0.5' gives 0.5 more than once"),
    (["--speed-scale", "nan"], "--speed-scale 'nan': nan is out of range"),
    (["--link", "1e-4"], "--link 0.0001: RobotParams.link_length = 0.0001 is out of range for "
                         "the MuJoCo plant: must be > 0.01386 m"),
    (["--mu", "1"], "--mu 1.0: RobotParams.mu = 1.0 is out of range: must be < 1"),
    (["--friction", ""], "--friction is empty"),
    (["--friction", "0.1:1:x"], "--friction '0.1:1:x' is not a LIST"),
    (["--speed-scale", "0.5,fast"], "--speed-scale '0.5,fast' is not a LIST"),
    (["--scenario", "spiral"], "scenario = 'spiral' is not one of cycloid, polynomial, circle"),
    (["--workers", "0"], "--workers = 0 must be an integer >= 1"),
    pytest.param(["--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler",
                 marks=pytest.mark.slow),  # waits for the connection's timeout
])
def test_the_script_rejects_bad_input_with_exit_status_2_and_writes_nothing(
        args: list, match: str, tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    out = tmp_path / "sweep"
    with pytest.raises(SystemExit) as stop:
        main(["sweep", "--scenario", "circle", *args, "--out", str(out)])
    assert stop.value.code == 2
    assert match in capsys.readouterr().err
    assert not out.exists()


# -- the workers die with the sweep ---------------------------------------------------------
def _session(sid: int) -> list[str]:
    """The live (not zombie) processes of session ``sid``: the sweep, its fork server,
    workers and resource tracker all are, as they are started from it."""
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            stat = Path(f"/proc/{pid}/stat").read_text()
            command = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()
        except OSError:  # ended meanwhile
            continue
        state, _, _, session = stat[stat.rindex(")") + 2:].split()[:4]
        if int(session) == sid and state != "Z":
            found.append(f"{pid} {command[:120]}")
    return found


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _started_sweep(tmp_path: Path) -> tuple[subprocess.Popen, Path]:
    """A two-worker sweep in a session of its own, once its workers run; output to files
    (a pipe held open by an orphan would hang the test). Sixteen one-case batches of the
    circle (about 0.7 s each on 4.1 at 80k steps/s), so that the sweep is still running when
    the test signals it, on a fast machine too."""
    log = tmp_path / "stderr.txt"
    with open(log, "w") as err:
        proc = subprocess.Popen(
            [sys.executable, str(ROOT / "scripts" / "sweep_friction.py"), "--scenario",
             "circle", "--friction", "0.2:1:16", "--speed-scale", "1", "--t-end", "60",
             "--batch", "1", "--workers", "2", "--out", str(tmp_path / "sweep")],
            stdout=subprocess.DEVNULL, stderr=err, start_new_session=True,
            # as in a terminal: a shell that runs the tests in the background (cmd &) has
            # SIGINT ignored, which the child would inherit, and Python keeps it ignored
            preexec_fn=_default_sigint)
    deadline = time.monotonic() + 60.0
    while len(_session(proc.pid)) < 5 and time.monotonic() < deadline:  # + forkserver,
        time.sleep(0.05)                                     # tracker and two workers
    assert len(_session(proc.pid)) >= 5, _session(proc.pid)
    time.sleep(0.5)  # the workers are inside their cases
    return proc, log


def _left_after(sid: int, seconds: float) -> list[str]:
    deadline = time.monotonic() + seconds
    while _session(sid) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = _session(sid)
    for line in left:  # do not leave them to the next test
        os.kill(int(line.split()[0]), signal.SIGKILL)
    return left


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads Linux's /proc")
def test_a_sigkilled_sweep_leaves_no_process_behind(tmp_path: Path) -> None:
    proc, _ = _started_sweep(tmp_path)
    os.kill(proc.pid, signal.SIGKILL)  # the coordinator only, as an OOM killer would
    proc.wait(timeout=10)
    assert _left_after(proc.pid, 5.0) == []  # measured: gone within 0.5 s


def _semaphores(sid: int) -> set[Path]:
    """The named semaphores the processes of session ``sid`` have mapped (/dev/shm/sem.*)."""
    found = set()
    for line in _session(sid):
        try:
            maps = Path(f"/proc/{line.split()[0]}/maps").read_text()
        except OSError:
            continue
        found |= {Path(part) for part in maps.split() if part.startswith("/dev/shm/sem.")}
    return found


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads Linux's /proc")
def test_a_sigkilled_sweep_leaves_no_semaphore_behind_and_no_warning(tmp_path: Path) -> None:
    """The pool's queues hold five named semaphores, which the coordinator would remove on
    closing the pool; killed, it leaves them to the workers (sweep._orphaned), not to the
    resource tracker's 'There appear to be 5 leaked semaphore objects'."""
    proc, log = _started_sweep(tmp_path)
    semaphores = _semaphores(proc.pid)
    assert len(semaphores) >= 5, semaphores
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait(timeout=10)
    assert _left_after(proc.pid, 5.0) == []
    assert [p for p in semaphores if p.exists()] == []
    assert "leaked" not in log.read_text()


@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads Linux's /proc")
def test_ctrl_c_stops_a_sweep_cleanly_and_says_how_to_resume(tmp_path: Path) -> None:
    proc, log = _started_sweep(tmp_path)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal sends on Ctrl-C: the whole group
    assert proc.wait(timeout=30) == 130
    assert _left_after(proc.pid, 5.0) == []
    stderr = log.read_text()
    assert "Traceback" not in stderr
    assert stderr.rstrip().endswith(f"--out {tmp_path / 'sweep'} --resume"), stderr


# -- how it scales: tasks of several calls, a window of them in flight ---------------------
def test_a_million_single_case_calls_are_ten_thousand_tasks() -> None:
    from ttwr_mj.jobs.sweep import MAX_TASKS, _tasks

    calls = list(range(1_000_000))
    tasks = _tasks(calls)
    assert len(tasks) == MAX_TASKS == 10_000
    assert {len(t) for t in tasks} == {100} and [c for t in tasks for c in t] == calls
    assert _tasks(calls[:7]) == [[c] for c in range(7)]  # few calls: one a task
    assert _tasks([]) == []


def test_only_a_window_of_tasks_is_in_flight_and_every_task_comes_back_once(
        monkeypatch: pytest.MonkeyPatch) -> None:
    """The scheduler holds a window of tasks, not the whole sweep (dask/distributed#2181):
    what a 10^6-case study needs to stay responsive."""
    import threading
    from concurrent.futures import ThreadPoolExecutor

    from ttwr_mj.jobs import sweep as runner

    monkeypatch.setattr(runner, "MIN_IN_FLIGHT", 8)
    in_flight, most, lock = 0, 0, threading.Lock()

    class Threads:
        slots = 1

        def __init__(self) -> None:
            self.pool = ThreadPoolExecutor(2)

        def submit(self, fn, *args):
            nonlocal in_flight, most
            with lock:
                in_flight += 1
                most = max(most, in_flight)
            future = self.pool.submit(fn, *args)
            future.add_done_callback(lambda _: self.done())
            return future

        def done(self) -> None:
            nonlocal in_flight
            with lock:
                in_flight -= 1

    cases = [runner.Case(str(i), {"x": i, "sleep": 0.001}) for i in range(200)]
    tasks = [[[(case, 1)]] for case in cases]
    executor = Threads()
    seen = [task[0][0][0].config["x"] for task, future in runner._submitted(executor, TOY, tasks)
            if future.result()[0][0][0].metrics["y"] == task[0][0][0].config["x"] ** 2]
    executor.pool.shutdown()
    assert sorted(seen) == list(range(200))
    assert most <= 8


def test_a_sweep_runs_on_a_cluster_object_the_caller_keeps(tmp_path: Path) -> None:
    """docs/dask.md's recipe with a LocalCluster standing in for a SLURMCluster or a
    PBSCluster: run_sweep takes the cluster itself, runs the cases on it, and leaves it to
    its owner."""
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=":0", silence_logs=40) as cluster:
        configs = [{"x": x} for x in range(5)]
        result = run_sweep(TOY, configs, tmp_path, scheduler=cluster, progress=False)
        assert [r["metrics"]["y"] for r in result.records] == [0, 1, 4, 9, 16]
        with distributed.Client(cluster) as client:  # still running
            assert client.submit(abs, -3).result() == 3


def test_the_old_import_of_run_sweep_works_and_warns() -> None:
    """``docs/dask.md`` showed ``from ttwr_mj.sim.sweep import run_sweep`` before the runner
    moved to ``ttwr_mj.jobs``: it still gives the runner, with a DeprecationWarning."""
    with pytest.warns(DeprecationWarning, match=r"ttwr_mj\.jobs\.sweep\.run_sweep"):
        from ttwr_mj.sim.sweep import run_sweep as old
    assert old is run_sweep
    import ttwr_mj.sim.sweep as old_module

    with pytest.raises(AttributeError, match=r"moved to ttwr_mj\.jobs"):
        old_module.Sweep  # noqa: B018
