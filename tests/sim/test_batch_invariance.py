"""A case's run does not depend on the batch it runs in: the same case alone, in a batch of 3
and in a batch of 8, at different slots and on 1 or 2 native threads, gives the same
trajectory bit for bit (every column, status and message), on every engine with a batched
plant. Its start offset comes from its identity (:func:`ttwr_mj.studies.ensemble.perturbation`
of its friction), not from its slot. This is what lets a sweep split its cases into batches
of any size (``jobs/sweep.py``) and a resumed sweep rerun a case in another batch."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from ttwr_mj.sim.config import preset
from ttwr_mj.sim.engines import get, names
from ttwr_mj.sim.run import run_batch
from ttwr_mj.studies.ensemble import perturbation

#: Frictions of the cases: slip-free (1.0, 0.7, ...) and past the cycloid's onset (0.05, 0.1),
#: so that the batches mix cases that slip with cases that roll.
FRICTIONS = (0.05, 0.3, 1.0, 0.7, 0.1, 0.5, 0.9, 0.2)
#: The case compared (friction 1.0) and where it sits: alone, slot 1 of 3, slot 7 of 8.
CASE = 2
LAYOUTS = ((CASE,), (0, CASE, 1), (0, 1, 3, 4, 5, 6, 7, CASE))
T_END = 0.4  # [s]: 200 control periods, enough for the slipping cases to differ


def _runs(engine: str, layout: tuple[int, ...], nthread: int):
    base = replace(preset("cycloid"), t_end=T_END)
    scenarios = [replace(base, ground=replace(base.ground, friction=FRICTIONS[i]))
                 for i in layout]
    offsets = [perturbation({"friction": FRICTIONS[i]}, 1) for i in layout]
    return run_batch(scenarios, engine, nthread=nthread, offsets=offsets)


@pytest.mark.parametrize("engine", [n for n in names()
                                    if get(n).make_batch is not None])
def test_a_case_gives_the_same_run_whatever_its_batch_slot_and_threads(engine: str) -> None:
    alone = _runs(engine, LAYOUTS[0], 1)[0]
    for layout, nthread in ((LAYOUTS[1], 1), (LAYOUTS[2], 2)):
        got = _runs(engine, layout, nthread)[layout.index(CASE)]
        assert (got.status, got.message) == (alone.status, alone.message)
        assert got.columns == alone.columns
        for column in alone.columns:
            assert np.array_equal(got[column], alone[column], equal_nan=True), \
                (engine, layout, column)
