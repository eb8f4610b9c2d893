"""Figures of the paper's reproduction (fig3.png ... fig9.png), drawn from the figure data
of :mod:`ttwr_mj.studies.paper.figures`; MuJoCo runs dashed."""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING, Any

import numpy as np

from ttwr_mj.output.figures import ENGINE_STYLE, pyplot

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure


def _target(ax: Axes, xy: Mapping[str, list[float]]) -> None:
    ax.plot(xy["x"], xy["y"], color="0.6", lw=4, alpha=0.5, label="target")


def _finish(ax: Axes, title: str) -> None:
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="best")
    ax.set_title(title, fontsize=9)


def stop_reason(run: Mapping[str, Any]) -> str | None:
    """Why a run stopped early, for a plot (``diverged at t = 0.78 s: the robot left the
    ground``), or None for a run that ended ok."""
    if run["status"] == "ok":
        return None
    cause = run.get("message", "").split(" at t")[0]
    return f"{run['status']} at t = {run['t'][-1]:.2f} s" + (f": {cause}" if cause else "")


def draw_tracking(data: Mapping[str, Any], number: int) -> Figure:
    """Fig. 3/4: yaw-rate and speed errors over time and the tractor paths; a run that
    stopped early ends in a cross, and the panels say why."""
    fig, axes = pyplot().subplots(1, 3, figsize=(15, 4.2))
    colors = {"dynamic": "C3", "static": "C0"}
    _target(axes[2], data["path"])
    stopped = []
    for engine, runs in data["runs"].items():
        for target, run in runs.items():
            style, label = ENGINE_STYLE[engine], f"{target} ({engine})"
            axes[0].plot(run["t"], run["yaw_error"], style, color=colors[target], lw=1,
                         label=label)
            axes[1].plot(run["t"], run["speed_error"], style, color=colors[target], lw=1,
                         label=label)
            axes[2].plot(run["tractor"]["x"], run["tractor"]["y"], style,
                         color=colors[target], lw=1.2, label=f"tractor, {label}")
            reason = stop_reason(run)
            if reason is not None:
                stopped.append(f"x: {label} {reason}")
                for ax, (x, y) in zip(axes, (
                        (run["t"][-1], run["yaw_error"][-1]),
                        (run["t"][-1], run["speed_error"][-1]),
                        (run["tractor"]["x"][-1], run["tractor"]["y"][-1])), strict=True):
                    ax.plot([x], [y], "x", color=colors[target], ms=8, mew=2)
    if stopped:
        fig.text(0.01, -0.02, "Stopped early: " + "; ".join(stopped), fontsize=8,
                 va="top", wrap=True)
    for ax, ylabel in zip(axes[:2], ("omega - k(s~) v~ [rad/s]", "v - v~ [m/s]"), strict=True):
        ax.set_xlabel("t [s]")
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    axes[0].set_title(f"(a) yaw-rate error, {data['disturbance']}", fontsize=9)
    axes[1].set_title(f"(b) tangential speed error, {data['disturbance']}", fontsize=9)
    _finish(axes[2], f"(c) tractor paths, {data['disturbance']}")
    fig.suptitle(f"Fig. {number}: dynamic (Eq. 36) vs static (Eq. 35) target under "
                 f"{data['disturbance']} (Eq. 37)")
    return fig


def draw_trailer_paths(data: Mapping[str, Any], number: int) -> Figure:
    fig, ax = pyplot().subplots(figsize=(8, 5))
    _target(ax, data["path"])
    for engine, runs in data["runs"].items():
        for k, (mu, run) in enumerate(runs.items()):
            ax.plot(run["trailer"]["x"], run["trailer"]["y"], ENGINE_STYLE[engine],
                    color=f"C{k}", lw=1.2,
                    label=f"trailer, mu = {mu} ({engine}), RMS {100 * run['trailer_rms_m']:.2g} cm")
    _finish(ax, f"Fig. {number}: trailer paths on the cycloid, a = {data['link_m']:g} m")
    return fig


