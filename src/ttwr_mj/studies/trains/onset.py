"""Where trains break: the onset friction of a train of N = 1, 2, 3 trailers on each preset on
MuJoCo, the regime just below it, and the Coulomb estimate of every axle.

Call :func:`measure` (``measure(Path("out"))``; ``quick=True`` for a smoke test of seconds);
it writes ``onset.json`` and ``onset.png`` into the folder and returns the JSON object. The
``ttwr-mj trains`` command calls it.

compute (:func:`train_onset`, one preset and train; :func:`run_study`, all of them on a
process pool) -> verdicts (:func:`holds`, the bracket of the bisection) -> figure
(:func:`onset_figure`); :func:`write` puts them in a folder.

Method
------
A train of N trailers is the preset with N - 1 copies of its trailer hitched behind
(:func:`ttwr_mj.studies.friction.cases.case_scenario` with ``trailers``: the friction
sweep's cases) with the paper's ideal torque sources (:data:`ACTUATOR`), driven by the
paper's controller with the train's torque map (``docs/model.md`` section 9). Its slip-free
twin (the analytic engine, recorded every control period)
gives the Coulomb estimate of every axle (:func:`ttwr_mj.core.coulomb.chain_estimate`, every
wheel's static load) and the path every trailer is judged against. A run at ground friction
f *holds* when its regime (:func:`ttwr_mj.core.regime.judge`, every wheel of the train for
the slip and every trailer against its twin's path) is one of
:data:`~ttwr_mj.studies.friction.onset.SLIP_FREE_STATUSES`: it rolled, or t_end cut it
short while it rolled. The onset is bracketed by bisection in log f between
:data:`LOW` and :data:`HIGH` (the friction sweep's range): ``BISECTIONS`` halvings narrow a
bracket of ratio 150 to 150^(1/2^k) (k = 5: 17 %). The *post-onset* regime is that of the
bracket's lower end, the largest friction that broke: the run there (with the body whose
wheels slid fastest) and an ensemble of :data:`MEMBERS` runs from perturbed starts
(:func:`post_onset`), whose status probabilities carry their Wilson intervals. A train whose
slip-free twin does not hold (it jackknifed, or lost the path) has no friction onset: it is
run at :data:`HIGH` only, and its entry says ``limit = "slip-free"``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ttwr_mj.core.coulomb import chain_estimate
from ttwr_mj.core.regime import contact_wheels, jackknifed_hitch, slip_speeds
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.jobs.files import atomic_write_json
from ttwr_mj.jobs.pool import check_workers, open_executor
from ttwr_mj.output.figures import pyplot, save_figure
from ttwr_mj.sim.engines import ANALYTIC, MUJOCO
from ttwr_mj.sim.engines import get as get_engine
from ttwr_mj.sim.provenance import provenance
from ttwr_mj.sim.run import run_batch, run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.ensemble import perturbation, status_probabilities
from ttwr_mj.studies.friction.cases import case_scenario
from ttwr_mj.studies.friction.onset import SLIP_FREE_STATUSES

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = ["BISECTIONS", "HIGH", "LOW", "MEMBERS", "PRESET_NAMES", "TRAINS", "holds", "measure",
           "post_onset", "run_study", "train_onset", "write"]

#: The presets and the trains measured.
PRESET_NAMES = ("cycloid", "polynomial", "circle")
TRAINS = (1, 2, 3)
#: The friction range of the bisection: the ends of the friction sweep's default grid.
LOW, HIGH = 0.01, 1.5
#: Halvings of the bracket in log friction (ratio 150^(1/32) = 1.17 after 5).
BISECTIONS = 5
#: Members of the post-onset ensemble of each train (at the bracket's lower end, the largest
#: friction that broke): a difference of 0.48 in a status probability detected with power
#: 0.8 (:func:`ttwr_mj.studies.ensemble.members_for`), as the cross-validation's.
MEMBERS = 16
#: The quick run (tests): the circle with two trailers, 1 s of it, one halving, 2 members.
QUICK = {"presets": ("circle",), "trains": (2,), "t_end": 1.0, "bisections": 1,
         "members": 2}
#: The torque sources: the paper's ideal ones, as the gears' study (the presets' drives cannot
#: pull two trailers through the cycloid: docs/model.md, section 9), so that what ends a
#: train is friction, not its drives.
ACTUATOR = "ideal"
#: The files :func:`write` writes.
FILES = ("onset.json", "onset.png")


def holds(traj: Trajectory) -> bool:
    """Whether a run stayed slip-free: its judged status is ``ok`` or ``incomplete``."""
    return traj.status in SLIP_FREE_STATUSES


def _run(scenario: Scenario, twin: Trajectory) -> dict[str, Any]:
    """One MuJoCo run of ``scenario`` judged against ``twin``: its status, message, the
    hitch it jackknifed at, the fastest slip and the body whose wheels slid fastest."""
    [traj] = run_batch([scenario], MUJOCO.name, twin=twin)
    speeds = slip_speeds(traj)
    wheels = contact_wheels(traj)
    top = int(np.argmax(speeds.max(axis=0))) if speeds is not None and len(traj) else None
    return {"friction": scenario.ground.friction, "status": str(traj.status),
            "message": traj.message, "holds": holds(traj),
            "jackknifed_hitch": jackknifed_hitch(traj),
            "slip_speed_max_mps": None if top is None else float(speeds.max()),
            "slipping_body": None if top is None else wheels[top].rsplit("_", 1)[0],
            "path_covered": traj.meta["regime"]["path_covered"]}


def post_onset(preset: str, trailers: int, scenario: Scenario, twin: Trajectory,
               members: int) -> dict[str, Any]:
    """The ensemble of ``members`` runs of ``scenario`` (a train past its onset) from
    perturbed starts (:func:`ttwr_mj.studies.ensemble.perturbation`, seeded by the train's
    identity and the member; member 0 is the unperturbed run), each judged against
    ``twin``: the probability of each status with its Wilson interval, and each member's
    status."""
    identity = {"scenario": preset, "trailers": trailers,
                "friction": scenario.ground.friction}
    offsets = [perturbation(identity, k) for k in range(members)]
    trajs = run_batch([scenario] * members, MUJOCO.name, twin=twin, offsets=offsets)
    statuses = [str(t.status) for t in trajs]
    return {"friction": scenario.ground.friction, "members": members,
            "probabilities": status_probabilities(statuses), "statuses": statuses}


def train_onset(preset: str, trailers: int, *, t_end: float | None = None,
                bisections: int = BISECTIONS, members: int = MEMBERS) -> dict[str, Any]:
    """The onset of one train: ``preset`` with ``trailers`` trailers (see the module notes),
    JSON-ready: the twin's status, the Coulomb estimate per axle, every run (in the order
    made), the bracket [lo, hi] (None where the range does not bracket it), its geometric
    mean ``measured`` and the post-onset run."""
    def scenario(friction: float) -> Scenario:
        return replace(case_scenario(preset, friction, 1.0, t_end=t_end, trailers=trailers),
                       actuator=ACTUATOR)

    high = scenario(HIGH)
    twin = run_scenario(replace(high, record_period=high.control_period), ANALYTIC.name)
    estimate = chain_estimate(high.topology, twin, get_engine(MUJOCO.name).static_loads(high),
                              high.ground.patches)
    entry: dict[str, Any] = {
        "scenario": preset, "trailers": trailers, "t_end": high.t_end,
        "twin_status": str(twin.status), "twin_message": twin.message,
        "twin_jackknifed_hitch": jackknifed_hitch(twin),
        "predicted": estimate.mu_required, "predicted_wheel": estimate.wheel,
        "predicted_axles": dict(estimate.axles or {}), "runs": []}
    runs = entry["runs"]
    runs.append(_run(high, twin))
    lo = hi = None
    if not holds(twin):
        entry["limit"] = "slip-free"
    elif runs[0]["holds"]:
        entry["limit"] = "friction"
        hi = HIGH
        runs.append(_run(scenario(LOW), twin))
        if not runs[-1]["holds"]:
            lo = LOW
            for _ in range(bisections):
                mid = float(f"{math.sqrt(lo * hi):.6g}")
                runs.append(_run(scenario(mid), twin))
                lo, hi = (lo, mid) if runs[-1]["holds"] else (mid, hi)
    else:
        entry["limit"] = "friction"  # breaks even at the top of the range
        lo = HIGH
    entry["bracket"] = [lo, hi]
    entry["measured"] = math.sqrt(lo * hi) if lo is not None and hi is not None else None
    entry["ratio"] = (None if entry["measured"] is None or not estimate.mu_required > 0
                      else entry["measured"] / estimate.mu_required)
    below = [r for r in runs if lo is not None and r["friction"] == lo]
    entry["post_onset"] = below[0] if below else None
    entry["post_onset_ensemble"] = (post_onset(preset, trailers, scenario(lo), twin, members)
                                    if below else None)
    return entry


def run_study(presets: Sequence[str] = PRESET_NAMES, trains: Sequence[int] = TRAINS, *,
              t_end: float | None = None, bisections: int = BISECTIONS,
              members: int = MEMBERS, workers: int | None = None) -> list[dict[str, Any]]:
    """:func:`train_onset` of every (preset, train), preset-major, on ``workers`` processes
    (default all cores; jobs of :mod:`ttwr_mj.jobs.pool`)."""
    jobs = [(p, n) for p in presets for n in trains]
    executor = open_executor(min(check_workers(workers), len(jobs)), None, preload=[__name__])
    finished = False
    try:
        futures = [executor.submit(_onset_job, p, n, t_end, bisections, members)
                   for p, n in jobs]
        out = [f.result() for f in futures]
        finished = True
    finally:
        executor.close(abort=not finished)
    return out


def _onset_job(preset: str, trailers: int, t_end: float | None, bisections: int,
               members: int) -> dict[str, Any]:
    return train_onset(preset, trailers, t_end=t_end, bisections=bisections, members=members)


def _likeliest(ensemble: dict[str, Any] | None) -> str:
    """The post-onset ensemble's likeliest status with its probability and interval."""
    if ensemble is None:
        return "holds"
    status, prob = max(ensemble["probabilities"].items(), key=lambda kv: kv[1]["p"])
    low, high = prob["ci"]
    return f"{status} {prob['p']:.2f} [{low:.2f}, {high:.2f}]"


