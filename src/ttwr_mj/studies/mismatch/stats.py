"""A model-mismatch Monte Carlo, judged: the distribution of each metric with bootstrap
intervals, the failure probability with its Wilson interval, first-order and total Sobol'
indices with bootstrap intervals, and which parameter errors the controller tolerates.

Statistics
----------
Over the N Monte Carlo cases (the rows of A). A metric is described over the cases that
finished physically (:func:`~ttwr_mj.studies.mismatch.cases.finished`; a failed run has no
metrics): the mean and the 5, 50 and 95 % quantiles (numpy's linear interpolation), and a
95 % percentile-bootstrap interval of each, from ``RESAMPLES`` resamples of the N cases
(so that which cases finish varies too). The failure probability is the share of the N cases
that did not finish physically, with the Wilson score interval (:func:`scipy.stats.binomtest`),
and as a curve against the path tolerance (:data:`TOLERANCES`, 0.05 to 0.5 m) from the runs'
recorded peak offsets, with its Wilson band (:func:`failure_curve`; no run is made again).

Sensitivity
-----------
First-order indices S_i by the estimator of Saltelli et al. (2010),
S_i = mean(f_B (f_ABi - f_A)) / V, and total indices by Jansen's (1999),
S_Ti = mean((f_A - f_ABi)^2) / (2 V), with the outputs centred on the mean of f_A and f_B and
V their variance (those of :func:`scipy.stats.sobol_indices`). The outputs are the failure
indicator (1 for a run that did not finish physically) and every metric; for a metric the
rows where one of the three runs failed are left out (``rows`` counts the rest): its indices
describe the runs that finish. The intervals are 95 % percentile-bootstrap intervals over the
N rows of the design. The estimates are not clipped to [0, 1]: an index whose interval holds
0 is not distinguishable from no effect. An output that does not vary (a spread of 0, or no
failure) has no indices (None). An index is *unresolved* (``*_resolved`` false) when its
interval is wider than ``RESOLVED_WIDTH`` or its estimate lies outside ``RESOLVED_RANGE``
(an index is a share of a variance: an estimate that far outside [0, 1] shows an estimator
that has not converged at this N); an unresolved index ranks nothing and drives no verdict.
:func:`index_convergence` gives the indices at smaller base samples from the same runs (the
first n rows of the nested design).

Verdict
-------
A parameter *drives* an output when its total index of that output is resolved and the lower
end of its interval exceeds ``MATTERS``: its error explains a share of the output's spread.
It *breaks* the controller when it drives the failure indicator (its error decides whether
runs finish); it *degrades* the tracking when it drives a cross-track error whose spread
(q95 - q05) over the finished runs exceeds ``TRACKING_TOLERANCE``; otherwise the controller
*tolerates* its spread, unless its total index of an output that could change the verdict
(the failure indicator, or a cross-track error spread that wide) is unresolved: then the
verdict is *unresolved* (at this N the runs cannot tell). The outputs where its total index
is unresolved are listed (``unresolved``): no verdict rests on them. Which parameter *alone*
makes runs fail is said by the one-at-a-time runs (:func:`one_at_a_time`), not by the
indices.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.regime import CRITERIA
from ttwr_mj.studies.ensemble import proportion
from ttwr_mj.studies.mismatch.cases import (
    FINISHED,
    WIDEST_TOLERANCE,
    MonteCarlo,
    finished,
    status_at,
)

CONFIDENCE = 0.95
RESAMPLES = 2000
QUANTILES = {"q05": 0.05, "q50": 0.5, "q95": 0.95}
#: A total index (its interval's lower end) above this share of the variance matters.
MATTERS = 0.05
#: A spread (q95 - q05) of a cross-track error [m] below this is tolerated, whatever drives it.
TRACKING_TOLERANCE = 0.01
#: An output whose standard deviation is below this fraction of its magnitude is constant
#: (rounding in otherwise identical runs).
CONSTANT = 1e-9
#: The bootstrap's random stream, besides the seed (the sampler uses the seed alone).
_BOOTSTRAP_STREAM = 1
#: An index is resolved when its interval is at most this wide and its estimate in this range.
RESOLVED_WIDTH = 0.2
RESOLVED_RANGE = (-0.05, 1.05)
#: The path tolerances [m] of the failure curve: 0.05 m to the widest one (0.5 m) in steps
#: of 0.025 m.
TOLERANCES = tuple(round(float(t), 3) for t in np.arange(0.05, WIDEST_TOLERANCE + 1e-9, 0.025))
#: How many parameters the one-at-a-time runs spread, ranked by their indices.
OAT_COUNT = 3


def bootstrap_rows(seed: int, n: int, resamples: int = RESAMPLES) -> np.ndarray:
    """Resampled row indices (resamples, n), from the Monte Carlo's seed."""
    rng = np.random.default_rng([seed, _BOOTSTRAP_STREAM])
    return rng.integers(0, n, size=(resamples, n))


