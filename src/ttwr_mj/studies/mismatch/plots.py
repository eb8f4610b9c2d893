"""Figures of a model-mismatch Monte Carlo: a histogram of each metric with the nominal run
marked, and a tornado chart of the Sobol' indices."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ttwr_mj.output.figures import plt

#: The outputs the tornado chart shows, where the summary has them.
TORNADO_OUTPUTS = ("failed", "tractor_cross_track_max_m", "trailer_cross_track_rms_m",
                   "max_lateral_slip_mps")


def histogram_figure(rows: Sequence[Mapping[str, Any]], summary: Mapping[str, Any]) -> Any:
    """One panel per metric: the Monte Carlo cases that finished (the rows of A), the
    nominal run (red line) and the 5, 50 and 95 % quantiles (dashed)."""
    names = list(summary["metrics"])
    cols = 2 if len(names) <= 6 else 3
    nrows = math.ceil(len(names) / cols)
    fig, axes = plt.subplots(nrows, cols, figsize=(4.2 * cols, 2.8 * nrows), squeeze=False)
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


def tornado_figure(summary: Mapping[str, Any]) -> Any:
    """Per output (the failure indicator and the headline metrics), the parameters sorted by
    their total index: total (light bar) and first-order index (dark bar) with their
    bootstrap intervals."""
    sens = summary["sensitivity"]
    outputs = [o for o in TORNADO_OUTPUTS if o in sens["outputs"]]
    params = list(sens["indices"])
    fig, axes = plt.subplots(1, len(outputs), figsize=(3.6 * len(outputs), 0.32 * len(params)
                                                        + 1.6), squeeze=False, sharey=False)
    for ax, output in zip(axes[0], outputs, strict=True):
        entries = [sens["indices"][p][output] for p in params]

        def number(x: float | None) -> float:
            return np.nan if x is None else x

        total = np.array([number(e["total_order"]) for e in entries])
        if np.isnan(total).all():
            ax.text(0.5, 0.5, "does not vary", ha="center", va="center",
                    transform=ax.transAxes)
            ax.set_yticks([])
        else:
            order = np.argsort(np.nan_to_num(total, nan=-np.inf))
            y = np.arange(len(order))
            for key, color, height in (("total_order", "C0", 0.8), ("first_order", "C1", 0.4)):
                value = np.array([number(entries[i][key]) for i in order])
                ci = np.array([entries[i][f"{key}_ci"] or [np.nan, np.nan] for i in order],
                              dtype=float).T
                ax.barh(y, value, height=height, color=color, alpha=0.6 if key ==
                        "total_order" else 0.9, label=key.replace("_", " "))
                ax.errorbar(value, y, xerr=np.abs(ci - value), fmt="none", ecolor="0.2",
                            lw=0.8, capsize=2)
            ax.set_yticks(y, [params[i] for i in order], fontsize=7)
            ax.axvline(0.0, color="0.5", lw=0.6)
        ax.set_title(output, fontsize=8)
        ax.set_xlabel("Sobol' index", fontsize=8)
        ax.tick_params(axis="x", labelsize=7)
    drawn = [ax for ax in axes[0] if ax.get_legend_handles_labels()[0]]
    if drawn:
        drawn[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(f"{summary['scenario']} on {summary['engine']}: share of each output's "
                 f"variance, {summary['cases']} rows", fontsize=10)
    fig.tight_layout()
    return fig
