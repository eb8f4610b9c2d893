"""How far two results folders differ: every number of every JSON and CSV file both hold.

compute (:func:`compare_trees`: per file, the largest relative difference of its numbers,
where it is, and the text fields that differ) -> verdict (:func:`within`: all files within a
tolerance) -> markdown (:func:`compare_markdown`).

Used to say what moved between two MuJoCo releases, and that a regenerated ``results/``
equals the committed one. A relative difference is |a - b| / (max(|a|, |b|) + floor): the
absolute ``floor`` keeps numbers that are zero to rounding (1e-20) from reading as moved.
Fields that name the run rather than its outcome (versions, dates, commands, case keys,
timings) are left out of the text comparison.
"""

from __future__ import annotations

import csv
import json
import math
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

from ttwr_mj.output.tables import markdown_table

#: Fields about the run, not its outcome: not compared.
RUN_FIELDS = ("versions", "version", "mujoco_version", "numpy_version", "date", "command",
              "key", "seconds", "wall_s", "model_file", "provenance")
#: The default absolute floor of the relative difference (see the module notes).
FLOOR = 1e-12


def _leaves(value: Any, path: str) -> Iterator[tuple[str, Any]]:
    if isinstance(value, dict):
        for k, v in value.items():
            if k not in RUN_FIELDS:
                yield from _leaves(v, f"{path}/{k}")
    elif isinstance(value, list):
        for i, v in enumerate(value):
            yield from _leaves(v, f"{path}[{i}]")
    else:
        yield path, value


def _csv_leaves(file: Path) -> Iterator[tuple[str, Any]]:
    with open(file, newline="") as fh:
        for i, row in enumerate(csv.DictReader(fh)):
            for column, text in row.items():
                if column in RUN_FIELDS:
                    continue
                try:
                    value: Any = float(text)
                except (TypeError, ValueError):
                    value = text
                yield f"[{i}]/{column}", value


def leaves(file: Path) -> dict[str, Any]:
    """The numbers and texts of a JSON or CSV file by their place in it."""
    if file.suffix == ".json":
        return dict(_leaves(json.loads(file.read_text()), ""))
    return dict(_csv_leaves(file))


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def compare_files(old: Path, new: Path, floor: float = FLOOR,
                  group_by: str | None = None) -> dict[str, Any]:
    """``numbers`` compared, the largest relative difference ``max_rel`` and its ``where``
    (with both values), ``texts`` that differ (up to 10) and the ``missing`` places.

    ``group_by`` (a CSV column): also the largest relative difference of each column over the
    rows of each value that column has in ``old`` (``groups``: value -> column -> max_rel).
    """
    a, b = leaves(old), leaves(new)
    worst, where, texts, count = 0.0, None, [], 0
    groups: dict[str, dict[str, float]] = {}
    for place in sorted(set(a) & set(b)):
        x, y = a[place], b[place]
        if _number(x) and _number(y):
            count += 1
            if math.isnan(x) and math.isnan(y):
                continue
            rel = (math.inf if math.isnan(x) or math.isnan(y)
                   else abs(x - y) / (max(abs(x), abs(y)) + floor))
            if rel > worst:
                worst, where = rel, {"place": place, "old": x, "new": y}
            if group_by is not None:
                row, column = place.split("/", 1)
                group = groups.setdefault(str(a.get(f"{row}/{group_by}")), {})
                group[column] = max(group.get(column, 0.0), rel)
        elif x != y:
            texts.append({"place": place, "old": x, "new": y})
    missing = sorted(set(a) ^ set(b))
    out = {"numbers": count, "max_rel": worst, "where": where, "texts": texts[:10],
           "texts_differing": len(texts), "missing": missing[:10],
           "missing_count": len(missing)}
    if group_by is not None and old.suffix == ".csv":
        out["groups"] = {"by": group_by, "max_rel": groups}
    return out


def _tables(root: Path) -> set[Path]:
    """The JSON and CSV files under ``root``, relative to it (not a sweep's per-case files:
    they are its CSV's rows)."""
    return {p.relative_to(root) for p in root.rglob("*")
            if p.suffix in (".json", ".csv") and "cases" not in p.relative_to(root).parts[:-1]}


def csv_columns(old: str | Path, new: str | Path) -> set[str]:
    """The columns of the CSV files both folders hold (read from ``old``): what
    ``group_by`` of :func:`compare_trees` may name."""
    old, new = Path(old), Path(new)
    columns: set[str] = set()
    for name in _tables(old) & _tables(new):
        if name.suffix == ".csv":
            with open(old / name, newline="") as fh:
                columns.update(next(csv.reader(fh), []))
    return columns


def compare_trees(old: str | Path, new: str | Path, floor: float = FLOOR,
                  group_by: str | None = None) -> dict[str, Any]:
    """:func:`compare_files` for every JSON and CSV file of ``old`` that ``new`` also holds
    (by path relative to the folder); files only one side holds are listed."""
    old, new = Path(old), Path(new)
    names, others = _tables(old), _tables(new)
    files = {str(n): compare_files(old / n, new / n, floor, group_by)
             for n in sorted(names & others)}
    return {"floor": floor, "group_by": group_by, "files": files,
            "only_old": sorted(str(n) for n in names - others),
            "only_new": sorted(str(n) for n in others - names)}


def within(report: Mapping[str, Any], rtol: float) -> bool:
    """Whether every file's numbers agree to ``rtol`` and its texts are equal."""
    return all(f["max_rel"] <= rtol and not f["texts_differing"] and not f["missing_count"]
               for f in report["files"].values())


def compare_markdown(report: Mapping[str, Any]) -> str:
    """One row per file: numbers compared, the largest relative difference and where."""
    rows = []
    for name, f in report["files"].items():
        where = f["where"]
        rows.append([name, f["numbers"], f["max_rel"],
                     "" if where is None else where["place"], f["texts_differing"]])
    return markdown_table(["file", "numbers", "largest relative difference", "at",
                           "texts differing"], rows)
