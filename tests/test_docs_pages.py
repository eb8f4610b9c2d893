"""Every command of the pages under ``docs/`` runs, so they cannot rot (the README's are
``tests/test_docs.py``'s, in a file of their own so that the two run side by side): from the
repository root, their outputs redirected to a temporary folder through ``TTWR_RUNS`` and
``/tmp/ttwr-doc`` replaced by one."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from doc_pages import commands, run_command


@pytest.mark.slow
@pytest.mark.parametrize(("page", "command"), [(p, c) for p, c in commands()
                                               if p != "README.md"])
def test_a_documented_command_runs(page: str, command: str, tmp_path: Path) -> None:
    env = {**os.environ, "TTWR_RUNS": str(tmp_path / "runs")}
    command = command.replace("/tmp/ttwr-doc", str(tmp_path / "doc"))
    proc = run_command(command, Path(__file__).resolve().parents[1], env)
    assert proc.returncode == 0, f"{page}: `{command}` failed:\n{proc.stdout}\n{proc.stderr}"
