"""How wrong may the model be? A Monte Carlo of plants whose parameters differ from the
nominal ones, driven by the paper's controller of the nominal model: distributions of the
tracking metrics with bootstrap intervals, the failure probability, and Sobol' sensitivities.

compute: :mod:`~ttwr_mj.studies.mismatch.spreads` (what is sampled) and
:mod:`~ttwr_mj.studies.mismatch.cases` (the design, run by the crash-safe sweep runner) ->
verdicts: :mod:`~ttwr_mj.studies.mismatch.stats` -> figures and markdown:
:mod:`~ttwr_mj.studies.mismatch.plots`, :mod:`~ttwr_mj.studies.mismatch.report`;
:func:`write` puts them in a folder.
"""

from __future__ import annotations

import csv
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ttwr_mj.core.errors import ParameterError
from ttwr_mj.jobs.cases import CASES_DIR
from ttwr_mj.jobs.files import atomic_write_json, atomic_write_text
from ttwr_mj.output.figures import save_figure
from ttwr_mj.output.tables import csv_text
from ttwr_mj.sim.provenance import provenance, write_sidecar
from ttwr_mj.studies.ensemble import convergence_note
from ttwr_mj.studies.mismatch.cases import MonteCarlo
from ttwr_mj.studies.mismatch.plots import (
    convergence_figure,
    failure_figure,
    histogram_figure,
    tornado_figure,
)
from ttwr_mj.studies.mismatch.report import summary_markdown
from ttwr_mj.studies.mismatch.stats import (
    case_rows,
    csv_columns,
    reference_agreement,
    summarize,
)

#: The files of a Monte Carlo's folder (patterns): the case files of the sweep runner and
#: what :func:`write` writes.
#: A Monte Carlo's cases are single runs; on MuJoCo those with a friction drawn below the
#: onset, or that skid, are past it and chaotic, and the ladder has not been run on the
#: spread of its parameters.
CONVERGED = convergence_note(
    ["the analytic plant's cases and statistics"],
    ["on MuJoCo: each case's status and metrics past the onset, and the statistics over them "
     "(failure probability, indices): ensembles over the parameters' spread, not checked "
     "on the solver ladder"])
FILES = (f"{CASES_DIR}/*.json", "cases.csv", "cases.meta.json", "summary.json", "summary.md",
         "histograms.png", "tornado.png", "failure.png", "convergence.png")


def read_reference(folder: str | Path) -> list[dict[str, str]]:
    """The rows of the ``cases.csv`` of another Monte Carlo's folder (``--reference``);
    raises ParameterError naming the folder where it holds none, or one without the columns
    a Monte Carlo writes."""
    path = Path(folder) / "cases.csv"
    try:
        with open(path, newline="") as fh:
            rows = list(csv.DictReader(fh))
    except (OSError, UnicodeDecodeError, csv.Error) as exc:
        raise ParameterError(f"--reference {folder}: no Monte Carlo's cases.csv there "
                             f"({type(exc).__name__}: {exc})") from None
    needed = {"design", "parameter", "row", "status", "finished", "peak_offset_m"}
    if not rows or not needed <= set(rows[0]):
        raise ParameterError(f"--reference {folder}: {path} is not a Monte Carlo's cases.csv "
                             f"(it needs the columns {', '.join(sorted(needed))} and a row)")
    return rows


def write(out: str | Path, plan: MonteCarlo, records: Sequence[Mapping[str, Any]],
          command: str, reference: str | Path | None = None) -> dict[str, Any]:
    """Write a Monte Carlo's ``summary.json``, ``cases.csv`` (with ``cases.meta.json``),
    ``histograms.png``, ``failure.png``, ``tornado.png`` (with a sensitivity analysis),
    ``convergence.png`` (with an index convergence) and ``summary.md`` from its case
    records; return the summary. With ``reference`` (the folder of a Monte Carlo of the same
    cases on other settings) the summary's ``reference`` says how the runs agree
    (:func:`~ttwr_mj.studies.mismatch.stats.reference_agreement`)."""
    out = Path(out)
    summary = summarize(plan, records)
    if reference is not None:
        summary["reference"] = {"folder": str(reference), **reference_agreement(
            plan, records, read_reference(reference))}
    rows = case_rows(records)
    atomic_write_json(out / "summary.json", {**summary, "convergence": CONVERGED,
                                             "provenance": provenance(command)})
    atomic_write_text(out / "cases.csv", csv_text(csv_columns(plan), rows))
    write_sidecar(out / "cases.csv", command, {
        key: summary[key] for key in ("scenario", "source", "engine", "seed", "spread_scale",
                                      "t_end", "cases", "runs", "parameters")})
    save_figure(histogram_figure(rows, summary), out / "histograms.png")
    save_figure(failure_figure(summary), out / "failure.png")
    # a figure of an earlier run in this folder would read as this one's
    for name, key, draw in (("tornado.png", "sensitivity", tornado_figure),
                            ("convergence.png", "index_convergence", convergence_figure)):
        if summary[key] is not None:
            save_figure(draw(summary), out / name)
        else:
            (out / name).unlink(missing_ok=True)
    atomic_write_text(out / "summary.md", summary_markdown(summary, command))
    return summary
