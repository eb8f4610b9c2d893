"""Figures of the results (matplotlib with the Agg backend; no window needed).

matplotlib is imported at the first figure (:func:`pyplot`), not with this module: a process
that runs simulations and makes no figure, such as a sweep's worker, never pays for it
(``docs/choices.md``, "What a process imports").
"""

from __future__ import annotations

import io
from collections.abc import Mapping, Sequence
from functools import cache
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING

import numpy as np

from ttwr_mj.core.curves import Curve
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.jobs.files import atomic_write_bytes
from ttwr_mj.sim.engines import get
from ttwr_mj.sim.scenario import Scenario

if TYPE_CHECKING:
    from matplotlib.figure import Figure

ENGINE_STYLE = {"analytic": "-", "mujoco": "--", "mujoco_motor": ":"}


@cache
def pyplot() -> ModuleType:
    """``matplotlib.pyplot`` on the Agg backend (no window needed), imported and set up at
    the first call: every figure of the package is made through it."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot

    return matplotlib.pyplot


def save_figure(fig: Figure, file: str | Path) -> None:
    """Write a figure as PNG atomically and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    pyplot().close(fig)
    atomic_write_bytes(file, buf.getvalue())


def scenario_title(scenario: Scenario, engines: Sequence[str]) -> str:
    """A plot title naming the run: scenario, plants, link, mu, target, disturbance, the
    speed scale where it is not 1 and the ground friction where a plant with contacts runs."""
    robot = scenario.robot
    friction = f", friction {scenario.ground.friction:g}" \
        if any(get(e).capabilities.contacts for e in engines) else ""
    speed = f", speed x{scenario.speed_scale:g}" if scenario.speed_scale != 1.0 else ""
    return (f"{scenario.name} ({', '.join(engines)}): a = {robot.link_length:g} m, "
            f"mu = {robot.mu:g}, {scenario.target} target, disturbance "
            f"{scenario.disturbance}{speed}{friction}")


def path_figure(path: Curve, runs: Mapping[str, Trajectory], title: str = "") -> Figure:
    """Target curve and the tractor (P) and trailer (Q) paths of each run, equal axes."""
    fig, ax = pyplot().subplots(figsize=(7, 5))
    _, xy = path.sample(ds=max(path.length / 4000, 1e-3))
    ax.plot(xy[:, 0], xy[:, 1], color="0.6", lw=4, alpha=0.5, label="target")
    for label, traj in runs.items():
        style = ENGINE_STYLE.get(label, "-")
        ax.plot(traj["x"], traj["y"], style, color="C0", lw=1.3, label=f"tractor P ({label})")
        ax.plot(traj["x0"], traj["y0"], style, color="C3", lw=1.3, label=f"trailer Q ({label})")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best")
    ax.set_title(title)
    return fig


def time_series_figure(
    traj: Trajectory, columns: Sequence[Sequence[str]], ylabels: Sequence[str], title: str = "",
    log: Sequence[bool] | None = None,
) -> Figure:
    """One panel per group of columns against time."""
    fig, axes = pyplot().subplots(len(columns), 1, figsize=(7, 2.2 * len(columns)), sharex=True,
                                  squeeze=False)
    for i, (group, ylabel) in enumerate(zip(columns, ylabels, strict=True)):
        ax = axes[i, 0]
        for col in group:
            values = np.abs(traj[col]) if log and log[i] else traj[col]
            ax.plot(traj["t"], values, lw=1, label=col)
        if log and log[i]:
            ax.set_yscale("log")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[-1, 0].set_xlabel("t [s]")
    axes[0, 0].set_title(title)
    return fig