def onset_figure(cases: Sequence[dict[str, Any]]) -> Figure:
    """Per preset, the measured onset bracket against the train's length N (bars, their
    geometric mean marked) beside the Coulomb estimate (crosses), each point labelled with
    the post-onset status (or the slip-free twin's, where it does not hold)."""
    presets = list(dict.fromkeys(c["scenario"] for c in cases))
    fig, axes = pyplot().subplots(1, len(presets), figsize=(4.2 * len(presets), 3.8), squeeze=False,
                                  sharey=True)
    for ax, name in zip(axes[0], presets, strict=True):
        mine = [c for c in cases if c["scenario"] == name]
        for c in mine:
            n = c["trailers"]
            lo, hi = c["bracket"]
            if lo is not None and hi is not None:
                ax.plot([n, n], [lo, hi], color="C0", lw=4, alpha=0.5)
                ax.plot(n, c["measured"], "o", color="C0")
            elif lo is not None:
                ax.plot(n, lo, "^", color="C0")
            elif hi is not None:
                ax.plot(n, hi, "v", color="C0")
            ax.plot(n + 0.08, c["predicted"], "x", color="C3")
            label = (f"twin {c['twin_status']}" if c["limit"] == "slip-free"
                     else _likeliest(c["post_onset_ensemble"]))
            y = c["measured"] or lo or hi or c["predicted"]
            ax.annotate(label, (n, y), textcoords="offset points", xytext=(6, 6), fontsize=8)
        ax.set_xticks([c["trailers"] for c in mine])
        ax.set_xlim(0.5, max(c["trailers"] for c in mine) + 0.7)
        ax.set_yscale("log")
        ax.set_xlabel("trailers N")
        ax.set_title(name)
        ax.grid(True, which="both", alpha=0.3)
    axes[0][0].set_ylabel("ground friction")
    axes[0][0].plot([], [], color="C0", lw=4, alpha=0.5, label="measured onset (bracket)")
    axes[0][0].plot([], [], "x", color="C3", label="Coulomb estimate")
    axes[0][0].legend(fontsize=8, loc="lower left")
    fig.suptitle("Onset of slip on MuJoCo against the train's length (post-onset ensemble's "
                 "likeliest status, 95 % interval)")
    fig.tight_layout()
    return fig


