"""The tyre plant's onset of slip (the first wheel's force reaching friction x load) against
the Coulomb estimate of the slip-free twin, within the tolerance derived from the tyres'
creep below saturation (``docs/tyre.md``, "Onset"). Short runs: the circle's ramp, where its
estimate peaks (t = 0.98 s), and the cycloid's first second (its peak: the start)."""

from __future__ import annotations

from dataclasses import replace

import pytest

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.sim.config import load_scenario, preset, scenario_file
from ttwr_mj.studies.tyre.onset import creep_tolerance, tyre_onset


@pytest.mark.parametrize(("name", "t_end"), [("circle", 3.0), ("cycloid", 1.0)])
def test_the_onset_matches_the_coulomb_estimate_within_the_creep(name: str,
                                                                  t_end: float) -> None:
    found = tyre_onset(replace(preset(name), t_end=t_end), points=6, rounds=2)
    assert found.low < found.high and found.runs == 12
    assert (found.high - found.low) / found.onset < 0.05  # 1 / 25 of the first grid
    assert found.error <= found.tolerance, found.summary()


def test_the_tolerance_is_the_creep_at_saturation_and_the_lateral_split() -> None:
    sc = preset("circle")  # d = 0.2 m, kappa = 1 / sqrt(2), N = 49.05 N, C = 400 N/rad
    expected = 3 * 0.06 * 49.05 / 400 + 0.1 / 2 ** 0.5
    assert creep_tolerance(sc, 0.06) == pytest.approx(expected, rel=1e-6)


def test_a_ground_with_patches_is_refused() -> None:
    with pytest.raises(ParameterError, match=r"ground\.patches = 1 has ground patches"):
        tyre_onset(load_scenario(scenario_file("ice-patch")))
