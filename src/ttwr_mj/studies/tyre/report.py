"""The tyre study's tables, figure and files (:mod:`ttwr_mj.studies.tyre`): the summary's
markdown (the deviations at the published points, the ladder's slopes, the onsets, the
steady cornering) and ``convergence.png`` (log deviation against log C, the slope -1
guide)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ttwr_mj.jobs.files import atomic_write_json, atomic_write_text
from ttwr_mj.output.figures import pyplot, save_figure
from ttwr_mj.output.tables import markdown_table

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MM = 1e3  # m -> mm


#: The deviation tables' header.
DEVIATION_HEADER = ["scenario", "tyres", "C_alpha [N/rad]", "C_x [N]", "tractor dev. [mm]",
                    "trailer dev. [mm]", "max lat. slip [mm/s]", "max long. slip [mm/s]",
                    "max friction use", "status"]


def deviation_rows(rows: Sequence[Mapping[str, Any]]) -> list[list[Any]]:
    """The deviation table's rows: scenario, rung, C_alpha [N/rad], C_x [N], the tractor's
    and the trailer's largest deviation [mm], the tyre run's largest lateral and longitudinal
    slip [mm/s] and friction use, its status."""
    return [[r["scenario"], r["rung"], r["cornering_stiffness"], r["longitudinal_stiffness"],
             MM * r["tractor_max_m"], MM * r["trailer_max_m"], MM * r["max_lateral_slip_mps"],
             MM * r["max_longitudinal_slip_mps"], r["max_friction_use"], r["status"]]
            for r in rows]


def slope_rows(slopes: Sequence[Mapping[str, Any]]) -> list[list[Any]]:
    """The slope table's rows: scenario, rungs, the tractor's slope and its interval, the
    trailer's."""
    return [[s["scenario"], s["points"], s["slope"], f"[{s['low']:.4g}, {s['high']:.4g}]",
             s["trailer_slope"], f"[{s['trailer_low']:.4g}, {s['trailer_high']:.4g}]"]
            for s in slopes]


def onset_rows(onsets: Sequence[Mapping[str, Any]]) -> list[list[Any]]:
    """The onset table's rows: scenario, the tyre's onset (bracket), the Coulomb estimate
    and its wheel, the relative difference and the tolerance [%]."""
    return [[o["scenario"], o["onset"], f"[{o['low']:.4g}, {o['high']:.4g}]",
             o["coulomb_estimate"], o["wheel"], 100.0 * (o["onset"] / o["coulomb_estimate"] - 1),
             100.0 * o["tolerance"]] for o in onsets]


def cornering_rows(turn: Mapping[str, Any]) -> list[list[Any]]:
    """The cornering table's rows: quantity, measured, the formula's, relative difference."""
    pairs = [("trailer's lateral slip u [mm/s]", "lateral_slip_mps", "lateral_slip_formula_mps",
              MM),
             ("slip angle alpha_0 [mrad]", "slip_angle_rad", "slip_angle_formula_rad", MM),
             ("trailer radius [m]", "trailer_radius_m", "trailer_radius_formula_m", 1.0)]
    return [[label, scale * turn[a], scale * turn[b], turn[a] / turn[b] - 1.0]
            for label, a, b, scale in pairs]


def summary_markdown(summary: Mapping[str, Any]) -> str:
    """``summary.md``: the four tables with a line each saying what they are."""
    text = ("# The tyre-force plant against the slip-free plant\n\n"
            "Produced by `ttwr-mj tyre` (`docs/tyre.md`). Friction 1, the presets' default "
            "drives; deviations are the largest distances between the two plants' paths at "
            "equal tractor arc length (`ttwr-mj validate`'s).\n\n"
            "## At friction 1: the deviation at the published stiffnesses (whole runs)\n\n")
    text += markdown_table(DEVIATION_HEADER,
                           deviation_rows(summary["deviation"]))
    text += (f"\n## Convergence: the slope of log deviation against log C\n\nThe stiff end "
             f"and {', '.join(f'x{m:g}' for m in summary['stiffer'])} of it, both "
             f"stiffnesses together, on the first {summary['ladder_t_end_s']:g} s of each "
             f"preset; least-squares slopes with their "
             f"{100 * summary['slopes'][0]['confidence']:g} % intervals "
             "(convergence.png).\n\n")
    text += markdown_table(["scenario", "rungs", "tractor slope", "interval", "trailer slope",
                            "interval"], slope_rows(summary["slopes"]))
    text += "\n" + markdown_table(DEVIATION_HEADER,
                                  deviation_rows(summary["ladder"]))
    text += ("\n## Onset: the first wheel at friction x load, against the Coulomb estimate\n\n"
             "The defaults, the whole runs; difference and tolerance in %.\n\n")
    text += markdown_table(["scenario", "tyre onset", "bracket", "Coulomb estimate", "wheel",
                            "difference [%]", "tolerance [%]"], onset_rows(summary["onsets"]))
    turn = summary["cornering"]
    if turn is not None:
        text += (f"\n## Steady cornering on the {turn['scenario']} (the defaults, the last "
                 "lap)\n\nThe trailer's lateral slip and slip angle against the linear-tyre "
                 "formula; its radius against the slip-free radius plus a |alpha_0|.\n\n")
        text += markdown_table(["quantity", "measured", "formula", "relative difference"],
                               cornering_rows(turn))
    return text


def convergence_figure(summary: Mapping[str, Any]) -> Figure:
    """Log-log: each preset's tractor deviation [mm] on the ladder against C_alpha, its
    fitted slope drawn from its first rung, and a slope -1 guide above the first preset."""
    fig, ax = pyplot().subplots(figsize=(6.0, 4.5))
    fits = {s["scenario"]: s for s in summary["slopes"]}
    for name, fit in fits.items():
        mine = [r for r in summary["ladder"] if r["scenario"] == name]
        c = np.array([r["cornering_stiffness"] for r in mine])
        dev = MM * np.array([r["tractor_max_m"] for r in mine])
        (line,) = ax.loglog(c, dev, "o", label=f"{name}: slope {fit['slope']:.3f} "
                                               f"[{fit['low']:.3f}, {fit['high']:.3f}]")
        ax.loglog(c, dev[0] * (c / c[0]) ** fit["slope"], "-", color=line.get_color(),
                  lw=0.8)
    first = [r for r in summary["ladder"] if r["scenario"] == next(iter(fits))]
    c = np.array([r["cornering_stiffness"] for r in first])
    ax.loglog(c, 2.0 * MM * first[0]["tractor_max_m"] * c[0] / c, "k--", lw=0.8,
              label="slope -1")
    ratio = first[0]["longitudinal_stiffness"] / first[0]["cornering_stiffness"]
    ax.set_xlabel(f"cornering stiffness C_alpha [N/rad] (C_x = {ratio:.3g} C_alpha)")
    ax.set_ylabel("largest tractor deviation [mm]")
    ax.set_title(f"tyre plant vs slip-free plant, friction 1, first "
                 f"{summary['ladder_t_end_s']:g} s")
    ax.grid(True, which="both", lw=0.3)
    ax.legend(fontsize=8)
    return fig


def write_files(out: Path, summary: Mapping[str, Any]) -> dict[str, Any]:
    """Write ``summary.json``, ``summary.md`` and ``convergence.png`` into ``out``."""
    atomic_write_json(out / "summary.json", dict(summary))
    atomic_write_text(out / "summary.md", summary_markdown(summary))
    save_figure(convergence_figure(summary), out / "convergence.png")
    return dict(summary)