def draw_jr_grid(data: Mapping[str, Any]) -> Figure:
    fig, ax = pyplot().subplots(figsize=(8, 5.5))
    mus, links = np.array(data["mus"]), np.array(data["links_m"])
    jr = np.array([[np.nan if v is None else v for v in row] for row in data["jr_m2"]])
    levels = np.arange(np.floor(np.nanmin(np.log10(jr))), np.ceil(np.nanmax(np.log10(jr))) + 0.01,
                       0.5)
    cs = ax.contourf(mus, links, np.log10(jr), levels=levels, cmap="viridis")
    ax.contour(mus, links, np.log10(jr), levels=levels, colors="k", linewidths=0.3)
    fig.colorbar(cs, ax=ax, label="log10 J_r [m^2]")
    ax.plot(data["best_mu_jr_m2"], links, "w.-", lw=1, label="grid optimum per a (our J_r)")
    ax.plot(data["best_mu_jr_paper_window_m2"], links, "m:", lw=1,
            label="grid optimum, paper's window")
    ax.plot([r["mu_opt"] for r in data["refined"]], [r["link_m"] for r in data["refined"]],
            "r*", ms=10, label="optimal_mu (refined)")
    ax.plot([-5.6], [0.4], "rx", ms=10, mew=2, label="paper's best, a = 0.4 m")
    ax.set_xlabel("mu")
    ax.set_ylabel("a [m]")
    ax.legend(fontsize=7, loc="lower left")
    ax.set_title("Fig. 7: J_r (Eq. 38) of the trailer on the cycloid", fontsize=10)
    return fig


def draw_polynomial(data: Mapping[str, Any]) -> Figure:
    fig, axes = pyplot().subplots(1, 3, figsize=(16, 4.5))
    scan = data["scan"]
    for key, label in (("jr_m2", "J_r, our window"), ("jr_paper_window_m2", "J_r, paper's window")):
        axes[0].semilogy(scan["mus"], [np.nan if v is None else v for v in scan[key]], ".-",
                         label=label)
    opt = data["optimum"]
    axes[0].axvline(opt["mu_opt"], color="r", lw=1, label=f"optimal_mu {opt['mu_opt']:.3g}")
    axes[0].axvline(0.6, color="k", ls=":", lw=1, label="paper: 0.6")
    axes[0].set_xlabel("mu")
    axes[0].set_ylabel("J_r [m^2]")
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    axes[0].set_title("(a) J_r vs mu, a = 1 m", fontsize=9)
    for ax, labels, title in ((axes[1], ("0",), "(b) mu = 0"),
                              (axes[2], ("opt", "paper"), "(c) optimum and paper's 0.6")):
        _target(ax, data["path"])
        for engine, runs in data["runs"].items():
            for k, label in enumerate(labels):
                run = runs[label]
                style = ENGINE_STYLE[engine]
                name = f"mu = {run['mu']:.3g} ({engine})"
                ax.plot(run["tractor"]["x"], run["tractor"]["y"], style, color=f"C{2 * k}",
                        lw=1, label=f"tractor, {name}")
                ax.plot(run["trailer"]["x"], run["trailer"]["y"], style, color=f"C{2 * k + 1}",
                        lw=1, label=f"trailer, {name}")
        _finish(ax, title)
    fig.suptitle("Fig. 8: polynomial y = 0.3 x^2 - 0.02 x^3")
    return fig


def draw_circle(data: Mapping[str, Any]) -> Figure:
    fig, axes = pyplot().subplots(1, 2, figsize=(11, 5))
    for ax, (mu, panel) in zip(axes, (("0", "(a)"), ("0.5", "(b)")), strict=True):
        _target(ax, data["path"])
        for engine, runs in data["runs"].items():
            run = runs[mu]
            style = ENGINE_STYLE[engine]
            c = run["circle"]
            ax.plot(run["tractor"]["x"], run["tractor"]["y"], style, color="C0", lw=1,
                    label=f"tractor ({engine}), R = {c['tractor_radius_m']:.4g} m")
            ax.plot(run["trailer"]["x"], run["trailer"]["y"], style, color="C3", lw=1,
                    label=f"trailer ({engine}), R0 = {c['trailer_radius_m']:.4g} m")
        closed = data["closed_form"][mu]["trailer_radius_m"]
        _finish(ax, f"{panel} mu = {mu}: closed-form R0 = {closed:.4g} m")
    fig.suptitle(f"Fig. 9: circle of radius {data['radius_m']:.4g} m, a = {data['link_m']:g} m")
    return fig


def draw(name: str, data: Mapping[str, Any]) -> Figure | None:
    """The figure of ``name`` from its data (None for data without a figure)."""
    if name in ("fig3", "fig4"):
        return draw_tracking(data, int(name[-1]))
    if name in ("fig5", "fig6"):
        return draw_trailer_paths(data, int(name[-1]))
    return {"fig7": draw_jr_grid, "fig8": draw_polynomial,
            "fig9": draw_circle}.get(name, lambda _: None)(data)
