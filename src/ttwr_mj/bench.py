"""Benchmarks behind ``scripts/bench.py``: each returns a dict of named measurements.

Ratios are formed from numbers measured in the same call, on the same machine, one after the
other. ``quick`` gives a smoke-sized measurement in seconds; the default repeats more.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable
from typing import Any

from .scenario import preset
from .simulate import make_controller, make_plant, run_closed_loop, run_scenario
from .trajectory import Trajectory


def timed(fn: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    """Median wall time [s] of ``repeat`` calls of fn, and the last result."""
    times, result = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), result


def analytic(quick: bool) -> dict[str, float]:
    """One analytic cycloid run (20 s simulated at 1 ms control): wall time and steps/s."""
    sc = preset("cycloid")
    seconds, traj = timed(lambda: run_scenario(sc, "analytic"), 1 if quick else 5)
    steps = traj["t"][-1] / sc.control_period
    return {"analytic_cycloid_run_s": seconds, "analytic_steps_per_s": steps / seconds}


def mujoco_closed_loop(quick: bool) -> dict[str, float]:
    """Raw mj_step rate of the scene against the closed loop with the paper's controller.

    On the cycloid preset's model, setup (compiling, the preview table) excluded.
    ``closed_loop_steps_per_s``: measure, controller and advance every control period
    (2 physics steps), recording only the first and last samples: the controller's cost
    against the physics. ``closed_loop_recorded_steps_per_s``: the same with a recorded row
    every 10 ms (the default; a row computes the contact forces on a probe copy of the data).
    ``mj_step_raw_steps_per_s``: the recorded run's torques replayed open loop with mj_step
    (the same motion, no Python in the loop): the ceiling. Ratios are closed / raw.
    """
    import mujoco

    sc = preset("cycloid")
    repeat = 1 if quick else 3
    plant, controller = make_plant(sc, "mujoco"), make_controller(sc)
    x, y, heading = sc.path.start_pose()

    def closed_loop(record_period: float) -> Trajectory:
        plant.reset(x, y, heading, sc.phi0)
        return run_closed_loop(plant, controller, t_end=sc.duration, s_end=sc.path.length,
                               record_period=record_period)

    bare_s, _ = timed(lambda: closed_loop(sc.duration), repeat)
    recorded_s, traj = timed(lambda: closed_loop(sc.record_period), repeat)
    steps = round(traj["t"][-1] / sc.mujoco.timestep)
    per_sample = round(sc.record_period / sc.mujoco.timestep)
    torques = list(zip(traj["T_r"].tolist(), traj["T_l"].tolist(), strict=True))
    model, data = plant.model, plant.data

    def raw() -> float:
        plant.reset(x, y, heading, sc.phi0)
        t0 = time.perf_counter()
        for tr, tl in torques:
            data.ctrl[:] = (tr, tl)
            mujoco.mj_step(model, data, nstep=per_sample)
        return time.perf_counter() - t0

    raw_rate = len(torques) * per_sample / statistics.median(raw() for _ in range(repeat))
    bare, recorded = steps / bare_s, steps / recorded_s
    return {"mj_step_raw_steps_per_s": raw_rate, "closed_loop_steps_per_s": bare,
            "closed_loop_ratio": bare / raw_rate,
            "closed_loop_recorded_steps_per_s": recorded,
            "closed_loop_recorded_ratio": recorded / raw_rate}


def machine() -> dict[str, Any]:
    """Where the numbers were measured."""
    return {"cpu_count": os.cpu_count(), "machine": platform.machine(),
            "processor": platform.processor() or platform.machine(),
            "python": platform.python_version()}


def registry() -> dict[str, Callable[[bool], dict[str, float]]]:
    """Every benchmark by name (modules imported lazily)."""
    from . import friction, grid, render

    return {"analytic": analytic, "mujoco": mujoco_closed_loop, "grid": grid.benchmark,
            "batch": friction.benchmark, "render": render.benchmark}
