"""Figures of a friction sweep: slip and deviation against friction per scenario, the
regime past the onset (time and distance slipping, slip energy, cross-track error, speed lag)
against friction, and the heat map of slip over friction x speed scale with the measured and
predicted onsets. The friction axis is the swept one: the floor's, or the patches' in a
patch-friction sweep."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ttwr_mj.core.trajectory import FAILURES, Status
from ttwr_mj.output.figures import pyplot
from ttwr_mj.studies.friction.cases import swept_value
from ttwr_mj.studies.friction.onset import ONSET_SLIP_FACTOR


def _axis_label(rows: Sequence[Mapping[str, Any]]) -> str:
    swept = rows[0]["swept"] if rows else "friction"
    return ("ground patches' friction coefficient" if swept == "patch_friction"
            else "ground friction coefficient")


#: Statuses of a run that stopped early, on a failure or at the singularity: its slip and
#: deviation describe the part before it stopped, not a whole run.
STOPPED = FAILURES | {Status.JACKKNIFED, Status.TIPPED}


def _by_speed(rows: Sequence[Mapping[str, Any]], scenario: str) -> dict[float, list]:
    out: dict[float, list] = {}
    for row in rows:
        if row["scenario"] == scenario:
            out.setdefault(row["speed_scale"], []).append(row)
    return out


def slip_figure(rows: Sequence[Mapping[str, Any]], found: Sequence[Mapping[str, Any]],
                scenario: str) -> Any:
    """Largest lateral slip and path deviation against friction (log axes) for one scenario,
    one colour per speed scale; the measured onset (solid) and the Coulomb prediction
    (dashed) marked. Cases that stopped early (:data:`STOPPED`) have slip and deviation not
    comparable with the others' (a run that failed within milliseconds has almost none):
    they are left out of the curves and drawn as crosses along the top of each panel, one
    row per speed scale."""
    from matplotlib.transforms import blended_transform_factory

    fig, (ax_slip, ax_dev) = pyplot().subplots(2, 1, figsize=(7, 7), sharex=True)
    top = [blended_transform_factory(ax.transData, ax.transAxes) for ax in (ax_slip, ax_dev)]
    for i, (kappa, group) in enumerate(sorted(_by_speed(rows, scenario).items())):
        color = f"C{i}"
        f = np.array([swept_value(r) for r in group])
        ok = np.array([r["status"] not in STOPPED for r in group])
        slip = np.array([r["max_lateral_slip_mps"] for r in group])
        dev = np.array([max(r["tractor_deviation_max_m"], r["trailer_deviation_max_m"])
                        for r in group])
        ax_slip.plot(f[ok], slip[ok], "-o", color=color, lw=1, ms=4, label=f"speed x{kappa:g}")
        floor = group[0]["floor_mps"]
        if math.isfinite(floor):
            ax_slip.axhline(ONSET_SLIP_FACTOR * floor, color=color, lw=0.6, ls=":")
        ax_dev.plot(f[ok], dev[ok], "-o", color=color, lw=1, ms=4)
        for ax, where in zip((ax_slip, ax_dev), top, strict=True):
            ax.plot(f[~ok], np.full((~ok).sum(), 0.97 - 0.04 * i), "x", color=color, ms=7,
                    transform=where, clip_on=False)
        for on in found:
            if on["scenario"] == scenario and on["speed_scale"] == kappa:
                for ax in (ax_slip, ax_dev):
                    if on["measured"] is not None:
                        ax.axvline(on["measured"], color=color, lw=1.4)
                    ax.axvline(on["predicted"], color=color, lw=1.2, ls="--")
    ax_slip.set_xscale("log")
    for ax in (ax_slip, ax_dev):
        if any(np.any(np.asarray(line.get_ydata(), dtype=float) > 0.0) for line in ax.lines
               if line.get_transform() == ax.transData):
            ax.set_yscale("log")
        else:  # every case stopped early: nothing to draw on a log scale
            ax.text(0.5, 0.5, "no case ran its course", transform=ax.transAxes,
                    ha="center", va="center", color="0.4")
    ax_slip.set_ylabel("largest lateral wheel slip [m/s]")
    ax_dev.set_ylabel("largest deviation from the twin [m]\n(max of tractor, trailer)")
    ax_dev.set_xlabel(_axis_label(rows))
    for ax in (ax_slip, ax_dev):
        ax.grid(alpha=0.3, which="both")
    ax_slip.legend(fontsize=8, loc="best")
    ax_slip.set_title(f"{scenario}: solid = measured onset, dashed = Coulomb estimate, "
                      f"dotted = {ONSET_SLIP_FACTOR:g} x floor;\nx along the top = stopped "
                      "early (failed or jackknifed: its slip is not comparable, so not drawn)",
                      fontsize=9)
    return fig


#: The panels of :func:`regime_figure`: (case metric, axis label, log scale).
REGIME_PANELS = (
    ("slip_time_s", "time slipping [s]", False),
    ("slip_distance_m", "slip distance [m]\n(4 wheels)", True),
    ("slip_energy_j", "slip energy [J]\n(friction power)", True),
    ("tractor_off_path_max_m", "tractor off the path,\nlargest [m]", True),
    ("tractor_deviation_max_m", "tractor deviation\nfrom the twin [m]", True),
    ("speed_lag_max_mps", "speed lag, largest\nv~ - v [m/s]", False),
)


def regime_figure(rows: Sequence[Mapping[str, Any]], found: Sequence[Mapping[str, Any]],
                  scenario: str) -> Any:
    """The regime past the onset against friction for one scenario (:data:`REGIME_PANELS`),
    one colour per speed scale; the measured onset (solid) and the Coulomb prediction
    (dashed); markers by status (o ok, s slipped, ^ lost, v stalled or incomplete, x a
    failure)."""
    marks = {"ok": "o", "slipped": "s", "lost": "^", "stalled": "v", "incomplete": "v"}
    fig, axes = pyplot().subplots(len(REGIME_PANELS), 1, figsize=(7, 2.0 * len(REGIME_PANELS)),
                                  sharex=True)
    for i, (kappa, group) in enumerate(sorted(_by_speed(rows, scenario).items())):
        color = f"C{i}"
        f = np.array([swept_value(r) for r in group])
        for ax, (key, _, log) in zip(axes, REGIME_PANELS, strict=True):
            y = np.array([r[key] for r in group], dtype=float)
            if log:
                y = np.maximum(y, 1e-6)
            ax.plot(f, y, "-", color=color, lw=1, label=f"speed x{kappa:g}")
            for fx, yy, r in zip(f, y, group, strict=True):
                ax.plot(fx, yy, marks.get(r["status"], "x"), color=color, ms=4, mfc="none")
        for on in found:
            if on["scenario"] == scenario and on["speed_scale"] == kappa:
                for ax in axes:
                    if on["measured"] is not None:
                        ax.axvline(on["measured"], color=color, lw=1.4)
                    if math.isfinite(on["predicted"]):
                        ax.axvline(on["predicted"], color=color, lw=1.2, ls="--")
    for ax, (_, label, log) in zip(axes, REGIME_PANELS, strict=True):
        ax.set_xscale("log")
        if log:
            ax.set_yscale("log")
        ax.set_ylabel(label, fontsize=8)
        ax.grid(alpha=0.3, which="both")
    axes[0].legend(fontsize=7, loc="best")
    axes[0].set_title(f"{scenario}: past the onset (solid: measured onset, dashed: Coulomb; "
                      "o ok, s slipped, ^ lost, v stalled/incomplete, x failed)", fontsize=8)
    axes[-1].set_xlabel(_axis_label(rows))
    return fig


def heatmap_figure(rows: Sequence[Mapping[str, Any]], found: Sequence[Mapping[str, Any]],
                   scenarios: Sequence[str]) -> Any:
    """Per scenario, log10(largest lateral slip / floor) over the grid's friction x speed
    scale (cases that stopped early, :data:`STOPPED`, crossed, at the top of the scale: they
    stopped before their slip grew; a case past the onset marked with its ensemble's verdict,
    :data:`VERDICT_MARKS`);
    the measured boundary (white, solid, squares) and the Coulomb prediction (red, dashed,
    triangles)."""
    fig, axes = pyplot().subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 3.8),
                                  squeeze=False, sharey=True)
    image = None
    grid = [r for r in rows if r.get("stage", "grid") == "grid"]
    for ax, scenario in zip(axes[0], scenarios, strict=True):
        groups = sorted(_by_speed(grid, scenario).items())
        kappas = np.array([k for k, _ in groups])
        frictions = np.array([swept_value(r) for r in groups[0][1]])
        ratio = np.full((len(kappas), len(frictions)), np.nan)
        for i, (_, group) in enumerate(groups):
            for j, row in enumerate(group[:len(frictions)]):
                if row.get("ensemble_runs", 1) > 1:  # the ensemble's verdict, as a letter
                    ax.text(swept_value(row), kappas[i], VERDICT_MARKS.get(row["verdict"], "?"),
                            ha="center", va="center", fontsize=6, color="w")
                if row["status"] in STOPPED:  # stopped early: drawn as broken (a case
                    ratio[i, j] = _HEAT_MAX     # that failed at once has no floor to divide by)
                    ax.plot(swept_value(row), kappas[i], "kx", ms=5)
                    continue
                floor = row["floor_mps"]
                base = floor if math.isfinite(floor) else row["floor_predicted_mps"]
                ratio[i, j] = math.log10(max(row["max_lateral_slip_mps"], 1e-12) / base)
        image = ax.pcolormesh(_edges(frictions, log=True), _edges(kappas, log=False), ratio,
                              cmap="viridis", vmin=-0.5, vmax=_HEAT_MAX, shading="flat")
        mine = sorted((on for on in found if on["scenario"] == scenario),
                      key=lambda on: on["speed_scale"])
        ax.plot([on["predicted"] for on in mine], [on["speed_scale"] for on in mine], "--^",
                color=PREDICTED_COLOR, mec="k", mew=0.5, ms=6, lw=1.4,
                label="Coulomb estimate")
        meas = [on for on in mine if on["measured"] is not None]
        ax.plot([on["measured"] for on in meas], [on["speed_scale"] for on in meas], "-s",
                color="w", mec="k", mew=0.5, ms=5, lw=1.6, label="measured onset")
        ax.set_xscale("log")
        ax.set_xlim(_edges(frictions, log=True)[[0, -1]])
        ax.set_title(scenario)
        ax.set_xlabel(_axis_label(rows))
    axes[0, 0].set_ylabel("speed scale")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    if image is not None:
        fig.colorbar(image, ax=axes[0].tolist(),
                     label="log10(largest lateral slip / floor)\n(x: stopped early, drawn at "
                           "the top; letters: ensemble verdicts)")
    return fig


#: The letter a heat-map cell past the onset shows for its ensemble's verdict.
VERDICT_MARKS = {"lost": "L", "slipped": "S", "ok": "O", "incomplete": "I", "stalled": "St",
                 "tipped": "T", "diverged": "D", "mixed": "M"}
_HEAT_MAX = 3.0  # top of the heat map's colour scale [log10 of slip / floor]
PREDICTED_COLOR = "#ff5a36"  # the Coulomb estimate on the heat map (the onset is white)


def _edges(centres: np.ndarray, *, log: bool) -> np.ndarray:
    """Cell edges around sorted centres (geometric midpoints if ``log``)."""
    c = np.log(centres) if log else np.asarray(centres, dtype=float)
    if len(c) == 1:
        edges = np.array([c[0] - 0.5, c[0] + 0.5])
    else:
        mid = 0.5 * (c[1:] + c[:-1])
        edges = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    return np.exp(edges) if log else edges
