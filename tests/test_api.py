"""The library face: ``import ttwr_mj`` gives the names of its ``__all__`` (README, "From
Python"), loads nothing heavy until one is used, and every public module lists what it
defines in its ``__all__``."""

from __future__ import annotations

import ast
import importlib
import subprocess
import sys
from pathlib import Path

import pytest

import ttwr_mj

SRC = Path(ttwr_mj.__file__).resolve().parent

#: The modules behind the face: each declares ``__all__``.
PUBLIC = ("sim.scenario", "sim.config", "sim.run", "sim.engines", "core.params",
          "core.profiles", "core.curves", "core.trajectory", "core.metrics", "core.contract",
          "core.paper_controller", "core.errors", "core.topology", "core.chain", "jobs.sweep")


@pytest.mark.parametrize("name", ttwr_mj.__all__)
def test_every_name_of_the_face_resolves(name: str) -> None:
    assert getattr(ttwr_mj, name) is not None
    assert name in dir(ttwr_mj)


def test_an_unknown_name_is_an_attribute_error() -> None:
    with pytest.raises(AttributeError, match="no attribute 'simulate'"):
        _ = ttwr_mj.simulate


def test_importing_the_package_loads_neither_mujoco_nor_scipy() -> None:
    code = ("import sys, ttwr_mj; heavy = [m for m in ('mujoco', 'scipy', 'matplotlib') "
            "if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]"


def _defined(module: str) -> set[str]:
    """The public functions and classes a module defines itself (not those it imports)."""
    path = SRC.joinpath(*module.split("."))
    path = path / "__init__.py" if path.is_dir() else path.with_suffix(".py")
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {n.name for n in tree.body
            if isinstance(n, ast.FunctionDef | ast.ClassDef) and not n.name.startswith("_")}


@pytest.mark.parametrize("module", PUBLIC)
def test_a_public_module_lists_what_it_defines(module: str) -> None:
    mod = importlib.import_module(f"ttwr_mj.{module}")
    listed = set(mod.__all__)
    assert all(hasattr(mod, n) for n in listed), sorted(n for n in listed if not hasattr(mod, n))
    assert _defined(module) <= listed, sorted(_defined(module) - listed)
