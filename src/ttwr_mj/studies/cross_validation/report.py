"""The cross-validation study's files: ``cross_validation.json``, ``agreement.csv``,
``summary.md`` and ``agreement.png`` (the heat map of the verdicts)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ttwr_mj.jobs.files import atomic_write_json, atomic_write_text
from ttwr_mj.output.figures import pyplot, save_figure
from ttwr_mj.output.tables import csv_text, markdown_table
from ttwr_mj.sim.provenance import provenance
from ttwr_mj.studies.cross_validation.verdicts import VERDICTS, cell_test, detectable, verdicts
from ttwr_mj.studies.ensemble import CONFIDENCE, convergence_note, status_probabilities

#: The metrics of a cell per column: the median over its runs and the largest.
METRICS = ("trailer_off_path_max_m", "tractor_off_path_max_m", "max_lateral_slip_mps")
#: What holds over the solver ladder and what is qualitative (the ``convergence`` field).
CONVERGED = convergence_note(
    ["the MuJoCo column's onset brackets and status probabilities (the converged settings, "
     "results/convergence/)"],
    ["the tyre columns (a second model, not on MuJoCo's ladder: its own integration is "
     "checked in docs/tyre.md)", "verdicts (ensembles of a chaotic regime: within their "
     "intervals)", "largest offsets and slip past the onset (distributions of chaotic runs)"])
COLOURS = {"agree": "#4daf4a", "disagree": "#e41a1c", "failed": "#999999"}


def column_summary(entry: Mapping[str, Any]) -> dict[str, Any]:
    """One column's numbers in a cell: runs, slip-free (member 0), the status probabilities
    with Wilson intervals (most probable first), each of :data:`METRICS` (median, largest)."""
    probs = status_probabilities(entry["statuses"])
    ens, row = entry["ensemble"], entry["row"]
    metrics = {}
    for m in METRICS:
        if ens is not None and m in ens["metrics"]:
            d = ens["metrics"][m]
            metrics[m] = {"median": d["q50"], "max": d["max"]}
        else:
            value = row.get(m)
            value = None if value is None or not math.isfinite(value) else float(value)
            metrics[m] = {"median": value, "max": value}
    return {"runs": len(entry["statuses"]), "slip_free": bool(row["slip_free"]),
            "statuses": probs, "dominant": next(iter(probs)), "metrics": metrics}


def pair_verdicts(cells: Sequence[Mapping[str, Any]], a: str, b: str) -> list[dict[str, Any]]:
    """Each cell's verdict between the columns ``a`` and ``b``, Holm-corrected over the
    cells."""
    tests = [cell_test(c["columns"][a]["statuses"], c["columns"][b]["statuses"])
             for c in cells]
    return [{**v, "statuses": t["statuses"]}
            for v, t in zip(verdicts(tests), tests, strict=True)]


def results(cells: Sequence[Mapping[str, Any]], found: Mapping[str, Sequence[Mapping]],
            cols: Sequence[Mapping[str, Any]], command: str) -> dict[str, Any]:
    """The results object of ``cross_validation.json``: the columns, each column's onsets
    (grid brackets, Coulomb estimate, ratio), every cell (per column :func:`column_summary`,
    the verdict of the main pair and of each sensitivity pair), the counts of each verdict,
    the sensitivity's changed verdicts, what the ensembles detect, the provenance."""
    base, other = cols[0]["label"], cols[1]["label"]
    main = pair_verdicts(cells, base, other)
    sens = {c["label"]: pair_verdicts(cells, base, c["label"]) for c in cols[2:]}
    out_cells = []
    for k, cell in enumerate(cells):
        scenario, scale, swept, value = cell["cell"]
        out_cells.append({
            "scenario": scenario, "speed_scale": scale, "swept": swept, "value": value,
            "columns": {label: column_summary(entry)
                        for label, entry in cell["columns"].items()},
            "verdict": main[k], "sensitivity": {label: v[k] for label, v in sens.items()}})
    changed = {label: [i for i, c in enumerate(out_cells)
                       if c["sensitivity"][label]["verdict"] != c["verdict"]["verdict"]]
               for label in sens}
    return {
        "compared": [base, other], "columns": list(cols),
        "method": (f"per cell, Fisher's exact test of each status probability (Holm over the "
                   f"statuses), Holm-corrected over the cells, at {1 - CONFIDENCE:.2f}; "
                   "failed: a run of either column diverged, errored or timed out; intervals: "
                   "Wilson score, 95 %"),
        "detectable": {c["label"]: detectable(c["members"]) for c in cols},
        "onsets": {label: [{k: o[k] for k in ("scenario", "speed_scale", "swept", "bracket",
                                              "measured", "predicted", "ratio", "limit")}
                           for o in rows] for label, rows in found.items()},
        "onset_method": "the grid's bracket (no bisection refinement)",
        "cells": out_cells,
        "counts": {v: sum(c["verdict"]["verdict"] == v for c in out_cells) for v in VERDICTS},
        "sensitivity_changed": {label: [_cell_name(out_cells[i]) for i in idx]
                                for label, idx in changed.items()},
        "convergence": CONVERGED, "qualitative": CONVERGED["qualitative"],
        "provenance": provenance(command)}


