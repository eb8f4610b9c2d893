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
that did not finish physically, with the Wilson score interval (:func:`scipy.stats.binomtest`).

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
failure) has no indices (None).

Verdict
-------
A parameter *drives* an output when the lower end of the interval of its total index of that
output exceeds ``MATTERS``: its error explains a share of the output's spread. It *breaks*
the controller when it drives the failure indicator (its error decides whether runs finish);
it *degrades* the tracking when it drives a cross-track error whose spread (q95 - q05) over
the finished runs exceeds ``TRACKING_TOLERANCE``; otherwise the controller *tolerates* its
spread.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ttwr_mj.studies.ensemble import proportion
from ttwr_mj.studies.mismatch.cases import FINISHED, MonteCarlo, finished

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
        out.append({
            "first_order": _float(first[i]),
            "first_order_ci": _interval(boot_first[i]) if defined else None,
            "total_order": _float(total[i]),
            "total_order_ci": _interval(boot_total[i]) if defined else None,
            "rows": int(used[i]),
        })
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
        "sensitivity": sensitivity(plan, by, rows) if plan.sensitivity else None,
        "confidence": CONFIDENCE, "bootstrap_resamples": RESAMPLES,
        "versions": dict(nominal["versions"]),
    }
    summary["verdicts"] = verdicts(summary)
    return summary


def sensitivity(plan: MonteCarlo, by: Mapping[tuple, Mapping[str, Any]],
                rows: np.ndarray) -> dict[str, Any]:
    """The Sobol' indices of the failure indicator and of every metric, by parameter."""
    n, params = plan.cases, plan.parameters
    outputs = ("failed", *plan.metrics)
    indices: dict[str, dict[str, Any]] = {p: {} for p in params}
    for output in outputs:
        fa = [_output(by[("A", None, j)], output) for j in range(n)]
        fb = [_output(by[("B", None, j)], output) for j in range(n)]
        fab = [[_output(by[("AB", p, j)], output) for j in range(n)] for p in params]
        for p, entry in zip(params, sobol_indices(np.array(fa), np.array(fb), np.array(fab),
                                                  rows), strict=True):
            indices[p][output] = entry
    return {"method": "first-order (Saltelli 2010) and total (Jansen 1999) Sobol' indices "
                      f"from Saltelli's design of N (d + 2) = {n * (len(params) + 2)} runs; "
                      f"{CONFIDENCE:.0%} percentile-bootstrap intervals over the N rows",
            "rows": n, "outputs": list(outputs), "indices": indices}


def verdicts(summary: Mapping[str, Any]) -> dict[str, dict[str, Any]] | None:
    """Per parameter its ``verdict`` (``breaks``, ``degrades`` or ``tolerated``) and the
    outputs it ``drives`` (module notes); None without a sensitivity analysis."""
    sens = summary["sensitivity"]
    if sens is None:
        return None

    def matters(entry: Mapping[str, Any]) -> bool:
        ci = entry["total_order_ci"]
        return ci is not None and ci[0] > MATTERS

    def wide(metric: str) -> bool:
        table = summary["metrics"][metric]
        return "cross_track" in metric and table["q95"] is not None \
            and table["q95"] - table["q05"] > TRACKING_TOLERANCE

    out = {}
    for param, by_output in sens["indices"].items():
        drives = [o for o, e in by_output.items() if matters(e)]
        verdict = "breaks" if "failed" in drives else \
            "degrades" if any(wide(o) for o in drives if o != "failed") else "tolerated"
        out[param] = {"verdict": verdict, "drives": drives}
    return out


def csv_columns(plan: MonteCarlo) -> list[str]:
    """The columns of ``cases.csv``: the run's place in the design, its status, the sampled
    values, where it ended and its metrics."""
    return ["design", "parameter", "row", "status", "finished", *plan.parameters,
            "t_end_s", "s_end_m", *plan.metrics, "message", "key"]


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
