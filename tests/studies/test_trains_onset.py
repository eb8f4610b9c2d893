"""The onset of slip against the train's length (studies/trains/onset.py): the quick run
writes its record and figure, brackets what it measured and predicts per axle."""

from __future__ import annotations

import json
from pathlib import Path

from PIL import Image

from ttwr_mj.core.trajectory import Status
from ttwr_mj.studies.trains.onset import HIGH, LOW, QUICK, measure


def test_the_quick_run_writes_the_onsets_of_each_train(tmp_path: Path) -> None:
    record = measure(tmp_path, quick=True, workers=1)
    assert json.loads((tmp_path / "onset.json").read_text()) == json.loads(json.dumps(record))
    with Image.open(tmp_path / "onset.png") as image:
        assert image.size[0] > 400
    cases = record["cases"]
    assert [(c["scenario"], c["trailers"]) for c in cases] == [
        (p, n) for p in QUICK["presets"] for n in QUICK["trains"]]
    for case in cases:
        n = case["trailers"]
        # the Coulomb estimate of every axle, the largest the train's
        assert list(case["predicted_axles"]) == ["tractor", "trailer",
                                                 *(f"trailer_{k}" for k in range(1, n))]
        assert case["predicted"] == max(case["predicted_axles"].values())
        first = case["runs"][0]
        assert first["friction"] == HIGH and Status(first["status"]) in Status
        lo, hi = case["bracket"]
        # the bracket is what the runs say: every run at or above hi held, the one at lo not
        for run in case["runs"]:
            if hi is not None and run["friction"] >= hi:
                assert run["holds"]
            if lo is not None and run["friction"] <= lo:
                assert not run["holds"]
        if lo is None and hi is not None:  # held down to the bottom of the range
            assert any(r["friction"] == LOW and r["holds"] for r in case["runs"])
        # the post-onset ensemble at lo: its member 0 is the bisection's unperturbed run
        ensemble = case["post_onset_ensemble"]
        if lo is None:
            assert ensemble is None
        else:
            assert ensemble["friction"] == lo and ensemble["members"] == QUICK["members"]
            assert ensemble["statuses"][0] == case["post_onset"]["status"]
            assert sum(p["count"] for p in ensemble["probabilities"].values()) == \
                QUICK["members"]
    assert record["provenance"]["command"] == "ttwr-mj trains"
