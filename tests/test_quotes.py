"""A number the docs quote from a result is the result's: it names the committed file it comes
from, and it matches that file to the digits it shows.

A quote is written right after the number, as an HTML comment (invisible on a rendered page):
``0.13<!--q mismatch/cycloid-mujoco/summary.json tractor.median--> m``. The file is relative
to ``results/``; the key walks JSON objects by name and lists by index (``onsets.0.mu``),
takes the smallest or largest number of a list (``batch_ratio_rounds.min``, ``.max``: a range
that stays the range when a later run's list comes in another order), or picks the one record
of a list whose fields have the values given
(``onsets[scenario=circle,speed_scale=1.0].ratio``); a CSV table is the list ``rows`` of its
records (``rows[scenario=cycloid,friction=1.5].status``). The quoted number must equal the value
rounded to the digits shown (``0.13`` stands for [0.125, 0.135]); a comment ending in
`` *1000`` (a factor) compares the value times that factor (metres quoted in mm), one ending
in `` %`` the fraction times 100.

Tables copied from a results file are included whole between ``<!--include FILE-->`` and
``<!--/include-->`` and must equal the file's table (``ttwr-mj regenerate`` refreshes them).
"""

from __future__ import annotations

import csv
import json
import re
from decimal import Decimal
from pathlib import Path
from typing import Any

import pytest

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results"
PAGES = [ROOT / "README.md", ROOT / "models" / "README.md", ROOT / "models" / "CHANGELOG.md",
         *sorted((ROOT / "docs").glob("*.md"))]
QUOTE = re.compile(
    r"(-?\d+(?:\.\d+)?(?:e[-+]?\d+)?)<!--q (\S+) (\S+?)(?: (%|\*[\d.e+-]+))?-->")
INCLUDE = re.compile(r"<!--include (\S+)-->\n(.*?)<!--/include-->", re.S)
RECORD = re.compile(r"^(\w+)\[([^\]]+)\]$")


def lookup(data: Any, key: str) -> Any:
    """The value at ``key`` (dotted names, indices, ``min`` and ``max`` of a list and
    ``list[field=value]`` records)."""
    for part in re.split(r"\.(?![^\[]*\])", key):  # dots outside brackets
        record = RECORD.match(part)
        if record:
            name, conditions = record.groups()
            want = dict(c.split("=", 1) for c in conditions.split(","))
            found = [r for r in data[name]
                     if all(str(r.get(field)) == value for field, value in want.items())]
            if len(found) != 1:
                raise KeyError(f"{part}: {len(found)} records of {name} have {conditions}")
            data = found[0]
        elif isinstance(data, list) and part in ("min", "max"):
            data = min(data) if part == "min" else max(data)
        elif isinstance(data, list):
            data = data[int(part)]
        else:
            data = data[part]
    return data


def load(path: Path) -> Any:
    """A results file: a JSON document, or a CSV table as ``{"rows": [record, ...]}``."""
    if path.suffix == ".csv":
        with open(path, newline="") as fh:
            return {"rows": list(csv.DictReader(fh))}
    return json.loads(path.read_text())


def quotes() -> list[tuple[str, str, str, str, float]]:
    """(page, quoted number, results file, key, factor) of every quote."""
    out = []
    for page in PAGES:
        for number, file, key, scale in QUOTE.findall(page.read_text()):
            factor = 100.0 if scale == "%" else float(scale[1:]) if scale else 1.0
            out.append((str(page.relative_to(ROOT)), number, file, key, factor))
    return out


def includes() -> list[tuple[str, str, str]]:
    """(page, results file, included text) of every include block."""
    return [(str(page.relative_to(ROOT)), file, text) for page in PAGES
            for file, text in INCLUDE.findall(page.read_text())]


def table(text: str) -> str:
    """The Markdown table rows of ``text`` (lines starting with ``|``), one per line."""
    return "\n".join(line for line in text.splitlines() if line.startswith("|"))


def test_the_pages_quote_results():
    """The README alone quotes a dozen results: the checker has something to check."""
    pages = {page for page, *_ in quotes()}
    assert "README.md" in pages and len(quotes()) >= 10


@pytest.mark.parametrize(("page", "number", "file", "key", "factor"), quotes(),
                         ids=[f"{q[0]}:{q[2]}:{q[3]}" for q in quotes()])
def test_a_quoted_number_is_its_results_file_rounded_to_the_digits_shown(
        page, number, file, key, factor):
    path = RESULTS / file
    assert path.is_file(), f"{page} quotes {file}, which results/ does not hold"
    value = float(lookup(load(path), key)) * factor
    quoted = Decimal(number)
    half_digit = Decimal(1).scaleb(quoted.as_tuple().exponent) / 2
    assert abs(Decimal(value) - quoted) <= half_digit * (1 + Decimal("1e-9")), (
        f"{page} quotes {number} for {file} {key}, which holds {value!r}")


@pytest.mark.parametrize(("page", "file", "text"), includes(),
                         ids=[f"{i[0]}:{i[1]}" for i in includes()])
def test_an_included_table_is_its_results_file(page, file, text):
    path = RESULTS / file
    assert path.is_file(), f"{page} includes {file}, which results/ does not hold"
    assert table(text) == table(path.read_text()), (
        f"{page}'s copy of {file} is stale: `ttwr-mj regenerate --only docs` refreshes it")


def test_the_lookup_walks_names_indices_and_records():
    data = {"rows": [{"scenario": "circle", "x": 1.5}, {"scenario": "cycloid", "x": 2}],
            "onsets": [{"mu": 0.25}]}
    assert lookup(data, "rows[scenario=cycloid].x") == 2
    assert lookup(data, "onsets.0.mu") == 0.25
    assert lookup({"r": [0.3, 0.1, 0.2]}, "r.min") == 0.1
    assert lookup({"r": [0.3, 0.1, 0.2]}, "r.max") == 0.3
    with pytest.raises(KeyError, match="0 records of rows have scenario=ice"):
        lookup(data, "rows[scenario=ice].x")
    assert lookup(data, "rows[scenario=circle,x=1.5].x") == 1.5


def test_a_quote_reads_its_number_file_key_and_factor():
    text = ("within 1.7<!--q validate/summary.json polynomial.deviation.tractor_max_m *1000--> mm"
            ", 25<!--q a.json p %--> %, 0.13<!--q b.json c.d--> m")
    assert QUOTE.findall(text) == [
        ("1.7", "validate/summary.json", "polynomial.deviation.tractor_max_m", "*1000"),
        ("25", "a.json", "p", "%"), ("0.13", "b.json", "c.d", "")]
