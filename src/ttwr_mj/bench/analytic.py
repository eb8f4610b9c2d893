"""The analytic closed loop (``ttwr-mj bench --only analytic``): one slip-free run of the
cycloid preset through :func:`ttwr_mj.sim.run.run_scenario`, as ``ttwr-mj simulate`` makes it,
and a batch of them through :func:`ttwr_mj.sim.run.run_batch`."""

from __future__ import annotations

from dataclasses import replace

from ttwr_mj.bench.report import timed
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_batch, run_scenario

#: Cases of the analytic batch: its cost per control period is nearly that of one case up to
#: hundreds (numpy calls on arrays), so a batch of a few is no measure of it.
BATCH = 512


def measure(quick: bool) -> dict[str, float]:
    """One analytic cycloid run (20 s simulated at 1 ms control): wall time and steps/s
    (control periods per second). ``analytic_batch_steps_per_s``: :data:`BATCH` copies of
    it as one batch on the batched slip-free plant, control periods of all cases per second
    (runs of 5 s with ``quick``)."""
    sc = preset("cycloid")
    repeat = 1 if quick else 5
    seconds, traj = timed(lambda: run_scenario(sc, "analytic"), repeat)
    steps = traj["t"][-1] / sc.control_period
    batch = replace(sc, t_end=5.0) if quick else sc
    batch_s, trajs = timed(lambda: run_batch([batch] * BATCH, "analytic"), repeat)
    batch_steps = sum(tr["t"][-1] for tr in trajs) / sc.control_period
    return {"analytic_cycloid_run_s": seconds, "analytic_steps_per_s": steps / seconds,
            "analytic_batch_cases": BATCH, "analytic_batch_steps_per_s": batch_steps / batch_s}
