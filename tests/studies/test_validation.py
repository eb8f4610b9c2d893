"""``ttwr-mj validate`` on worker processes: the files of its runs made one by one, byte for
byte."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path

from ttwr_mj.sim.config import preset
from ttwr_mj.studies.validation import validate

#: Short runs (0.3 s of each preset): what is compared is how the runs are made, not how long.
T_END = 0.3


def test_validate_on_two_workers_writes_the_files_of_the_runs_made_one_by_one(
        tmp_path: Path) -> None:
    # two scenarios: one's figures may be drawn on the pool while the other's runs are made
    scenarios = [replace(preset(name), t_end=T_END) for name in ("circle", "cycloid")]
    engines = ["analytic", "mujoco"]
    one, two = tmp_path / "one", tmp_path / "two"
    alone = validate(scenarios, engines, one, progress=False, workers=1)
    pooled = validate(scenarios, engines, two, progress=False, workers=2)
    assert json.dumps(pooled) == json.dumps(alone)  # every number, bit for bit, in order
    assert list(pooled) == ["circle", "cycloid"]
    files = sorted(p.name for p in one.iterdir())
    assert files == sorted(p.name for p in two.iterdir())
    for name in files:
        if name == "summary.json":  # its provenance holds the date
            read = [json.loads((d / name).read_text()) for d in (one, two)]
            for record in read:
                record.pop("provenance")
            assert read[0] == read[1]
        else:
            assert (one / name).read_bytes() == (two / name).read_bytes(), name
