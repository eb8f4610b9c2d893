"""The house keeps its shape: imports run one way with no cycle (import-linter's contracts in
pyproject.toml), the core imports with MuJoCo and matplotlib absent, and the package list of
pyproject.toml names every subpackage, so a wheel holds all of them."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_imports_run_one_way_and_no_package_has_an_import_cycle() -> None:
    lint = shutil.which("lint-imports", path=str(Path(sys.executable).parent))
    assert lint is not None, "import-linter is part of the test extra"
    done = subprocess.run([lint, "--no-cache"], cwd=ROOT, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stdout + done.stderr
    assert "0 broken" in done.stdout


BLOCKED = """
import sys

class Blocker:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in {"mujoco", "matplotlib", "mediapy", "PIL"}:
            raise ImportError(f"{name} is blocked")
        return None

sys.meta_path.insert(0, Blocker())
import pkgutil, importlib
import ttwr_mj.core
names = [m.name for m in pkgutil.walk_packages(ttwr_mj.core.__path__, "ttwr_mj.core.")]
for name in names:
    importlib.import_module(name)
print(len(names))
"""


def test_the_core_imports_with_mujoco_and_matplotlib_absent() -> None:
    done = subprocess.run([sys.executable, "-c", BLOCKED], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert int(done.stdout) >= 10  # every module of the core was imported


def test_pyproject_lists_every_subpackage_so_the_wheel_holds_them() -> None:
    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())
                 ["tool"]["setuptools"]["packages"])
    found = {".".join(p.parent.relative_to(ROOT / "src").parts)
             for p in (ROOT / "src" / "ttwr_mj").rglob("__init__.py")}
    assert found | {"ttwr_mj.models", "ttwr_mj.scenarios"} == listed


@pytest.mark.parametrize("folder", ["models", "scenarios"])
def test_the_package_data_is_the_checkouts_top_level_folder(folder: str) -> None:
    from importlib.resources import files

    shipped = Path(str(files(f"ttwr_mj.{folder}")))
    for source in (ROOT / folder).glob("*.*"):
        if source.suffix in (".xml", ".md", ".toml", ".csv"):
            assert (shipped / source.name).read_bytes() == source.read_bytes(), source.name


WORKER = """
import sys
from dataclasses import replace

import ttwr_mj.studies.friction.cases
import ttwr_mj.studies.mismatch.cases
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import run_batch, run_scenario

circle = replace(preset("circle"), t_end=0.2)
for engine in ("analytic", "mujoco", "tyre"):
    run_scenario(circle, engine)
run_batch([circle, replace(circle, ground=replace(circle.ground, friction=0.5))], "mujoco")
heavy = ("matplotlib", "control", "scipy.stats", "scipy.signal", "mediapy", "PIL")
print(" ".join(sorted(m for m in sys.modules if m in heavy)))
"""


def test_a_sweep_worker_imports_no_plotting_statistics_or_python_control() -> None:
    # what a worker process imports before its first case is part of every sweep's start
    # (docs/choices.md, "What a process imports"): the case modules and a run on each plant
    # import none of the libraries that only figures, statistics and the tests need
    done = subprocess.run([sys.executable, "-c", WORKER], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == ""
