"""The tyre-force plant (``ttwr-mj bench --only tyre``): a batch of cycloid runs on the
batched tyre plant, beside the same batch on the batched slip-free plant in the same call
(:func:`ttwr_mj.bench.report.batch_steps`)."""

from __future__ import annotations

from ttwr_mj.bench.report import batch_steps
from ttwr_mj.sim.config import preset

#: Cases of each batch: the tyre plant's batch is vectorised in numpy like the slip-free
#: plant's, so its cost per control period is nearly that of one case up to hundreds.
BATCH = 256


def measure(quick: bool) -> dict[str, float]:
    """``tyre_batch_steps_per_s`` and ``tyre_analytic_batch_steps_per_s``: control periods of
    all cases per second of :data:`BATCH` copies of the cycloid preset (friction 1, the
    default tyres) as one batch on the tyre plant and on the slip-free plant, measured one
    after the other; ``tyre_vs_analytic_batch_ratio`` their ratio."""
    sc = preset("cycloid")
    tyre = batch_steps(sc, "tyre", BATCH, quick)
    analytic = batch_steps(sc, "analytic", BATCH, quick)
    return {"tyre_batch_cases": BATCH, "tyre_batch_steps_per_s": tyre,
            "tyre_analytic_batch_steps_per_s": analytic,
            "tyre_vs_analytic_batch_ratio": tyre / analytic}
