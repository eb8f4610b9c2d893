"""The slip-free plant (``ttwr-mj bench --only analytic``): one slip-free run of the cycloid
preset through :func:`ttwr_mj.sim.run.run_scenario`, as ``ttwr-mj simulate`` makes it, and a
batch of them on the batched slip-free plant (:func:`ttwr_mj.bench.report.batch_steps`)."""

from __future__ import annotations

from ttwr_mj.bench.report import batch_steps, timed
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_scenario

#: Cases of the analytic batch: its cost per control period is nearly that of one case up to
#: hundreds (numpy calls on arrays), so a batch of a few is no measure of it.
BATCH = 512


def measure(quick: bool) -> dict[str, float]:
    """One analytic cycloid run (20 s simulated at 1 ms control): wall time and steps/s
    (control periods per second). ``analytic_batch_steps_per_s``: :data:`BATCH` copies of
    it as one batch, control periods of all cases per second."""
    sc = preset("cycloid")
    repeat = 1 if quick else 5
    seconds, traj = timed(lambda: run_scenario(sc, "analytic"), repeat)
    steps = traj["t"][-1] / sc.control_period
    return {"analytic_cycloid_run_s": seconds, "analytic_steps_per_s": steps / seconds,
            "analytic_batch_cases": BATCH,
            "analytic_batch_steps_per_s": batch_steps(sc, "analytic", BATCH, quick)}
