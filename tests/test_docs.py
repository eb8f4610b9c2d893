"""Every command in the docs runs, so the docs cannot rot.

Fenced ``bash`` blocks of README.md and docs/*.md are run line by line from the repository
root (``pip install`` steps are left out: the test environment is installed already, and
``pytest`` is left out: this is it), with results redirected to a temporary folder through
``TTWR_RESULTS``. ``python`` blocks of a page are executed in order in one namespace, and
``toml`` blocks are loaded as scenario files (a path-only snippet gets a default speed).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from ttwr_mj.sim.config import load_scenario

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


@pytest.mark.slow
@pytest.mark.parametrize(("page", "command"), commands())
def test_a_documented_command_runs(page: str, command: str, tmp_path: Path) -> None:
    bin_dir = str(Path(sys.executable).parent)  # the environment's console scripts (dask)
    env = {**os.environ, "TTWR_RESULTS": str(tmp_path / "results"), "MUJOCO_GL": "egl",
           "PATH": bin_dir + os.pathsep + os.environ.get("PATH", "")}
    command = command.replace("/tmp/ttwr-doc", str(tmp_path / "doc"))
    command = re.sub(r"(^|; )python ", rf"\1{sys.executable} ", command)
    proc = subprocess.run(command, shell=True, cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=600)
    assert proc.returncode == 0, f"{page}: `{command}` failed:\n{proc.stdout}\n{proc.stderr}"


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p, "python")], ids=lambda p: p.name)
def test_the_python_examples_of_a_page_run(page: Path) -> None:
    namespace: dict = {}
    for body in blocks(page, "python"):
        exec(compile(body, str(page), "exec"), namespace)


@pytest.mark.parametrize("page", [p for p in PAGES if blocks(p, "toml")], ids=lambda p: p.name)
def test_the_scenario_snippets_of_a_page_load(page: Path, tmp_path: Path) -> None:
    for i, body in enumerate(blocks(page, "toml")):
        if "[speed]" not in body:
            body += '\n[speed]\nkind = "rest_to_rest"\n'
        file = tmp_path / f"snippet{i}.toml"
        file.write_text(body)
        assert load_scenario(file).path.length > 0
