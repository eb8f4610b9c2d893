"""Verdicts that survive chaos: a case past the onset of slip is an ensemble of runs from
slightly perturbed starts, and its answer is the probability of each status with its
interval and the distribution of each metric.

Members
-------
Member 0 of a case starts where the case says; member k >= 1 starts with P shifted by
(dx, dy), the heading by d_theta and the hitch angle by d_phi, each drawn from a normal
distribution of standard deviation :data:`PERTURBATION` (1 mm, 1 mrad, 1 mrad) times
``scale``, by a generator seeded from the case's identity and k (:func:`perturbation`): the
same case and member start the same way in any batch, slot, worker or sweep.

Statistics
----------
A status probability is the share of the K members that ended so, with its Wilson score
interval at :data:`CONFIDENCE` (:func:`proportion`). Two ensembles are compared status by
status with Fisher's exact test of two proportions, the p-values corrected for the number
of statuses compared by Holm's step-down method (:func:`compare`); they differ in a status
when its corrected p-value is below 1 - CONFIDENCE. :func:`members_for` gives the K at which
a difference of 0.3 in a status probability is detected with power 0.8 (the normal
approximation at the least favourable probabilities, 0.35 against 0.65): 43, the default
:data:`MEMBERS` rounded to 44 so that a 2-core batch splits evenly.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections import Counter
from collections.abc import Iterable, Mapping, Sequence
from statistics import NormalDist
from typing import Any

import numpy as np

from ttwr_mj.core.errors import ParameterError

CONFIDENCE = 0.95
#: Standard deviations of a member's start offsets: P's x and y [m], the heading and the
#: hitch angle [rad].
PERTURBATION = {"position_m": 1e-3, "heading_rad": 1e-3, "hitch_rad": 1e-3}
#: The quantiles a metric's distribution is described by.
QUANTILES = {"q05": 0.05, "q50": 0.5, "q95": 0.95}
#: Power and detectable difference the default ensemble size is chosen for.
POWER, DETECT = 0.8, 0.3
#: Most members an ensemble may have (a bound on what a command accepts).
MAX_MEMBERS = 4096


def members_for(difference: float = DETECT, power: float = POWER,
                confidence: float = CONFIDENCE) -> int:
    """Members per ensemble at which a two-sided test of two proportions at level
    1 - ``confidence`` detects ``difference`` with ``power``, at the least favourable pair
    (p1, p2) = (1/2 - difference/2, 1/2 + difference/2): the normal approximation
    n = (z_a sqrt(2 p q) + z_b sqrt(p1 q1 + p2 q2))^2 / difference^2, p = 1/2."""
    p1, p2 = 0.5 - difference / 2.0, 0.5 + difference / 2.0
    normal = NormalDist()  # not scipy.stats: this module must import light (docs/choices.md)
    z_a, z_b = normal.inv_cdf(1.0 - (1.0 - confidence) / 2.0), normal.inv_cdf(power)
    root = z_a * math.sqrt(0.5) + z_b * math.sqrt(p1 * (1 - p1) + p2 * (1 - p2))
    return math.ceil(root * root / (difference * difference))


#: The default ensemble size: :func:`members_for` (43), made even.
MEMBERS = members_for() + members_for() % 2


def check_members(value: Any, option: str = "members") -> int:
    """``value`` as an ensemble size: an integer in [2, MAX_MEMBERS]."""
    if isinstance(value, bool) or not isinstance(value, int) or not 2 <= value <= MAX_MEMBERS:
        raise ParameterError(f"{option} = {value!r} is out of range: must be an integer in "
                             f"[2, {MAX_MEMBERS}]")
    return value


def _seed(identity: Mapping[str, Any], member: int) -> list[int]:
    digest = hashlib.sha256(json.dumps(identity, sort_keys=True).encode()).digest()
    return [int.from_bytes(digest[:8], "little"), member]


def perturbation(identity: Mapping[str, Any], member: int, scale: float = 1.0
                 ) -> tuple[float, float, float, float]:
    """Start offsets (dx [m], dy [m], d_theta [rad], d_phi [rad]) of ``member`` of the case
    ``identity`` (JSON-ready): zeros for member 0, else normal draws of standard deviation
    :data:`PERTURBATION` x ``scale`` from a generator seeded by the identity and the member."""
    if member == 0:
        return (0.0, 0.0, 0.0, 0.0)
    draw = np.random.default_rng(_seed(identity, member)).standard_normal(4)
    sd = np.array([PERTURBATION["position_m"], PERTURBATION["position_m"],
                   PERTURBATION["heading_rad"], PERTURBATION["hitch_rad"]]) * scale
    return tuple(float(v) for v in draw * sd)


def proportion(count: int, runs: int, confidence: float = CONFIDENCE) -> dict[str, Any]:
    """``count`` of ``runs`` as a probability with its Wilson score interval."""
    from scipy.stats import binomtest

    ci = binomtest(count, runs).proportion_ci(confidence_level=confidence, method="wilson")
    return {"p": count / runs, "ci": [float(ci.low), float(ci.high)], "count": count,
            "runs": runs}


def status_probabilities(statuses: Iterable[str]) -> dict[str, dict[str, Any]]:
    """Each status that occurs among ``statuses`` with :func:`proportion`, most frequent
    first."""
    counts = Counter(str(s) for s in statuses)
    runs = sum(counts.values())
    return {s: proportion(n, runs) for s, n in counts.most_common()}


def distribution(values: Sequence[float]) -> dict[str, float | None]:
    """Quantiles (:data:`QUANTILES`), minimum and maximum of the finite ``values``, and how
    many there were (``n``); None entries when none is finite."""
    x = np.asarray([v for v in values if v is not None], dtype=float)
    x = x[np.isfinite(x)]
    if not len(x):
        return {"n": 0, **dict.fromkeys([*QUANTILES, "min", "max"])}
    return {"n": len(x), **{k: float(np.quantile(x, q)) for k, q in QUANTILES.items()},
            "min": float(x.min()), "max": float(x.max())}


def holm(pvalues: Sequence[float]) -> list[float]:
    """Holm's step-down adjusted p-values (each at most 1), in the order given."""
    m = len(pvalues)
    order = np.argsort(pvalues, kind="stable")
    adjusted = np.empty(m)
    running = 0.0
    for rank, i in enumerate(order):
        running = max(running, min(1.0, (m - rank) * pvalues[i]))
        adjusted[i] = running
    return adjusted.tolist()


