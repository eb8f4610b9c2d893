"""The pages whose commands and examples the docs tests run (``tests/test_docs.py``: the
README's, a new user's first ones, and the examples; ``tests/test_docs_pages.py``: the other
pages' commands), and how a page's commands are read: each fenced ``bash`` block line by line,
``pip install`` and ``pytest`` steps left out (the test environment is installed already, and
``pytest`` is what runs them)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^```(\w+)\n(.*?)^```", re.S | re.M)


def blocks(page: Path, language: str) -> list[str]:
    return [body for lang, body in FENCE.findall(page.read_text()) if lang == language]


def commands() -> list[tuple[str, str]]:
    out = []
    for page in PAGES:
        for body in blocks(page, "bash"):
            for line in body.splitlines():
                line = line.split(" #")[0].strip()
                if not line or line.startswith("#"):
                    continue
                steps = [s.strip() for s in line.split("&&")]
                steps = [s for s in steps if not s.startswith(("pip install", "pytest"))]
                if steps:
                    out.append((page.name, " && ".join(steps)))
    return out


def run_command(command: str, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    """``command`` in a shell at ``cwd`` with ``env`` and the environment's console scripts
    (dask) on the path, ``python`` the test's interpreter; its output captured."""
    bin_dir = str(Path(sys.executable).parent)
    env = {**env, "MUJOCO_GL": "egl", "PATH": bin_dir + os.pathsep + env.get("PATH", "")}
    command = re.sub(r"(^|; )python ", rf"\1{sys.executable} ", command)
    return subprocess.run(command, shell=True, cwd=cwd, env=env, capture_output=True,
                          text=True, timeout=600)
