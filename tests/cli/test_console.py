"""The ``ttwr-mj`` console script is :func:`ttwr_mj.cli.main` with the garbage collector's
objects frozen for the exit (:func:`ttwr_mj.cli.console`): the command ends with the same
status and writes the same files and output as ``main`` called in-process."""

from __future__ import annotations

import gc
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

import ttwr_mj.cli
from ttwr_mj.cli import console, main

ROOT = Path(__file__).resolve().parents[2]


def test_the_console_script_runs_main_then_freezes_the_collector(
        monkeypatch: pytest.MonkeyPatch) -> None:
    calls: list[str] = []
    monkeypatch.setattr(ttwr_mj.cli, "main", lambda: calls.append("main") or 3)
    monkeypatch.setattr(gc, "freeze", lambda: calls.append("freeze"))
    assert console() == 3 and calls == ["main", "freeze"]  # main's status, then the freeze
    scripts = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["scripts"]
    assert scripts == {"ttwr-mj": "ttwr_mj.cli:console"}


def test_a_command_through_the_console_script_writes_what_main_writes(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    args = ["validate", "--scenario", "circle", "--engine", "analytic"]
    done = subprocess.run([sys.executable, "-c", "import sys; from ttwr_mj.cli import "
                           "console; sys.exit(console())", *args, "--out",
                           str(tmp_path / "console")], capture_output=True, text=True)
    assert main([*args, "--out", str(tmp_path / "main")]) == done.returncode == 0
    printed = capsys.readouterr().out  # the table and where it went, printed whole
    assert done.stdout == printed.replace(str(tmp_path / "main"), str(tmp_path / "console"))
    summary = [json.loads((tmp_path / d / "summary.json").read_text())
               for d in ("console", "main")]
    for record in summary:
        record.pop("provenance")
    assert summary[0] == summary[1]
    assert (tmp_path / "console" / "circle_paths.png").read_bytes() == \
        (tmp_path / "main" / "circle_paths.png").read_bytes()