def _cell_name(cell: Mapping[str, Any]) -> str:
    return f"{cell['scenario']} {cell['swept']} {cell['value']:g} x{cell['speed_scale']:g}"


def csv_rows(res: Mapping[str, Any]) -> tuple[list[str], list[dict[str, Any]]]:
    """(columns, one row per cell) of ``agreement.csv``."""
    labels = [c["label"] for c in res["columns"]]
    header = ["scenario", "speed_scale", "swept", "value"]
    for label in labels:
        header += [f"{label}_{k}" for k in ("runs", "slip_free", "dominant", "p_dominant",
                                            "p_dominant_lo", "p_dominant_hi")]
        header += [f"{label}_{m}_{s}" for m in METRICS for s in ("median", "max")]
    header += ["verdict", "p_value", "p_holm", *(f"verdict_{label}" for label in labels[2:])]
    rows = []
    for cell in res["cells"]:
        row = {k: cell[k] for k in ("scenario", "speed_scale", "swept", "value")}
        for label in labels:
            col = cell["columns"][label]
            top = col["statuses"][col["dominant"]]
            row.update({f"{label}_runs": col["runs"], f"{label}_slip_free": col["slip_free"],
                        f"{label}_dominant": col["dominant"], f"{label}_p_dominant": top["p"],
                        f"{label}_p_dominant_lo": top["ci"][0],
                        f"{label}_p_dominant_hi": top["ci"][1]})
            row.update({f"{label}_{m}_{s}": col["metrics"][m][s]
                        for m in METRICS for s in ("median", "max")})
        row.update({k: cell["verdict"][k] for k in ("verdict", "p_value", "p_holm")})
        row.update({f"verdict_{label}": cell["sensitivity"][label]["verdict"]
                    for label in labels[2:]})
        rows.append(row)
    return header, rows


def _share(col: Mapping[str, Any]) -> str:
    top = col["statuses"][col["dominant"]]
    return f"{col['dominant']} {top['p']:.2f} [{top['ci'][0]:.2f}, {top['ci'][1]:.2f}]"


def _number(value: Any, digits: str = ".3g") -> str:
    return "-" if value is None else format(value, digits)