def write(out: str | Path, cases: Sequence[dict[str, Any]], command: str,
          settings: dict[str, Any]) -> dict[str, Any]:
    """Write ``onset.json`` (the cases, the method's settings, provenance) and ``onset.png``
    into ``out``; return the JSON object."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    record = {"criterion": "a run holds when its judged status is ok or incomplete (every "
                           "wheel of the train for the slip, every trailer against its "
                           "slip-free twin's path); the onset is bracketed by bisection in "
                           "log friction",
              "settings": settings, "cases": list(cases), "provenance": provenance(command)}
    atomic_write_json(out / "onset.json", record)
    save_figure(onset_figure(cases), out / "onset.png")
    return record


def measure(out: str | Path, quick: bool = False, *, workers: int | None = None,
            command: str = "ttwr-mj trains") -> dict[str, Any]:
    """Measure the onsets of :data:`TRAINS` on :data:`PRESET_NAMES` (``quick``: those of
    :data:`QUICK`, seconds) and :func:`write` them into ``out``; return the JSON object."""
    settings = {"presets": PRESET_NAMES, "trains": TRAINS, "t_end": None,
                "bisections": BISECTIONS, "members": MEMBERS, **(QUICK if quick else {}),
                "frictions": [LOW, HIGH], "speed_scale": 1.0, "engine": MUJOCO.name,
                "actuator": ACTUATOR}
    cases = run_study(settings["presets"], settings["trains"], t_end=settings["t_end"],
                      bisections=settings["bisections"], members=settings["members"],
                      workers=workers)
    return write(out, cases, command, {**settings, "presets": list(settings["presets"]),
                                       "trains": list(settings["trains"])})
