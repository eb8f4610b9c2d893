"""A run's memory follows the time it simulates, not its time limit: the controller's preview
is tabulated as the run reaches it (the same numbers as the whole table), the batch recorder
grows with its samples, and a run with --t-end 1e5 that ends at the end of its path costs
what a run with the default time limit costs."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from ttwr_mj.core.curves import Circle
from ttwr_mj.core.paper_controller import Preview, lqr_gain
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_batch


def full_table(speed, gain, riccati, horizon: float, dt: float = 1e-3) -> np.ndarray:
    """b[1] on the whole grid at once, as Eq. 24's preview was tabulated before it was lazy."""
    a_cl = np.array([[0.0, 1.0], [0.0, 0.0]]) - np.array([[0.0], [1.0]]) @ gain
    slowest = float(np.min(np.abs(np.linalg.eigvals(a_cl).real)))
    # from well past the horizon, or from where the forcing has died out (b = 0 after it)
    tol = Preview.NEGLECT * Preview.ATOL * slowest / float(np.max(np.abs(riccati[:, 1])))
    t_far = min(horizon + 30.0 / slowest, speed.quiet_after(tol))
    sol = solve_ivp(lambda t, b: -a_cl.T @ b + riccati[:, 1] * speed(t)[1], (t_far, 0.0),
                    [0.0, 0.0], method="DOP853", rtol=1e-10, atol=Preview.ATOL,
                    dense_output=True)
    grid = np.arange(0.0, horizon + 2.0 * dt, dt)
    return np.where(grid <= t_far, sol.sol(grid)[1], 0.0)


@pytest.mark.parametrize("name", ["cycloid", "circle"])
def test_the_preview_filled_as_the_run_goes_is_the_whole_table(name: str) -> None:
    sc = preset(name)
    gain, riccati = lqr_gain(sc.gains)
    horizon = 70.0  # past the first block of the lazy table (65.5 s)
    preview = Preview.solve(sc.speed_target, gain, riccati, horizon)
    preview.at(0.5)
    assert len(preview._table) == Preview.BLOCK  # a query fills one block, not the horizon
    table = full_table(sc.speed_target, gain, riccati, horizon)
    times = np.concatenate([np.arange(len(table) + 100) * 1e-3,
                            np.random.default_rng(1).uniform(0.0, horizon + 1.0, 2000)])
    lazy = np.array([preview.at(t) for t in times])
    x = times / 1e-3
    i = x.astype(int)
    j = np.minimum(i, len(table) - 2)
    whole = np.where(i < len(table) - 1, table[j] + (x - j) * (table[j + 1] - table[j]), 0.0)
    assert np.array_equal(lazy, whole)  # bit for bit, and 0 past the horizon


def test_a_batch_keeps_only_the_samples_it_recorded() -> None:
    base = preset("circle")
    sc = replace(base, path=Circle(base.path.radius, laps=0.5), t_end=1e5)  # ends at ~9 s
    trajs = run_batch([sc, replace(sc, robot=replace(sc.robot, mu=0.4))])
    samples = max(len(tr) for tr in trajs)
    assert 1024 < samples < 2000  # past the recorder's first block: it grew
    store = trajs[0]["t"].base  # the recorder's block of the case its trajectory views
    assert store is not None and store.shape[1] <= 2 * max(samples, 1024)  # not 10^7


MEMORY = """
import resource, sys
from ttwr_mj.cli import main
for out, t_end in ((sys.argv[1], "60"), (sys.argv[2], "1e5")):  # the default, then 1e5
    assert main(["simulate", "--scenario", "circle", "--t-end", t_end, "--out", out]) == 0
    print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)  # kB on Linux, so far
"""


@pytest.mark.skipif(sys.platform != "linux", reason="ru_maxrss is in kB on Linux")
def test_a_run_with_t_end_1e5_that_ends_with_its_path_costs_what_a_default_run_costs(
        tmp_path: Path) -> None:
    proc = subprocess.run([sys.executable, "-c", MEMORY, str(tmp_path / "60"),
                           str(tmp_path / "1e5")], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")})
    assert proc.returncode == 0, proc.stderr
    default, long = (int(line) for line in proc.stdout.splitlines() if line.isdigit())
    # measured: 201 MB after the long run against 191 MB after the default one (7.6 GB
    # when the preview was tabulated over the whole --t-end); 25 % allows for the allocator
    assert long < 1.25 * default, f"{long / 1e3:.0f} MB after {default / 1e3:.0f} MB"
    for run in ("60", "1e5"):  # both end at the end of the path
        last = (tmp_path / run / "trajectory.csv").read_text().splitlines()[-1]
        assert math.isclose(float(last.split(",")[0]), 55.316, abs_tol=0.01)
