"""Figures of a friction sweep: slip and deviation against friction per scenario, and the
heat map of slip over friction x speed scale with the measured and predicted onsets."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ttwr_mj.core.trajectory import Status
from ttwr_mj.output.figures import plt
from ttwr_mj.studies.friction.onset import ONSET_SLIP_FACTOR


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
    (dashed) marked; crosses: cases that are not ok."""
    fig, (ax_slip, ax_dev) = plt.subplots(2, 1, figsize=(7, 7), sharex=True)
    for i, (kappa, group) in enumerate(sorted(_by_speed(rows, scenario).items())):
        color = f"C{i}"
        f = np.array([r["friction"] for r in group])
        ok = np.array([r["status"] == Status.OK for r in group])
        slip = np.array([r["max_lateral_slip_mps"] for r in group])
        dev = np.array([max(r["tractor_deviation_max_m"], r["trailer_deviation_max_m"])
                        for r in group])
        ax_slip.plot(f, slip, "-", color=color, lw=1, label=f"speed x{kappa:g}")
        ax_slip.plot(f[ok], slip[ok], "o", color=color, ms=4)
        ax_slip.plot(f[~ok], slip[~ok], "x", color=color, ms=7)
        floor = group[0]["floor_mps"]
        if math.isfinite(floor):
            ax_slip.axhline(ONSET_SLIP_FACTOR * floor, color=color, lw=0.6, ls=":")
        ax_dev.plot(f, dev, "-", color=color, lw=1)
        ax_dev.plot(f[ok], dev[ok], "o", color=color, ms=4)
        ax_dev.plot(f[~ok], dev[~ok], "x", color=color, ms=7)
        for on in found:
            if on["scenario"] == scenario and on["speed_scale"] == kappa:
                for ax in (ax_slip, ax_dev):
                    if on["measured"] is not None:
                        ax.axvline(on["measured"], color=color, lw=1.4)
                    ax.axvline(on["predicted"], color=color, lw=1.2, ls="--")
    ax_slip.set_xscale("log")
    ax_slip.set_yscale("log")
    ax_slip.set_ylabel("largest lateral wheel slip [m/s]")
    ax_dev.set_yscale("log")
    ax_dev.set_ylabel("largest deviation from the twin [m]\n(max of tractor, trailer)")
    ax_dev.set_xlabel("ground friction coefficient")
    for ax in (ax_slip, ax_dev):
        ax.grid(alpha=0.3, which="both")
    ax_slip.legend(fontsize=8, loc="best")
    ax_slip.set_title(f"{scenario}: solid = measured onset, dashed = Coulomb estimate, "
                      f"dotted = {ONSET_SLIP_FACTOR:g} x floor, x = not ok", fontsize=9)
    return fig


def heatmap_figure(rows: Sequence[Mapping[str, Any]], found: Sequence[Mapping[str, Any]],
                   scenarios: Sequence[str]) -> Any:
    """Per scenario, log10(largest lateral slip / floor) over friction x speed scale (cases
    that are not ok, crossed, at the top of the scale: they stopped before their slip grew);
    the measured boundary (white, solid) and the Coulomb prediction (white, dashed)."""
    fig, axes = plt.subplots(1, len(scenarios), figsize=(4.2 * len(scenarios), 3.8),
                             squeeze=False, sharey=True)
    image = None
    for ax, scenario in zip(axes[0], scenarios, strict=True):
        groups = sorted(_by_speed(rows, scenario).items())
        kappas = np.array([k for k, _ in groups])
        frictions = np.array([r["friction"] for r in groups[0][1]])
        ratio = np.full((len(kappas), len(frictions)), np.nan)
        for i, (_, group) in enumerate(groups):
            for j, row in enumerate(group[:len(frictions)]):
                floor = row["floor_mps"]
                base = floor if math.isfinite(floor) else row["floor_predicted_mps"]
                ratio[i, j] = math.log10(max(row["max_lateral_slip_mps"], 1e-12) / base)
                if row["status"] != Status.OK:  # stopped early: drawn as broken
                    ratio[i, j] = _HEAT_MAX
                    ax.plot(row["friction"], kappas[i], "kx", ms=5)
        image = ax.pcolormesh(_edges(frictions, log=True), _edges(kappas, log=False), ratio,
                              cmap="viridis", vmin=-0.5, vmax=_HEAT_MAX, shading="flat")
        mine = sorted((on for on in found if on["scenario"] == scenario),
                      key=lambda on: on["speed_scale"])
        ax.plot([on["predicted"] for on in mine], [on["speed_scale"] for on in mine], "w--o",
                ms=3, lw=1.4, label="Coulomb estimate")
        meas = [on for on in mine if on["measured"] is not None]
        ax.plot([on["measured"] for on in meas], [on["speed_scale"] for on in meas], "w-s",
                ms=3, lw=1.6, label="measured onset")
        ax.set_xscale("log")
        ax.set_xlim(_edges(frictions, log=True)[[0, -1]])
        ax.set_title(scenario)
        ax.set_xlabel("ground friction coefficient")
    axes[0, 0].set_ylabel("speed scale")
    axes[0, 0].legend(fontsize=7, loc="upper left")
    if image is not None:
        fig.colorbar(image, ax=axes[0].tolist(),
                     label="log10(largest lateral slip / floor)\n(x: not ok, drawn at the top)")
    return fig


_HEAT_MAX = 3.0  # top of the heat map's colour scale [log10 of slip / floor]


def _edges(centres: np.ndarray, *, log: bool) -> np.ndarray:
    """Cell edges around sorted centres (geometric midpoints if ``log``)."""
    c = np.log(centres) if log else np.asarray(centres, dtype=float)
    if len(c) == 1:
        edges = np.array([c[0] - 0.5, c[0] + 0.5])
    else:
        mid = 0.5 * (c[1:] + c[:-1])
        edges = np.concatenate([[2 * c[0] - mid[0]], mid, [2 * c[-1] - mid[-1]]])
    return np.exp(edges) if log else edges
