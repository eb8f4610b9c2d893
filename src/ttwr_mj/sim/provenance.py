"""Provenance: what made a results file. The code (the git commit of the checkout, and whether
it had uncommitted changes), the versions of the package and of every library that computes,
Python and the machine, the command line, and the time.

Every JSON file a command writes records :func:`provenance` under the key ``provenance``; a
CSV table gets a sidecar ``NAME.meta.json`` (:func:`write_sidecar`) with it. The settings that
produced a file are recorded beside it by its writer (the scenarios, the sweep's grid, the
benchmark's options).
"""

from __future__ import annotations

import platform
import shlex
import subprocess
import sys
import time
from functools import cache
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from ttwr_mj import __version__
from ttwr_mj.core.formats import FORMATS, check_format
from ttwr_mj.jobs.files import atomic_write_json

#: The libraries whose versions a result depends on (distribution names).
LIBRARIES = ("mujoco", "numpy", "scipy", "matplotlib", "mediapy", "imageio-ffmpeg",
             "pillow", "dask", "distributed")


def versions() -> dict[str, str]:
    """Versions of the package, Python and the numerical libraries, for results metadata."""
    import mujoco
    import scipy

    return {
        "ttwr_mj": __version__,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "mujoco": mujoco.__version__,
    }


def _installed(name: str) -> str | None:
    try:
        return version(name)
    except PackageNotFoundError:
        return None


@cache
def source() -> dict[str, Any]:
    """The git commit of the checkout the package runs from and whether it has uncommitted
    changes (``dirty``), or ``{"commit": None}`` for an installed package outside a checkout.
    """
    package = Path(__file__).resolve().parents[1]
    root = package.parents[1]
    if package.parent.name != "src" or not (root / "pyproject.toml").is_file():
        return {"commit": None, "dirty": None, "checkout": None}  # an installed package
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=root, capture_output=True,
                                text=True, timeout=10, check=True).stdout.strip()
        status = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "--",
                                 "src", "models", "scenarios", "pyproject.toml"],
                                cwd=root, capture_output=True, text=True, timeout=10,
                                check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return {"commit": None, "dirty": None, "checkout": None}
    return {"commit": commit, "dirty": bool(status.strip()), "checkout": str(root)}


def provenance(command: str | None = None) -> dict[str, Any]:
    """The provenance record of a results file (JSON-ready).

    ``command`` is the command line that made it (default: this process's ``sys.argv``).
    """
    return {
        "source": dict(source()),
        "versions": {**versions(), **{name: v for name in LIBRARIES
                                      if (v := _installed(name)) is not None}},
        "machine": {"system": platform.system(), "machine": platform.machine(),
                    "python": sys.version.split()[0]},
        "command": command if command is not None else shlex.join(sys.argv),
        "formats": dict(FORMATS),
        "date": time.strftime("%Y-%m-%d %H:%M:%S %Z"),
    }


def results_format(record: Any, where: str) -> int:
    """The results format of a JSON record this package wrote (its ``provenance`` record's
    ``formats``; none: version 1), if this code reads it, else ConfigError
    (:func:`ttwr_mj.core.formats.check_format`)."""
    made = record.get("provenance") if isinstance(record, dict) else None
    formats = made.get("formats") if isinstance(made, dict) else None
    return check_format("results", formats.get("results") if isinstance(formats, dict)
                        else None, where)


def sidecar_path(table: str | Path) -> Path:
    """The provenance sidecar of a CSV table: ``cases.csv`` -> ``cases.meta.json``."""
    table = Path(table)
    return table.with_name(f"{table.stem}.meta.json")


def write_sidecar(table: str | Path, command: str | None, settings: dict[str, Any]) -> None:
    """Write the sidecar of ``table``: the table's name, its columns, the settings that
    produced it and :func:`provenance`."""
    table = Path(table)
    with open(table, newline="") as fh:
        columns = fh.readline().strip().split(",")
    atomic_write_json(sidecar_path(table), {"table": table.name, "columns": columns,
                                            "settings": settings,
                                            "provenance": provenance(command)})
