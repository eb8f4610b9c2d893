"""Where the slip-free regime of Assumption 1 ends: a friction x speed sweep on MuJoCo, the
measured breakdown, and a first-principles Coulomb estimate of it.

compute: :mod:`~ttwr_mj.studies.friction.cases` (the cases, run by the crash-safe sweep
runner) -> verdicts: :mod:`~ttwr_mj.studies.friction.onset` -> figures and markdown:
:mod:`~ttwr_mj.studies.friction.plots`, :mod:`~ttwr_mj.studies.friction.report`;
:func:`write` puts them in a folder.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ttwr_mj.core.files import atomic_write_json, atomic_write_text
from ttwr_mj.output.figures import save_figure
from ttwr_mj.sim.provenance import provenance, write_sidecar
from ttwr_mj.sim.sweep import CASES_DIR
from ttwr_mj.studies.friction.cases import group_of
from ttwr_mj.studies.friction.onset import case_rows, sweep_aggregate
from ttwr_mj.studies.friction.plots import heatmap_figure, regime_figure, slip_figure
from ttwr_mj.studies.friction.report import summary_markdown

#: The files of a friction sweep's folder (patterns): the case files of the sweep runner and
#: what :func:`write` writes.
FILES = (f"{CASES_DIR}/*.json", "cases.csv", "cases.meta.json", "onset.json", "slip_*.png",
         "regime_*.png", "heatmap.png", "summary.md")


def write(out: str | Path, records: Sequence[Mapping[str, Any]], scenarios: Sequence[str],
          command: str) -> dict[str, Any]:
    """Write a sweep's ``cases.csv`` (its provenance and every case's setup in
    ``cases.meta.json``), ``onset.json``, ``slip_<scenario>.png``, ``regime_<scenario>.png``,
    ``heatmap.png`` and ``summary.md`` from its case records; return the onset object."""
    out = Path(out)
    table, onset = sweep_aggregate(records)
    atomic_write_text(out / "cases.csv", table)
    setups = {"|".join(map(str, group_of(r["config"]))): r["config"]["setup"] for r in records}
    write_sidecar(out / "cases.csv", command, {"cases": len(records), "groups": setups})
    atomic_write_json(out / "onset.json", {**onset, "provenance": provenance(command)})
    rows = case_rows(records)
    for scenario in scenarios:
        save_figure(slip_figure(rows, onset["onsets"], scenario), out / f"slip_{scenario}.png")
        save_figure(regime_figure(rows, onset["onsets"], scenario),
                    out / f"regime_{scenario}.png")
    save_figure(heatmap_figure(rows, onset["onsets"], scenarios), out / "heatmap.png")
    atomic_write_text(out / "summary.md", summary_markdown(onset, rows, command, scenarios))
    return onset
