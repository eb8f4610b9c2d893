"""Run one scenario on one plant and write its trajectory, metrics and a path plot.

Writes OUT/trajectory.csv (t, x, y, theta, x0, y0, theta0, phi, beta, v, omega, s, T_r,
T_l (commanded), the wheel spins, T_r_applied, T_l_applied (what the drives delivered), plus
contact columns on MuJoCo), OUT/trajectory.json (parameters, settings, versions, status and
its regime), OUT/summary.json (cross-track errors, J_r, ...) and OUT/path.png, and prints the
metrics. OUT defaults to runs/simulate/SCENARIO-ENGINE (git-ignored); a folder holding an
earlier simulate run is replaced whole, one holding other files is refused. A run expected
to last more than 500 000 control periods (until its speed target reaches the end of the
path, e.g. with a tiny --speed-scale) says so before it starts and shows its progress.

The status is a physical regime (ok, slipped, lost, stalled, incomplete, jackknifed, tipped: exit 0)
or a failure (diverged: exit 1). Metrics of a run that ended short of the path's end are
marked with the fraction of the path it covered.

Example: ttwr-mj simulate --engine analytic --scenario cycloid --mu 0.8
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from scipy.optimize import brentq
from tqdm import tqdm

from ttwr_mj.cli.args import RUNS, add_scenario_arguments, output_folder, scenario_from_args
from ttwr_mj.core.metrics import path_metrics
from ttwr_mj.core.trajectory import FAILURES
from ttwr_mj.jobs.files import atomic_write_json, atomic_write_text
from ttwr_mj.output.figures import path_figure, save_figure, scenario_title
from ttwr_mj.output.tables import metrics_text
from ttwr_mj.sim.provenance import provenance
from ttwr_mj.sim.run import run_scenario
from ttwr_mj.sim.scenario import Scenario

#: The files of a simulate run (its output folder holds these and nothing else).
FILES = ("trajectory.csv", "trajectory.json", "summary.json", "path.png")
#: Expected control periods above which a run is announced and shows a progress bar (10^6
#: control periods take about a minute on the analytic plant on one core).
LONG_RUN_PERIODS = 500_000


def configure(parser: argparse.ArgumentParser) -> None:
    add_scenario_arguments(parser)
    parser.add_argument("--out", help=f"output folder (default {RUNS}/simulate/SCENARIO-ENGINE)")


def expected_time(scenario: Scenario) -> float:
    """Simulated time [s] a run is expected to last: until its speed target s~(t) reaches the
    end of the path L (found on a grid of 2000 steps, then by Brent's method), at most the
    time limit t_end / speed_scale."""
    speed, length = scenario.speed_target, scenario.path.length
    t = np.linspace(0.0, scenario.duration, 2001)
    past = [i for i, ti in enumerate(t) if speed(ti)[2] >= length]
    if not past:
        return scenario.duration
    if past[0] == 0:
        return 0.0
    return float(brentq(lambda x: speed(x)[2] - length, t[past[0] - 1], t[past[0]]))


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    scenario = scenario_from_args(args, parser, args.engine)
    folder = output_folder(args.out, RUNS / "simulate" / f"{scenario.name}-{args.engine}",
                           FILES)
    out = folder.path
    expected = expected_time(scenario)
    periods = expected / scenario.control_period
    bar = None
    if periods > LONG_RUN_PERIODS:
        print(f"{parser.prog}: a long run: about {expected:.6g} s of simulated time, until "
              f"the speed target reaches the end of the path ({periods:.3g} control periods "
              f"of {scenario.control_period * 1e3:g} ms; at most t_end / speed_scale = "
              f"{scenario.duration:.6g} s); this takes minutes or more. Ctrl-C stops it.",
              file=sys.stderr, flush=True)
        bar = tqdm(total=scenario.duration, unit="s", unit_scale=True, desc="simulated",
                   file=sys.stderr, smoothing=0.05)
    try:
        traj = run_scenario(scenario, args.engine,
                            progress=None if bar is None else
                            lambda t: bar.update(min(t, bar.total) - bar.n))
    finally:
        if bar is not None:
            bar.close()
    traj.meta["provenance"] = provenance(args.command_line)
    traj.save(out, atomic_write_text)
    regime = traj.meta["regime"]
    metrics = path_metrics(scenario.path, traj, scenario.speed_target)
    atomic_write_json(out / "summary.json", {"engine": args.engine,
                                             "scenario": scenario.describe(),
                                             "metrics": metrics, "message": traj.message,
                                             "regime": regime,
                                             "provenance": traj.meta["provenance"]})
    figure = path_figure(scenario.path, {args.engine: traj}, scenario_title(scenario,
                                                                            [args.engine]))
    save_figure(figure, out / "path.png")
    folder.finish()
    driver = "" if scenario.controller_class is None else \
        f", controller {scenario.controller_class.source}"
    end = f": {traj.message}" if traj.message else ""
    print(f"{scenario.name} on {args.engine} ({scenario.actuator} actuators{driver}): status "
          f"{traj.status}{end}")
    if not regime["complete"]:
        print(f"  [run ended early: {100.0 * regime['path_covered']:.1f} % of the path "
              "covered; these metrics are of that part only]")
    print(metrics_text({k: v for k, v in metrics.items() if k != "status"}))
    print(f"  wrote {out}/")
    return 1 if traj.status in FAILURES else 0
