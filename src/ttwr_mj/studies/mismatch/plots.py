"""Figures of a model-mismatch Monte Carlo: a histogram of each metric with the nominal run
marked, a tornado chart of the Sobol' indices (the unresolved ones apart, unranked), the
failure probability against the path tolerance with Wilson bands (all parameters spread, and
each one-at-a-time parameter alone), and the indices against the base sample size."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ttwr_mj.output.figures import pyplot

#: The outputs the tornado chart shows, where the summary has them.
TORNADO_OUTPUTS = ("failed", "tractor_cross_track_max_m", "trailer_cross_track_rms_m",
                   "max_lateral_slip_mps")


def histogram_figure(rows: Sequence[Mapping[str, Any]], summary: Mapping[str, Any]) -> Any:
    """One panel per metric: the Monte Carlo cases that finished (the rows of A), the
    nominal run (red line) and the 5, 50 and 95 % quantiles (dashed)."""
    names = list(summary["metrics"])
    cols = 2 if len(names) <= 6 else 3
    nrows = math.ceil(len(names) / cols)
    fig, axes = pyplot().subplots(nrows, cols, figsize=(4.2 * cols, 2.8 * nrows), squeeze=False)
    cases = [r for r in rows if r["design"] == "A"]
    for ax, name in zip(axes.ravel(), names, strict=False):
        table = summary["metrics"][name]
        values = np.array([r[name] for r in cases if r.get(name) is not None], dtype=float)
        if len(values):
            ax.hist(values, bins=max(5, min(40, len(values) // 4)), color="C0", alpha=0.7)
        for key in ("q05", "q50", "q95"):
            if table[key] is not None:
                ax.axvline(table[key], color="0.3", ls="--", lw=0.8)
        if table["nominal"] is not None:
            ax.axvline(table["nominal"], color="C3", lw=1.6, label="nominal")
            ax.legend(fontsize=7)
        ax.set_xlabel(name, fontsize=8)
        ax.set_title(f"{table['n']} of {summary['cases']} finished", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in axes.ravel()[len(names):]:
        ax.set_visible(False)
    fig.suptitle(f"{summary['scenario']} on {summary['engine']}: {summary['cases']} cases "
                 f"(dashed: 5, 50, 95 % quantiles)", fontsize=10)
    fig.tight_layout()
    return fig


def _number(x: float | None) -> float:
    return np.nan if x is None else x


def tornado_figure(summary: Mapping[str, Any]) -> Any:
    """Per output (the failure indicator and the headline metrics), the parameters whose
    total index is resolved sorted by it: total (light bar) and first-order index (dark
    bar) with their bootstrap intervals; below them, grey, hatched and in the parameters'
    order (not a ranking), those whose total index is unresolved
    (:func:`~ttwr_mj.studies.mismatch.stats.resolved`), and an unresolved first-order index
    hatched too."""
    sens = summary["sensitivity"]
    outputs = [o for o in TORNADO_OUTPUTS if o in sens["outputs"]]
    params = list(sens["indices"])
    fig, axes = pyplot().subplots(1, len(outputs), figsize=(3.6 * len(outputs), 0.32 * len(params)
                                                        + 1.6), squeeze=False, sharey=False)
    for ax, output in zip(axes[0], outputs, strict=True):
        entries = [sens["indices"][p][output] for p in params]
        total = np.array([_number(e["total_order"]) for e in entries])
        if np.isnan(total).all():
            ax.text(0.5, 0.5, "does not vary", ha="center", va="center",
                    transform=ax.transAxes)
            ax.set_yticks([])
        else:
            apart = [i for i, e in enumerate(entries) if not e["total_order_resolved"]]
            ranked = sorted((i for i in range(len(entries)) if i not in apart),
                            key=lambda i: total[i])
            order = apart[::-1] + ranked  # barh draws upwards: the unresolved at the bottom
            y = np.arange(len(order))
            for key, color, height in (("total_order", "C0", 0.8), ("first_order", "C1", 0.4)):
                value = np.array([_number(entries[i][key]) for i in order])
                ci = np.array([entries[i][f"{key}_ci"] or [np.nan, np.nan] for i in order],
                              dtype=float).T
                loose = np.array([entries[i][f"{key}_resolved"] is False for i in order])
                for mask, style in ((~loose, {"color": color}),
                                    (loose, {"color": "0.75", "hatch": "///",
                                             "edgecolor": color})):
                    ax.barh(y[mask], value[mask], height=height, alpha=0.6 if key ==
                            "total_order" else 0.9, **style,
                            label=key.replace("_", " ") if style.get("hatch") is None
                            else None)
                ax.errorbar(value, y, xerr=np.abs(ci - value), fmt="none", ecolor="0.2",
                            lw=0.8, capsize=2)
            labels = [params[i] + (" (unresolved)" if i in apart else "") for i in order]
            ax.set_yticks(y, labels, fontsize=7)
            if apart:
                ax.axhline(len(apart) - 0.5, color="0.3", lw=0.8, ls=":")
            ax.axvline(0.0, color="0.5", lw=0.6)
        ax.set_title(output, fontsize=8)
        ax.set_xlabel("Sobol' index", fontsize=8)
        ax.tick_params(axis="x", labelsize=7)
    drawn = [ax for ax in axes[0] if ax.get_legend_handles_labels()[0]]
    if drawn:
        drawn[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(f"{summary['scenario']} on {summary['engine']}: share of each output's "
                 f"variance, {summary['cases']} rows (hatched, below the dotted line: "
                 "unresolved, not ranked)", fontsize=10)
    fig.tight_layout()
    return fig


def failure_figure(summary: Mapping[str, Any]) -> Any:
    """The failure probability against the path tolerance with its Wilson band: every
    parameter spread (black) and, where the summary has them, each one-at-a-time parameter
    alone; the default tolerance dotted."""
    fig, ax = pyplot().subplots(figsize=(6.4, 4.0))
    curves = [("all spread", summary["failure_curve"], "k")]
    curves += [(f"{name} alone", entry["failure_curve"], f"C{k}")
               for k, (name, entry) in enumerate((summary["one_at_a_time"] or {}).items())]
    for label, curve, color in curves:
        tol = np.array(curve["tolerance_m"])
        ci = np.array(curve["ci"], dtype=float)
        ax.fill_between(tol, ci[:, 0], ci[:, 1], color=color, alpha=0.15, lw=0)
        ax.plot(tol, curve["value"], color=color, lw=1.5, marker="o", ms=2.5,
                label=f"{label} ({curve['cases']} runs)")
    ax.axvline(summary["failure_curve"]["default_tolerance_m"], color="0.4", ls=":", lw=1.0,
               label="the statuses' tolerance")
    ax.set_xlabel("path tolerance: the tractor farther from the path counts as lost [m]")
    ax.set_ylabel("failure probability")
    ax.set_ylim(-0.02, 1.02)
    ax.legend(fontsize=7)
    ax.set_title(f"{summary['scenario']} on {summary['engine']}: failures with 95 % Wilson "
                 "bands", fontsize=10)
    fig.tight_layout()
    return fig


def convergence_figure(summary: Mapping[str, Any]) -> Any:
    """Per output of the tornado chart, each parameter's total index against the base sample
    size with its interval (hollow markers: unresolved), the resolved band shaded."""
    conv = summary["index_convergence"]
    rungs = conv["by_rung"]
    sens = summary["sensitivity"]
    outputs = [o for o in TORNADO_OUTPUTS if o in sens["outputs"]]
    params = list(sens["indices"])
    fig, axes = pyplot().subplots(1, len(outputs), figsize=(4.0 * len(outputs), 3.8),
                                  squeeze=False)
    n = np.array([r["n"] for r in rungs], dtype=float)
    for ax, output in zip(axes[0], outputs, strict=True):
        ax.axhspan(-0.05, 1.05, color="0.93", zorder=0)
        if all(r["indices"][p][output]["total_order"] is None for r in rungs for p in params):
            ax.text(0.5, 0.5, "does not vary", ha="center", va="center",
                    transform=ax.transAxes)
        for k, param in enumerate(params):
            entries = [r["indices"][param][output] for r in rungs]
            value = np.array([_number(e["total_order"]) for e in entries])
            if np.isnan(value).all():
                continue
            ci = np.array([e["total_order_ci"] or [np.nan, np.nan] for e in entries],
                          dtype=float).T
            shift = n * 2.0 ** (0.04 * (k - len(params) / 2))  # apart, on a log axis
            color = f"C{k % 10}"
            ax.errorbar(shift, value, yerr=np.abs(ci - value), color=color, lw=0.8,
                        capsize=1.5, label=param)
            loose = np.array([e["total_order_resolved"] is False for e in entries])
            ax.plot(shift[~loose], value[~loose], "o", color=color, ms=3.5)
            ax.plot(shift[loose], value[loose], "o", mfc="white", color=color, ms=3.5)
        ax.set_xscale("log", base=2)
        ax.set_xticks(n, [f"{int(v)}" for v in n], fontsize=7)
        ax.set_xlabel("base sample N", fontsize=8)
        ax.set_ylabel("total index", fontsize=8)
        ax.set_title(output, fontsize=8)
        ax.tick_params(axis="y", labelsize=7)
    drawn = [ax for ax in axes[0] if ax.get_legend_handles_labels()[0]]
    if drawn:
        drawn[0].legend(fontsize=6, ncol=2)
    fig.suptitle(f"{summary['scenario']} on {summary['engine']}: total Sobol' indices against "
                 "N (one nested design; hollow: unresolved; grey: [-0.05, 1.05])", fontsize=10)
    fig.tight_layout()
    return fig