def compare(a: Sequence[str], b: Sequence[str], confidence: float = CONFIDENCE
            ) -> dict[str, Any]:
    """Whether two ensembles' status distributions differ: per status seen in either,
    the two probabilities, Fisher's exact two-sided p-value and its Holm-adjusted value
    (over the statuses compared); ``differ`` when some adjusted p-value is below
    1 - ``confidence``."""
    ca, cb = Counter(map(str, a)), Counter(map(str, b))
    na, nb = sum(ca.values()), sum(cb.values())
    if not na or not nb:
        raise ParameterError("compare needs two non-empty ensembles")
    from scipy.stats import fisher_exact

    statuses = sorted(set(ca) | set(cb))
    raw = [float(fisher_exact([[ca[s], na - ca[s]], [cb[s], nb - cb[s]]])[1])
           for s in statuses]
    # one status of two is the other's complement: one test, not two
    tests = raw if len(statuses) > 2 else raw[:1]
    adjusted = holm(tests) if tests else []
    adjusted += adjusted[:1] * (len(statuses) - len(adjusted))
    per = {s: {"a": ca[s] / na, "b": cb[s] / nb, "p_value": p, "p_holm": q}
           for s, p, q in zip(statuses, raw, adjusted, strict=True)}
    return {"statuses": per, "differ": any(q < 1.0 - confidence for q in adjusted),
            "method": f"Fisher's exact test per status, Holm-corrected, {confidence:.0%}"}


#: Where a results file's ``convergence`` field points: the study that checks its numbers
#: against the solver ladder.
LADDER = "results/convergence/ (ttwr-mj convergence, docs/choices.md)"


def convergence_note(converged: Sequence[str], qualitative: Sequence[str]) -> dict[str, Any]:
    """A results file's machine-readable ``convergence`` field: which of its columns and
    verdicts hold over the solver ladder (``converged``) and which rest on runs past the
    onset that are single runs or not checked on it (``qualitative``)."""
    return {"converged": list(converged), "qualitative": list(qualitative), "ladder": LADDER}