def summary_markdown(res: Mapping[str, Any]) -> str:
    """``summary.md``: the onsets side by side, the agreement table, the sensitivity."""
    a, b = res["compared"]
    lines = ["# Cross-validation: MuJoCo against the tyre-force plant", "",
             f"Command: `{res['provenance']['command']}`", "",
             f"Verdicts: {res['method']}. Ensembles of {res['columns'][0]['members']} members "
             f"detect a difference of {res['detectable'][a]:.2f} in a status probability "
             "with power 0.8.", "", "## Onsets (grid brackets) against the Coulomb estimate",
             ""]
    rows = []
    for k, onset in enumerate(res["onsets"][a]):
        other = res["onsets"][b][k]
        rows.append([onset["scenario"], onset["swept"],
                     *(f"[{_number(o['bracket'][0])}, {_number(o['bracket'][1])}]"
                       for o in (onset, other)),
                     *(_number(o["predicted"]) for o in (onset, other)),
                     *(_number(o["ratio"]) for o in (onset, other))])
    lines += [markdown_table(["scenario", "swept", f"{a} bracket", f"{b} bracket",
                              f"{a} Coulomb", f"{b} Coulomb", f"{a} ratio", f"{b} ratio"],
                             rows), "", "## Agreement per cell", ""]
    rows = [[c["scenario"], f"{c['value']:.4g}", _share(c["columns"][a]),
             _share(c["columns"][b]),
             _number(c["columns"][a]["metrics"]["trailer_off_path_max_m"]["max"]),
             _number(c["columns"][b]["metrics"]["trailer_off_path_max_m"]["max"]),
             _number(c["columns"][a]["metrics"]["max_lateral_slip_mps"]["max"]),
             _number(c["columns"][b]["metrics"]["max_lateral_slip_mps"]["max"]),
             c["verdict"]["verdict"], _number(c["verdict"]["p_holm"], ".2g"),
             *(c["sensitivity"][s]["verdict"] for s in res["sensitivity_changed"])]
            for c in res["cells"]]
    lines += [markdown_table(["scenario", "friction", f"{a} status", f"{b} status",
                              f"{a} trailer off path max [m]", f"{b} trailer off path max [m]",
                              f"{a} lateral slip max [m/s]", f"{b} lateral slip max [m/s]",
                              "verdict", "p (Holm)", *res["sensitivity_changed"]], rows), ""]
    counts = res["counts"]
    lines += [f"{counts['agree']} cells agree, {counts['disagree']} disagree, "
              f"{counts['failed']} failed.", ""]
    if res["sensitivity_changed"]:
        lines += ["## Sensitivity to the tyre stiffness (published range)", ""]
        for label, names in res["sensitivity_changed"].items():
            col = next(c for c in res["columns"] if c["label"] == label)
            lines.append(f"- {label} ({col['settings']}, {col['members']} members): "
                         + (f"verdicts change on {', '.join(names)}" if names
                            else "no verdict changes"))
        lines.append("")
    return "\n".join(lines)


def agreement_figure(res: Mapping[str, Any]) -> Any:
    """The heat map: one row per scenario, its cells in order of friction, coloured by the
    verdict and annotated with the friction and the two columns' dominant statuses."""
    a, b = res["compared"]
    names = list(dict.fromkeys(c["scenario"] for c in res["cells"]))
    per = {n: [c for c in res["cells"] if c["scenario"] == n] for n in names}
    width = max(len(v) for v in per.values())
    grid = np.full((len(names), width), np.nan)
    from matplotlib.colors import ListedColormap

    fig, ax = pyplot().subplots(figsize=(3.0 + 1.6 * width, 1.5 + 1.1 * len(names)))
    for i, name in enumerate(names):
        for j, cell in enumerate(per[name]):
            grid[i, j] = VERDICTS.index(cell["verdict"]["verdict"])
            ax.text(j, i, f"{cell['value']:.3g}\n{a[0].upper()}: "
                          f"{cell['columns'][a]['dominant']}\n{b[0].upper()}: "
                          f"{cell['columns'][b]['dominant']}",
                    ha="center", va="center", fontsize=7)
    ax.imshow(np.ma.masked_invalid(grid), cmap=ListedColormap([COLOURS[v] for v in VERDICTS]),
              vmin=-0.5, vmax=len(VERDICTS) - 0.5, aspect="auto")
    ax.set_yticks(range(len(names)), names)
    ax.set_xticks(range(width), [str(j + 1) for j in range(width)])
    ax.set_xlabel("friction (floor, or the ice patch's), in increasing order")
    handles = [pyplot().Rectangle((0, 0), 1, 1, color=COLOURS[v]) for v in VERDICTS]
    ax.legend(handles, VERDICTS, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_title(f"{a} against {b}: do the status probabilities agree?")
    fig.tight_layout()
    return fig


def write_files(out: Path, cells: Sequence[Mapping[str, Any]],
                found: Mapping[str, Sequence[Mapping]], cols: Sequence[Mapping[str, Any]],
                command: str) -> dict[str, Any]:
    """Write the study's four files into ``out``; return the results object."""
    res = results(cells, found, cols, command)
    atomic_write_json(out / "cross_validation.json", res)
    header, rows = csv_rows(res)
    atomic_write_text(out / "agreement.csv", csv_text(header, rows))
    atomic_write_text(out / "summary.md", summary_markdown(res))
    save_figure(agreement_figure(res), out / "agreement.png")
    return res
