"""The main job on every core (``ttwr-mj bench --only validate``): ``ttwr-mj validate`` on all
cores against the same runs made one by one (``--workers 1``), each a fresh command."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from typing import Any

import numpy as np

from ttwr_mj.sim.config import PRESETS
from ttwr_mj.studies.validation import default_engines

#: The command line of ``ttwr-mj``, in this Python.
_COMMAND = (sys.executable, "-c", "import sys; from ttwr_mj.cli import main; "
                                  "sys.exit(main(sys.argv[1:]))")


def _seconds(scenarios: list[str], workers: int) -> float:
    """Wall time [s] of one ``ttwr-mj validate`` of ``scenarios`` on ``workers`` processes,
    from its start (imports included, as a user waits for it) to its exit."""
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        subprocess.run([*_COMMAND, "validate", "--scenario", *scenarios, "--out",
                        os.path.join(tmp, "out"), "--workers", str(workers)],
                       check=True, capture_output=True)
        return time.perf_counter() - start


def measure(quick: bool) -> dict[str, Any]:
    """``ttwr-mj validate`` as a user runs it (the three presets on the default engines,
    :func:`ttwr_mj.studies.validation.default_engines`; the circle alone with ``quick``):
    each time a fresh command, from its start to its exit (imports, the worker pool's start,
    figures and files included), on all cores (``validate_s``) and one by one
    (``--workers 1``, ``validate_one_by_one_s``), in interleaved rounds of alternating order
    (1 with ``quick``, else 4), medians; ``validate_speedup`` = one by one / all cores."""
    cores = os.cpu_count() or 1
    scenarios = ["circle"] if quick else list(PRESETS)
    rounds = 1 if quick else 4
    pooled, alone = [], []
    for r in range(rounds):
        for workers in ((cores, 1) if r % 2 == 0 else (1, cores)):
            (pooled if workers == cores else alone).append(_seconds(scenarios, workers))
    seconds, one_by_one = float(np.median(pooled)), float(np.median(alone))
    return {"validate_runs": len(scenarios) * len(default_engines()),
            "validate_workers": cores, "validate_rounds": rounds, "validate_s": seconds,
            "validate_one_by_one_s": one_by_one, "validate_speedup": one_by_one / seconds}
