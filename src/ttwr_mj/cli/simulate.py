"""Run one scenario on one plant and write its trajectory, metrics and a path plot.

Writes OUT/trajectory.csv (t, x, y, theta, x0, y0, theta0, phi, beta, v, omega, s, T_r,
T_l (commanded), the wheel spins, T_r_applied, T_l_applied (what the drives delivered), plus
contact columns on MuJoCo), OUT/trajectory.json (parameters, settings, versions, status and
its regime), OUT/summary.json (cross-track errors, J_r, ...) and OUT/path.png.

The status is a physical regime (ok, slipped, lost, stalled, incomplete, singular: exit 0)
or a failure (diverged: exit 1). Metrics of a run that ended short of the path's end are
marked with the fraction of the path it covered.

Example: ttwr-mj simulate --engine analytic --scenario cycloid --mu 0.8
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ttwr_mj.cli.args import RESULTS, add_scenario_arguments, scenario_from_args
from ttwr_mj.core.files import atomic_write_json
from ttwr_mj.core.metrics import path_metrics
from ttwr_mj.core.trajectory import FAILURES
from ttwr_mj.output.figures import path_figure, save_figure
from ttwr_mj.sim.run import run_scenario


def configure(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument("--out", help="output folder (default results/simulate/SCENARIO-ENGINE)")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    scenario = scenario_from_args(args, parser)
    out = Path(args.out) if args.out else RESULTS / "simulate" / f"{scenario.name}-{args.engine}"
    traj = run_scenario(scenario, args.engine)
    traj.save(out)
    regime = traj.meta["regime"]
    summary = {"engine": args.engine, "scenario": scenario.describe(),
               "metrics": path_metrics(scenario.path, traj, scenario.speed_target),
               "message": traj.message, "regime": regime}
    atomic_write_json(out / "summary.json", summary)
    title = f"{scenario.name}, {args.engine}, a = {scenario.robot.link_length} m, " \
            f"mu = {scenario.robot.mu}"
    save_figure(path_figure(scenario.path, {args.engine: traj}, title), out / "path.png")
    m = summary["metrics"]
    driver = "" if scenario.controller_class is None else \
        f", controller {scenario.controller_class.source}"
    print(f"{scenario.name} on {args.engine} ({scenario.actuator} actuators{driver}): status "
          f"{traj.status} {traj.message}")
    partial = "" if regime["complete"] else (
        f" [run ended early: {100.0 * regime['path_covered']:.1f} % of the path covered; "
        "these metrics are of that part only]")
    print(f"  tractor cross-track max {m['tractor']['cross_track_max_m']:.3g} m, "
          f"trailer max {m['trailer']['cross_track_max_m']:.3g} m, J_r {m['trailer']['J_r']}"
          f"{partial}")
    print(f"  wrote {out}/")
    return 1 if traj.status in FAILURES else 0
