"""The statistics of ensembles past the onset (studies/ensemble.py) against independent
references: the Wilson interval's closed form, Holm's procedure on a textbook example, the
sample size from the normal approximation, and perturbations that depend only on the case
and the member."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.studies.ensemble import (
    MEMBERS,
    PERTURBATION,
    check_members,
    compare,
    distribution,
    holm,
    members_for,
    perturbation,
    proportion,
    status_probabilities,
)


def _wilson(k: int, n: int, z: float = 1.959963984540054) -> tuple[float, float]:
    """The Wilson score interval in closed form (Wilson 1927)."""
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z / (1 + z * z / n) * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize(("k", "n"), [(0, 16), (3, 16), (22, 44), (44, 44)])
def test_a_status_probability_carries_the_wilson_interval(k: int, n: int) -> None:
    got = proportion(k, n)
    assert got["p"] == k / n and (got["count"], got["runs"]) == (k, n)
    np.testing.assert_allclose(got["ci"], _wilson(k, n), atol=1e-12)


def test_holm_adjusts_as_the_step_down_procedure_does() -> None:
    # Holm (1979) on p = (0.01, 0.04, 0.03, 0.005): sorted 0.005, 0.01, 0.03, 0.04 times
    # 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04 -> running maximum 0.02, 0.03, 0.06, 0.06
    np.testing.assert_allclose(holm([0.01, 0.04, 0.03, 0.005]), [0.03, 0.06, 0.06, 0.02])
    assert holm([0.9, 0.8]) == [1.0, 1.0]


def test_the_default_ensemble_detects_a_difference_of_0_3_with_power_0_8() -> None:
    # the normal approximation for p1 = 0.35, p2 = 0.65 at alpha = 0.05, power 0.8:
    # (1.96 sqrt(0.5) + 0.8416 sqrt(0.455))^2 / 0.09 = 42.4 -> 43
    assert members_for() == 43 and MEMBERS == 44
    assert members_for(0.5) < members_for(0.3) < members_for(0.2)


def test_the_member_count_is_that_of_scipys_normal_quantiles() -> None:
    # members_for takes its quantiles from statistics.NormalDist (importing scipy.stats would
    # weigh on every worker's start): the same counts as with scipy.stats.norm for every
    # detectable difference in hundredths at the usual powers and confidences (the two
    # quantiles agree to 1.0e-15 relative on 200 001 levels from 0.5 to 0.999999: a count
    # could differ only where the bound lands within that of an integer)
    from scipy.stats import norm

    def with_scipy(difference: float, power: float, confidence: float) -> int:
        p1, p2 = 0.5 - difference / 2.0, 0.5 + difference / 2.0
        z_a, z_b = norm.ppf(1.0 - (1.0 - confidence) / 2.0), norm.ppf(power)
        root = z_a * math.sqrt(0.5) + z_b * math.sqrt(p1 * (1 - p1) + p2 * (1 - p2))
        return math.ceil(root * root / (difference * difference))

    for confidence in (0.9, 0.95, 0.99):
        for power in (0.5, 0.8, 0.9, 0.95):
            for hundredths in range(1, 100):
                d = hundredths / 100
                assert members_for(d, power, confidence) == with_scipy(d, power, confidence)


def test_two_ensembles_that_differ_by_far_more_than_their_intervals_are_told_apart() -> None:
    same = compare(["lost"] * 30 + ["ok"] * 14, ["lost"] * 28 + ["ok"] * 16)
    assert not same["differ"]
    apart = compare(["lost"] * 40 + ["ok"] * 4, ["lost"] * 10 + ["ok"] * 34)
    assert apart["differ"]
    assert apart["statuses"]["lost"]["p_holm"] < 1e-6
    three = compare(["lost"] * 20 + ["ok"] * 20 + ["tipped"] * 4,
                    ["lost"] * 20 + ["ok"] * 20 + ["tipped"] * 4)
    assert not three["differ"] and set(three["statuses"]) == {"lost", "ok", "tipped"}


def test_status_probabilities_and_distributions_describe_the_members() -> None:
    probs = status_probabilities(["lost", "ok", "lost", "lost"])
    assert list(probs) == ["lost", "ok"] and probs["lost"]["p"] == 0.75
    d = distribution([1.0, 2.0, None, float("nan"), 3.0])
    assert d["n"] == 3 and d["q50"] == 2.0 and (d["min"], d["max"]) == (1.0, 3.0)
    assert distribution([None])["q50"] is None


def test_a_members_start_depends_only_on_its_case_and_its_number() -> None:
    case = {"scenario": "cycloid", "friction": 0.4}
    assert perturbation(case, 0) == (0.0, 0.0, 0.0, 0.0)
    first = perturbation(case, 3)
    assert perturbation(dict(reversed(case.items())), 3) == first  # key order
    assert perturbation(case, 4) != first
    assert perturbation({**case, "friction": 0.5}, 3) != first
    np.testing.assert_allclose(perturbation(case, 3, 10.0), 10.0 * np.array(first))
    # the stated size: standard deviations 1 mm and 1 mrad over many members
    draws = np.array([perturbation(case, k) for k in range(1, 2001)])
    sd = [PERTURBATION["position_m"]] * 2 + [PERTURBATION["heading_rad"],
                                             PERTURBATION["hitch_rad"]]
    np.testing.assert_allclose(draws.std(axis=0), sd, rtol=0.1)  # 2000 draws: 1.6 % s.e.


@pytest.mark.parametrize("bad", [1, 0, -3, 4097, 2.5, True, "8"])
def test_an_ensemble_size_out_of_range_is_refused_naming_it(bad: object) -> None:
    with pytest.raises(ParameterError, match=r"^--members = .* is out of range: must be an "
                                             r"integer in \[2, 4096\]$"):
        check_members(bad, "--members")
