"""Tables of the results: markdown for people, CSV for programs."""

from __future__ import annotations

import csv
import io
from collections.abc import Mapping, Sequence
from typing import Any


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A GitHub markdown table; floats in 4 significant digits."""
    def fmt(v: object) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        return "" if v is None else str(v).replace("|", "\\|")

    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(fmt(v) for v in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def csv_text(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    """CSV with a header of ``columns``, one line per row (other keys ignored); floats in
    ``repr`` (round-trip exact)."""
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=list(columns), extrasaction="ignore",
                            lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: repr(v) if isinstance(v, float) else v for k, v in row.items()})
    return buf.getvalue()


#: Key suffixes of metrics and their units (the first that matches).
UNITS = (("_per_m", "1/m"), ("_mps", "m/s"), ("_rps", "rad/s"), ("_m2", "m^2"),
         ("_rad", "rad"), ("_m", "m"), ("_s", "s"))
#: Metric names printed as they are, with their units.
NAMED = {"J_r": "m^2"}


def _label(key: str) -> tuple[str, str]:
    """(words, unit) of a metric key: ``cross_track_rms_m`` -> (``cross track RMS``, ``m``)."""
    if key in NAMED:
        return key, NAMED[key]
    unit = ""
    for suffix, symbol in UNITS:
        if key.endswith(suffix) and len(key) > len(suffix):
            key, unit = key[:-len(suffix)], symbol
            break
    return " ".join("RMS" if w == "rms" else w for w in key.split("_")), unit


def metrics_text(metrics: Mapping[str, Any], indent: str = "  ") -> str:
    """Metrics (nested dicts with unit-suffixed keys, ``cross_track_max_m``) as aligned lines
    for people, in the order given: ``tractor cross track max  9.888e-07 m``; floats in 4
    significant digits, None or NaN as ``n/a``, values that are not numbers left out."""
    rows: list[tuple[str, str]] = []

    def walk(table: Mapping[str, Any], prefix: str) -> None:
        for key, value in table.items():
            if isinstance(value, Mapping):
                walk(value, f"{prefix}{_label(key)[0]} ")
            elif value is None or (isinstance(value, int | float)
                                   and not isinstance(value, bool)):
                words, unit = _label(key)
                text = "n/a" if value is None or value != value else f"{value:.4g} {unit}"
                rows.append((prefix + words, text.rstrip()))

    walk(metrics, "")
    width = max((len(name) for name, _ in rows), default=0)
    return "\n".join(f"{indent}{name:<{width}}  {text}" for name, text in rows)