def _masked_mean(x: np.ndarray, ok: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean of x over the last axis where ``ok`` (NaN where none), and the counts."""
    count = ok.sum(axis=-1)
    total = np.where(ok, x, 0.0).sum(axis=-1)
    return np.divide(total, count, out=np.full(count.shape, np.nan), where=count > 0), count


def _quantiles(values: np.ndarray, qs: Sequence[float]) -> np.ndarray:
    """Quantiles (numpy's linear method) over the last axis of the finite values; NaN where
    there are none. Returns shape (len(qs), ...)."""
    ordered = np.sort(values, axis=-1)  # NaN last
    k = np.isfinite(ordered).sum(axis=-1)
    out = []
    for q in qs:
        pos = q * np.maximum(k - 1, 0)
        lo = np.floor(pos).astype(int)
        hi = np.minimum(lo + 1, np.maximum(k - 1, 0))
        a = np.take_along_axis(ordered, lo[..., None], axis=-1)[..., 0]
        b = np.take_along_axis(ordered, hi[..., None], axis=-1)[..., 0]
        out.append(np.where(k > 0, a + (pos - lo) * (b - a), np.nan))
    return np.array(out)


def _interval(samples: np.ndarray) -> list[float] | None:
    """The percentile interval of the defined bootstrap values."""
    samples = samples[np.isfinite(samples)]
    if not len(samples):
        return None
    tail = 50.0 * (1.0 - CONFIDENCE)
    lo, hi = np.percentile(samples, [tail, 100.0 - tail])
    return [float(lo), float(hi)]


def _float(x: Any) -> float | None:
    return float(x) if np.isfinite(x) else None


def metric_table(values: np.ndarray, rows: np.ndarray) -> dict[str, Any]:
    """``mean``, ``q05``, ``q50``, ``q95`` of the finite ``values`` (N,) (NaN: a failed run)
    and their bootstrap intervals ``*_ci`` over the resampled ``rows`` (R, N); ``n`` counts
    the finite values."""
    values = np.asarray(values, dtype=float)
    ok = np.isfinite(values)
    mean, _ = _masked_mean(values, ok)
    qs = _quantiles(values, list(QUANTILES.values()))
    boot = values[rows]
    boot_mean, _ = _masked_mean(boot, np.isfinite(boot))
    boot_qs = _quantiles(boot, list(QUANTILES.values()))
    out: dict[str, Any] = {"n": int(ok.sum()), "mean": _float(mean)}
    out.update({name: _float(q) for name, q in zip(QUANTILES, qs, strict=True)})
    out["mean_ci"] = _interval(boot_mean)
    out.update({f"{name}_ci": _interval(bq) for name, bq in zip(QUANTILES, boot_qs,
                                                                strict=True)})
    return out


def failure_probability(failed: int, cases: int) -> dict[str, Any]:
    """The share of failed cases with its Wilson score interval."""
    share = proportion(failed, cases, CONFIDENCE)
    return {"value": share["p"], "ci": share["ci"], "failed": failed, "cases": cases,
            "method": f"Wilson score interval, {CONFIDENCE:.0%}"}


def failure_curve(records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The failure probability of ``records`` at each path tolerance of :data:`TOLERANCES`
    (a run fails at a tolerance when its status there, :func:`~ttwr_mj.studies.mismatch.
    cases.status_at`, is not finished), with Wilson intervals: ``tolerance_m``, ``failed``,
    ``value``, ``ci`` (lists, one entry per tolerance)."""
    failed = [sum(not finished(status_at(tol, r["status"], r["metrics"].get("peak_offset_m"),
                                         r["metrics"].get("status_tolerant")))
                  for r in records) for tol in TOLERANCES]
    shares = [proportion(k, len(records), CONFIDENCE) for k in failed]
    return {"tolerance_m": list(TOLERANCES), "failed": failed, "cases": len(records),
            "value": [s["p"] for s in shares], "ci": [s["ci"] for s in shares],
            "default_tolerance_m": CRITERIA.path_tolerance}


def resolved(estimate: float | None, ci: Sequence[float] | None) -> bool | None:
    """Whether an index is resolved: its interval at most :data:`RESOLVED_WIDTH` wide and its
    estimate within :data:`RESOLVED_RANGE` (None: no index)."""
    if estimate is None or ci is None:
        return None
    low, high = RESOLVED_RANGE
    return bool(ci[1] - ci[0] <= RESOLVED_WIDTH and low <= estimate <= high)


def _sobol(fa: np.ndarray, fb: np.ndarray,
           fab: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """First-order and total indices (d, ...) and the rows used, from f_A, f_B (..., n) and
    f_AB (d, ..., n); NaN marks a failed run, and an output that does not vary."""
    both = np.concatenate([fa, fb], axis=-1)
    ok = np.isfinite(both)
    mean, _ = _masked_mean(both, ok)
    dev = both - mean[..., None]
    var, _ = _masked_mean(dev * dev, ok)
    size, _ = _masked_mean(np.abs(both), ok)
    var = np.where(var > (CONSTANT * size) ** 2, var, np.nan)
    a, b, ab = fa - mean[..., None], fb - mean[..., None], fab - mean[..., None]
    used = np.isfinite(a) & np.isfinite(b) & np.isfinite(ab)
    first, rows = _masked_mean(b * (ab - a), used)
    total, _ = _masked_mean(0.5 * (a - ab) ** 2, used)
    return first / var, total / var, rows  # NaN where var is (the output does not vary)


def sobol_indices(fa: np.ndarray, fb: np.ndarray, fab: np.ndarray,
                  rows: np.ndarray) -> list[dict[str, Any]]:
    """Per parameter: ``first_order``, ``total_order``, their bootstrap intervals
    (``*_ci``) over the resampled ``rows`` (R, n), and ``rows``, the design rows used.

    Parameters
    ----------
    fa, fb:
        The output on the rows of A and of B, shape (n,); NaN where undefined.
    fab:
        The output on the rows of each AB_i, shape (d, n).
    """
    fa, fb, fab = (np.asarray(x, dtype=float) for x in (fa, fb, fab))
    first, total, used = _sobol(fa, fb, fab)
    boot_first, boot_total, _ = _sobol(fa[rows], fb[rows], fab[:, rows])
    out = []
    for i in range(len(fab)):
        defined = np.isfinite(first[i])
        entry: dict[str, Any] = {}
        for key, value, boot in (("first_order", first[i], boot_first[i]),
                                 ("total_order", total[i], boot_total[i])):
            entry[key] = _float(value)
            entry[f"{key}_ci"] = _interval(boot) if defined else None
            entry[f"{key}_resolved"] = resolved(entry[key], entry[f"{key}_ci"])
        out.append({**entry, "rows": int(used[i])})
    return out


def _output(record: Mapping[str, Any], name: str) -> float:
    """The output ``name`` of a case: the failure indicator or a metric (NaN if none)."""
    if name == "failed":
        return 0.0 if finished(record["status"]) else 1.0
    value = record["metrics"].get(name)
    return np.nan if value is None else float(value)


def summarize(plan: MonteCarlo, records: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The ``summary.json`` object of a Monte Carlo from its case records (in the order of
    :meth:`MonteCarlo.configs`)."""
    by = {(r["config"]["design"], r["config"]["parameter"], r["config"]["row"]): r
          for r in records}
    n = plan.cases
    nominal = by[("nominal", None, 0)]
    a = [by[("A", None, j)] for j in range(n)]
    rows = bootstrap_rows(plan.seed, n)
    sens = sensitivity(plan, by, n) if plan.sensitivity else None
    statuses: dict[str, int] = {}
    for rec in a:
        statuses[rec["status"]] = statuses.get(rec["status"], 0) + 1
    metrics = {}
    for name in plan.metrics:
        table = metric_table(np.array([_output(r, name) for r in a]), rows)
        metrics[name] = {**table, "nominal": nominal["metrics"].get(name)}
    failed = sum(not finished(r["status"]) for r in a)
    summary: dict[str, Any] = {
        "scenario": plan.nominal.name, "source": plan.source, "engine": plan.engine,
        "seed": plan.seed, "spread_scale": plan.spread_scale, "t_end": plan.nominal.t_end,
        "cases": n, "runs": len(records),
        "parameters": {s.name: s.describe() for s in plan.spreads},
        "finished_statuses": sorted(str(s) for s in FINISHED),
        "statuses": dict(sorted(statuses.items())),
        "nominal": {"status": nominal["status"], "message": nominal["message"],
                    **nominal["metrics"]},
        "metrics": metrics,
        "failure_probability": failure_probability(failed, n),
        "failure_curve": failure_curve(a),
        "one_at_a_time": one_at_a_time(plan, by),
        "sensitivity": sens,
        "index_convergence": index_convergence(plan, records, plan.convergence)
        if plan.convergence else None,
        "confidence": CONFIDENCE, "bootstrap_resamples": RESAMPLES,
        "versions": dict(nominal["versions"]),
    }
    summary["verdicts"] = verdicts(summary)
    return summary


def sensitivity(plan: MonteCarlo, by: Mapping[tuple, Mapping[str, Any]],
                n: int) -> dict[str, Any]:
    """The Sobol' indices of the failure indicator and of every metric, by parameter, from
    the first ``n`` rows of the design (n <= N: the nested design of a smaller base sample),
    and ``unresolved``, how many of them are."""
    params = plan.parameters
    rows = bootstrap_rows(plan.seed, n)
    outputs = ("failed", *plan.metrics)
    indices: dict[str, dict[str, Any]] = {p: {} for p in params}
    for output in outputs:
        fa = [_output(by[("A", None, j)], output) for j in range(n)]
        fb = [_output(by[("B", None, j)], output) for j in range(n)]
        fab = [[_output(by[("AB", p, j)], output) for j in range(n)] for p in params]
        for p, entry in zip(params, sobol_indices(np.array(fa), np.array(fb), np.array(fab),
                                                  rows), strict=True):
            indices[p][output] = entry
    unresolved = sum(e[f"{k}_resolved"] is False for by_output in indices.values()
                     for e in by_output.values() for k in ("first_order", "total_order"))
    return {"method": "first-order (Saltelli 2010) and total (Jansen 1999) Sobol' indices "
                      f"from Saltelli's design of N (d + 2) = {n * (len(params) + 2)} runs; "
                      f"{CONFIDENCE:.0%} percentile-bootstrap intervals over the N rows",
            "rows": n, "outputs": list(outputs), "indices": indices,
            "resolved_width": RESOLVED_WIDTH, "resolved_range": list(RESOLVED_RANGE),
            "unresolved": unresolved,
            "reported": sum(e[k] is not None for by_output in indices.values()
                            for e in by_output.values() for k in ("first_order", "total_order"))}


def index_convergence(plan: MonteCarlo, records: Sequence[Mapping[str, Any]],
                      rungs: Sequence[int]) -> dict[str, Any]:
    """The Sobol' indices at each base sample n of ``rungs`` (each <= N), from the first n
    rows of the design the records hold (the design is nested: :mod:`~ttwr_mj.studies.
    mismatch.cases`), so the ladder costs its largest rung only: per rung ``n``, the
    ``unresolved`` and ``reported`` counts over every output, and ``indices`` (parameter ->
    output -> the entry of :func:`sobol_indices`); ``resolved_from``, the smallest rung from
    which every reported index of every larger rung is resolved (None: not within the
    ladder)."""
    by = {(r["config"]["design"], r["config"]["parameter"], r["config"]["row"]): r
          for r in records}
    out = []
    for n in sorted(rungs):
        sens = sensitivity(plan, by, n)
        out.append({"n": n, "unresolved": sens["unresolved"], "reported": sens["reported"],
                    "indices": sens["indices"]})
    since = None
    for rung in reversed(out):
        if rung["unresolved"]:
            break
        since = rung["n"]
    return {"rungs": [r["n"] for r in out], "resolved_from": since, "by_rung": out}


def one_at_a_time(plan: MonteCarlo,
                  by: Mapping[tuple, Mapping[str, Any]]) -> dict[str, Any] | None:
    """Per parameter of ``plan.oat``: its N runs with that parameter spread alone (the rest
    nominal), their ``failure_probability`` (Wilson) and ``failure_curve``, and the
    ``statuses``; None without such runs."""
    if not plan.oat:
        return None
    out = {}
    for name in plan.oat:
        recs = [by[("OAT", name, j)] for j in range(plan.cases)]
        statuses: dict[str, int] = {}
        for rec in recs:
            statuses[rec["status"]] = statuses.get(rec["status"], 0) + 1
        out[name] = {"failure_probability": failure_probability(
                         sum(not finished(r["status"]) for r in recs), plan.cases),
                     "failure_curve": failure_curve(recs),
                     "statuses": dict(sorted(statuses.items()))}
    return out


def rank_for_oat(summary: Mapping[str, Any], count: int = OAT_COUNT) -> list[str]:
    """The parameters the one-at-a-time runs spread: those whose total index of the failure
    indicator (of the first metric, where no run fails) is resolved with its interval above
    ``MATTERS``, largest first, then the largest other estimates, ``count`` in all (more when
    more are resolved above ``MATTERS``, or tie with the last: the estimates of a failure
    indicator are ratios of counts, and tie), none whose estimate is 0 (no effect seen).
    Empty without a sensitivity analysis."""
    sens = summary["sensitivity"]
    if sens is None:
        return []
    indices = sens["indices"]
    output = next((o for o in sens["outputs"]
                   if any(e[o]["total_order"] is not None for e in indices.values())), None)
    if output is None:
        return []
    entries = {p: e[output] for p, e in indices.items()
               if e[output]["total_order"] is not None and e[output]["total_order"] > 0.0}
    if not entries:
        return []
    ranked = sorted(entries, key=lambda p: -entries[p]["total_order"])
    above = [p for p in ranked if entries[p]["total_order_resolved"]
             and entries[p]["total_order_ci"][0] > MATTERS]
    chosen = above + [p for p in ranked if p not in above][:max(0, count - len(above))]
    last = entries[chosen[-1]]["total_order"]
    return chosen + [p for p in ranked if p not in chosen
                     and math.isclose(entries[p]["total_order"], last, rel_tol=1e-9)]


def verdicts(summary: Mapping[str, Any]) -> dict[str, dict[str, Any]] | None:
    """Per parameter its ``verdict`` (``breaks``, ``degrades``, ``tolerated`` or
    ``unresolved``), the outputs it ``drives`` and those where its total index is
    ``unresolved`` (module notes); None without a sensitivity analysis."""
    sens = summary["sensitivity"]
    if sens is None:
        return None

    def matters(entry: Mapping[str, Any]) -> bool:
        ci = entry["total_order_ci"]
        return bool(entry["total_order_resolved"]) and ci[0] > MATTERS

    def wide(metric: str) -> bool:
        table = summary["metrics"][metric]
        return "cross_track" in metric and table["q95"] is not None \
            and table["q95"] - table["q05"] > TRACKING_TOLERANCE

    out = {}
    for param, by_output in sens["indices"].items():
        drives = [o for o, e in by_output.items() if matters(e)]
        unresolved = [o for o, e in by_output.items() if e["total_order_resolved"] is False]
        if "failed" in drives:
            verdict = "breaks"
        elif any(wide(o) for o in drives if o != "failed"):
            verdict = "degrades"
        elif any(o == "failed" or wide(o) for o in unresolved):  # it might break or degrade
            verdict = "unresolved"
        else:
            verdict = "tolerated"
        out[param] = {"verdict": verdict, "drives": drives, "unresolved": unresolved}
    return out


def csv_columns(plan: MonteCarlo) -> list[str]:
    """The columns of ``cases.csv``: the run's place in the design, its status, the sampled
    values, where it ended and its metrics."""
    return ["design", "parameter", "row", "status", "finished", *plan.parameters,
            "t_end_s", "s_end_m", "peak_offset_m", "status_tolerant", *plan.metrics,
            "message", "key"]


def case_rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per run (the nominal one, then the design in order), flattened."""
    rows = []
    for rec in records:
        cfg = rec["config"]
        rows.append({"design": cfg["design"], "parameter": cfg["parameter"] or "",
                     "row": cfg["row"], "status": rec["status"],
                     "finished": finished(rec["status"]), **cfg["values"], **rec["metrics"],
                     "message": rec["message"], "key": rec["key"]})
    return rows


def reference_rows(plan: MonteCarlo, reference: Sequence[Mapping[str, str]]
                   ) -> dict[int, Mapping[str, str]]:
    """The rows of another Monte Carlo's ``cases.csv`` (``reference``) that hold the runs of
    design A of ``plan``, by row number.

    Raises
    ------
    ParameterError
        ``reference`` holds none of the runs of A, or one of them with other sampled values
        (another seed, spreads or scenario: not the same cases).
    """
    theirs = {(r.get("design"), r.get("parameter") or "", r.get("row")): r for r in reference}
    out = {}
    for cfg in plan.configs():
        other = theirs.get(("A", "", str(cfg["row"]))) if cfg["design"] == "A" else None
        if other is None:
            continue
        for name in plan.parameters:
            mine, text = cfg["values"][name], other.get(name)
            if text is None or float(text) != float(mine):
                raise ParameterError(
                    f"--reference: run A {cfg['row']} has {name} = {text} there and {mine} "
                    "here: not the same cases (the same seed, spreads and scenario, on other "
                    "settings)")
        out[cfg["row"]] = other
    if not out:
        raise ParameterError("--reference holds none of this Monte Carlo's runs of design A")
    return out


def reference_agreement(plan: MonteCarlo, records: Sequence[Mapping[str, Any]],
                        reference: Sequence[Mapping[str, str]]) -> dict[str, Any]:
    """How the runs of design A agree with the same runs of another Monte Carlo of the same
    cases on other settings (``reference``: the rows of its ``cases.csv``,
    :func:`reference_rows`; a ladder check, such as the same cases at half the time step):
    the runs both hold, the statuses that agree and whether each run finished (with Wilson
    intervals), the runs that failed on one side only, both failure probabilities on those
    runs, and the median and largest relative difference of the runs' peak offsets."""
    theirs = reference_rows(plan, reference)
    pairs = [(rec, theirs[rec["config"]["row"]]) for rec in records
             if rec["config"]["design"] == "A" and rec["config"]["row"] in theirs]
    n = len(pairs)
    same_status = sum(rec["status"] == other["status"] for rec, other in pairs)
    here = [not finished(rec["status"]) for rec, _ in pairs]
    there = [other["finished"] != "True" for _, other in pairs]
    same_failed = sum(a == b for a, b in zip(here, there, strict=True))
    rel = []
    for rec, other in pairs:
        a, b = rec["metrics"].get("peak_offset_m"), other.get("peak_offset_m")
        if a is not None and b not in (None, ""):
            rel.append(abs(a - float(b)) / max(abs(a), abs(float(b)), 1e-12))
    agree = proportion(same_status, n, CONFIDENCE)
    agree_failed = proportion(same_failed, n, CONFIDENCE)
    return {
        "runs": n, "status_agree": same_status, "status_agree_share": agree["p"],
        "status_agree_ci": agree["ci"], "failed_agree": same_failed,
        "failed_agree_share": agree_failed["p"], "failed_agree_ci": agree_failed["ci"],
        "failed_here_only": sum(a and not b for a, b in zip(here, there, strict=True)),
        "failed_there_only": sum(b and not a for a, b in zip(here, there, strict=True)),
        "failure_probability": failure_probability(sum(here), n),
        "failure_probability_reference": failure_probability(sum(there), n),
        "peak_offset_rel_diff_median": float(np.median(rel)) if rel else None,
        "peak_offset_rel_diff_max": float(np.max(rel)) if rel else None,
        "method": f"the runs of design A both Monte Carlos hold, matched by row; Wilson score "
                  f"intervals, {CONFIDENCE:.0%}",
    }
