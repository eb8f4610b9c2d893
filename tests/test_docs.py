"""Every command in the README runs, so the docs cannot rot.

Fenced ``bash`` blocks are run line by line (``tests/doc_pages.py``; the other pages'
commands are ``tests/test_docs_pages.py``'s). The README's commands, a new user's first ones,
run with their true default outputs (``--out`` left out) in a git repository holding a copy
of the checkout's ``results/``, and leave ``git status`` clean: a quick run never writes into
the committed results. ``python`` blocks of a page are
executed in order in one namespace (a block that imports a library not installed, one the
package does not depend on, or whose first line says what it needs, ``# needs SLURM``, is
left out), and ``toml`` blocks are loaded as scenario files (a
path-only snippet gets a default speed).
"""

from __future__ import annotations

import fnmatch
import importlib.util
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from doc_pages import PAGES, ROOT, blocks, commands, run_command

from ttwr_mj.sim.config import load_scenario

#: What the README's commands may need of the checkout, copied into the test repository.
CHECKOUT = (".gitignore", "scripts", "scenarios", "results")


def git(*args: str, cwd: Path) -> str:
    return subprocess.run(["git", "-c", "user.name=test", "-c", "user.email=test@example.com",
                           *args], cwd=cwd, capture_output=True, text=True, check=True).stdout


@pytest.fixture(scope="module")
def checkout(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A git repository with a committed copy of the checkout's ``.gitignore``, ``scripts/``,
    ``scenarios/`` and ``results/`` (the tracked files, as they are on disk)."""
    try:
        tracked = git("ls-files", "-z", *CHECKOUT, cwd=ROOT).split("\0")
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("the checkout is not a git repository")
    repo = tmp_path_factory.mktemp("checkout")
    for name in filter(None, tracked):
        (repo / name).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ROOT / name, repo / name)
    git("init", "-q", cwd=repo)
    git("add", "-A", cwd=repo)
    git("commit", "-q", "-m", "the checkout", cwd=repo)
    return repo


def with_default_outputs(command: str) -> str:
    """``command`` without its ``--out`` and ``--poster`` options."""
    return re.sub(r"\s--(?:out|poster)(?:=|\s+)\S+", "", command)


@pytest.mark.slow
@pytest.mark.parametrize("command", [c for page, c in commands() if page == "README.md"])
def test_a_readme_command_runs(command: str, checkout: Path) -> None:
    env = {k: v for k, v in os.environ.items() if k != "TTWR_RUNS"}  # true defaults
    command = with_default_outputs(command)
    proc = run_command(command, checkout, env)
    assert proc.returncode == 0, f"README.md: `{command}` failed:\n{proc.stdout}\n{proc.stderr}"
    changed = git("status", "--porcelain", "--untracked-files=all", cwd=checkout)
    assert changed == "", f"`{command}` left in the checkout (results/ or not ignored):\n" \
                          f"{changed}"


IMPORT = re.compile(r"^(?:from|import)\s+(\w+)", re.M)


def not_installed(body: str) -> list[str]:
    """The top-level modules a block imports that are not installed (an example of a library
    the package does not depend on, such as Stable-Baselines3)."""
    return [name for name in IMPORT.findall(body) if importlib.util.find_spec(name) is None]


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p, "python")], ids=lambda p: p.name)
def test_the_python_examples_of_a_page_run(page: Path) -> None:
    namespace: dict = {}
    for body in blocks(page, "python"):
        # a library the package does not depend on (its own test skips the same way), or a
        # block marked "# needs SLURM" (a batch scheduler): shown, not run
        if not_installed(body) or body.startswith("# needs "):
            continue
        exec(compile(body, str(page), "exec"), namespace)


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p, "toml")], ids=lambda p: p.name)
def test_the_scenario_snippets_of_a_page_load(page: Path, tmp_path: Path) -> None:
    for i, body in enumerate(blocks(page, "toml")):
        if "[speed]" not in body:
            body += '\n[speed]\nkind = "rest_to_rest"\n'
        file = tmp_path / f"snippet{i}.toml"
        file.write_text(body)
        assert load_scenario(file).path.length > 0


# ------------------------------------------------------------- the README's command table
def command_table() -> dict[str, str]:
    """The "writes" column of the README's command table, by command."""
    rows = re.findall(r"^\| `([\w-]+)` \|.*\| (.*) \|$", (ROOT / "README.md").read_text(),
                      re.M)
    return dict(rows)


def written(command: str) -> tuple[str, ...] | None:
    """The files (patterns) ``command`` writes, from the code that writes them; None for a
    command that writes no file of its own (it prints, or runs the others)."""
    from ttwr_mj.cli import render, simulate
    from ttwr_mj.studies import (
        controllers,
        cross_validation,
        friction,
        mismatch,
        paper,
        tyre,
        validation,
    )

    files = {"validate": validation.FILES, "simulate": simulate.FILES, "reproduce": paper.FILES,
             "sweep": friction.FILES, "monte-carlo": mismatch.FILES,
             "controllers": controllers.FILES, "cross-validate": cross_validation.FILES,
             "tyre": tyre.FILES,
             "render": tuple(f"*{suffix}" for suffix in render.SUFFIXES)}
    if command == "bench":
        import argparse

        from ttwr_mj.cli import bench

        parser = argparse.ArgumentParser()
        bench.configure(parser)
        return (Path(parser.get_default("out")).name,)
    return files.get(command)


def named_files(cell: str) -> list[str]:
    """The file names a cell gives in backticks (``trajectory.csv` and `.json``: the second
    is trajectory.json); not a printed line nor a folder."""
    names: list[str] = []
    for token in re.findall(r"`([^`]+)`", cell):
        if " " in token or token.endswith("/"):
            continue
        if token.startswith(".") and names and not names[-1].startswith("*"):
            token = Path(names[-1]).stem + token
        names.append(token if not token.startswith(".") else f"*{token}")
    return names


def test_the_readme_command_table_says_what_each_command_writes() -> None:
    """Every file the "writes" column names is one the command writes, and every table or
    report it writes (not the per-case files, the sidecars or the figures, which the column
    may describe in words) is named there."""
    table = command_table()
    assert set(table) >= {"validate", "simulate", "sweep", "monte-carlo", "controllers",
                          "render", "reproduce", "bench"}
    for command, cell in table.items():
        files = written(command)
        if files is None:
            continue
        names = named_files(cell)
        for name in names:
            assert any(fnmatch.fnmatch(name, pattern) or name == pattern for pattern in files), \
                f"README: `{command}` writes {name!r}, the code says {files}"
        reports = [p for p in files if "/" not in p and not p.endswith((".meta.json", ".png"))
                   and p.endswith((".json", ".csv", ".md", ".mp4"))]
        for pattern in reports:
            assert any(fnmatch.fnmatch(name, pattern) or name == pattern for name in names), \
                f"README: `{command}` writes {pattern!r}, which its row does not name: {cell}"
