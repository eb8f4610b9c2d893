"""A number the docs quote from a result is the result's: it names the committed file it comes
from, and it matches that file to the digits it shows.

A quote is written right after the number, as an HTML comment (invisible on a rendered page):
``0.13<!--q mismatch/cycloid-mujoco/summary.json tractor.median--> m``. The file is relative
to ``results/``; the key walks JSON objects by name and lists by index (``onsets.0.mu``), or
picks the record of a list whose field has a value (``rows[scenario=circle].tractor``). The
quoted number must equal the value rounded to the digits shown (``0.13`` stands for
[0.125, 0.135]); a percentage (``25 %``) is compared with the fraction times 100 when the
comment ends in ``%``.

Tables copied from a results file are included whole between ``<!--include FILE-->`` and
``<!--/include-->`` and must equal the file's table (``ttwr-mj regenerate`` refreshes them).
"""

from __future__ import annotations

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
QUOTE = re.compile(r"(-?\d+(?:\.\d+)?(?:e[-+]?\d+)?)(\s*%?)<!--q (\S+) (\S+?)( %)?-->")
INCLUDE = re.compile(r"<!--include (\S+)-->\n(.*?)<!--/include-->", re.S)
RECORD = re.compile(r"^(\w+)\[(\w+)=([^\]]+)\]$")


def lookup(data: Any, key: str) -> Any:
    """The value at ``key`` (dotted names, indices and ``list[field=value]`` records)."""
    for part in key.split("."):
        record = RECORD.match(part)
        if record:
            name, field, value = record.groups()
            found = [r for r in data[name] if str(r.get(field)) == value]
            if len(found) != 1:
                raise KeyError(f"{part}: {len(found)} records of {name} have {field} = {value}")
            data = found[0]
        elif isinstance(data, list):
            data = data[int(part)]
        else:
            data = data[part]
    return data


def quotes() -> list[tuple[str, str, str, str, bool]]:
    """(page, quoted number, results file, key, as a percentage) of every quote."""
    out = []
    for page in PAGES:
        for number, _, file, key, percent in QUOTE.findall(page.read_text()):
            out.append((str(page.relative_to(ROOT)), number, file, key, bool(percent)))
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


@pytest.mark.parametrize(("page", "number", "file", "key", "percent"), quotes(),
                         ids=[f"{q[0]}:{q[2]}:{q[3]}" for q in quotes()])
def test_a_quoted_number_is_its_results_file_rounded_to_the_digits_shown(
        page, number, file, key, percent):
    path = RESULTS / file
    assert path.is_file(), f"{page} quotes {file}, which results/ does not hold"
    value = float(lookup(json.loads(path.read_text()), key)) * (100.0 if percent else 1.0)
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
    with pytest.raises(KeyError, match="0 records of rows have scenario = ice"):
        lookup(data, "rows[scenario=ice].x")
