"""Run one scenario on one plant and write its trajectory, metrics and a path plot.

Writes OUT/trajectory.csv (t, x, y, theta, x0, y0, theta0, phi, beta, v, omega, s, T_r,
T_l, plus contact columns on MuJoCo), OUT/trajectory.json (parameters, settings, versions,
status), OUT/summary.json (cross-track errors, J_r, ...) and OUT/path.png.

Example: ttwr-mj simulate --engine analytic --scenario cycloid --mu 0.8
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ttwr_mj.cli.args import RESULTS, add_scenario_arguments, scenario_from_args
from ttwr_mj.core.files import atomic_write_json
from ttwr_mj.core.metrics import path_metrics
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
    summary = {"engine": args.engine, "scenario": scenario.describe(),
               "metrics": path_metrics(scenario.path, traj, scenario.speed_target),
               "message": traj.message}
    atomic_write_json(out / "summary.json", summary)
    title = f"{scenario.name}, {args.engine}, a = {scenario.robot.link_length} m, " \
            f"mu = {scenario.robot.mu}"
    save_figure(path_figure(scenario.path, {args.engine: traj}, title), out / "path.png")
    m = summary["metrics"]
    print(f"{scenario.name} on {args.engine}: status {traj.status} {traj.message}")
    print(f"  tractor cross-track max {m['tractor']['cross_track_max_m']:.3g} m, "
          f"trailer max {m['trailer']['cross_track_max_m']:.3g} m, J_r {m['trailer']['J_r']}")
    print(f"  wrote {out}/")
    return 0 if traj.status == "ok" else 1
