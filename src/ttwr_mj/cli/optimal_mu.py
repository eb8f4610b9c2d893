"""Find the steering coefficient mu that keeps the trailer closest to the target curve.

Scans mu on the slip-free analytic plant (all cases in one vectorised run), refines the best
scan interval by bounded Brent, and prints "mu_opt = VALUE" on a line of its own, then the
trailer's error there and at the paper's value (where the paper gives one), on the engine
chosen (analytic, or MuJoCo to check the analytic optimum on the contact model). On a circle
it also prints the closed-form answer, mu = 1/2 (ttwr_mj.studies.optimal.circle_mu).

Examples:
  ttwr-mj optimal-mu --scenario cycloid --link 0.4
  ttwr-mj optimal-mu --scenario polynomial --link 1 --metric jr --engine mujoco
  ttwr-mj optimal-mu --scenario circle --link 1 --settle 8.9
"""

from __future__ import annotations

import argparse
from dataclasses import replace

import numpy as np

from ttwr_mj.cli.args import BOUNDARY_ERRORS, add_actuator_argument, with_actuator
from ttwr_mj.core.curves import Circle
from ttwr_mj.sim.config import PRESETS, load_scenario, preset
from ttwr_mj.sim.run import ENGINES
from ttwr_mj.studies.optimal import METRICS, MU_BOUNDS, circle_mu, optimal_mu, trailer_error_at
from ttwr_mj.studies.paper.figures import paper_mu

UNITS = {"rms": "m", "jr": "m^2"}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", choices=list(PRESETS), default="cycloid",
                        help="paper scenario (default cycloid)")
    parser.add_argument("--config", metavar="FILE",
                        help="scenario file (TOML) instead of --scenario")
    parser.add_argument("--link", type=float,
                        help="link length a > 0 [m] (default: the scenario's)")
    parser.add_argument("--metric", choices=METRICS, default="rms",
                        help="trailer error: RMS cross-track (default) or J_r of Eq. 38")
    parser.add_argument("--engine", choices=ENGINES, default="analytic",
                        help="plant that evaluates the optimum and the paper's value")
    parser.add_argument("--settle", type=float, default=0.0,
                        help="tractor arc length [m] before which the error is not scored")
    parser.add_argument("--scan", type=int, default=23,
                        help=f"number of mu of the coarse scan over {MU_BOUNDS} (>= 3)")
    add_actuator_argument(parser)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    if args.scan < 3:
        parser.error(f"--scan {args.scan} must be >= 3")
    if args.settle < 0.0:
        parser.error(f"--settle {args.settle} must be >= 0")
    try:
        sc = with_actuator(load_scenario(args.config) if args.config
                           else preset(args.scenario), args)
        if args.link is not None:
            sc = replace(sc, robot=replace(sc.robot, link_length=args.link))
        opt = optimal_mu(sc, args.metric, scan=np.linspace(*MU_BOUNDS, args.scan),
                         settle=args.settle)
    except BOUNDARY_ERRORS as exc:
        parser.error(str(exc))
    unit = UNITS[args.metric]
    link = sc.robot.link_length
    print(f"scenario {sc.name}, a = {link:g} m, metric {args.metric}, "
          f"{opt.evaluations} refinement runs after a {len(opt.scan_mu)}-point scan")
    print(f"mu_opt = {opt.mu:.6g}")
    print(f"  analytic error at mu_opt: {opt.error:.6g} {unit}")
    if args.engine != "analytic":
        err = trailer_error_at(sc, opt.mu, args.metric, args.engine, args.settle)
        print(f"  {args.engine} error at mu_opt: {err:.6g} {unit}")
    reference = paper_mu(sc.name, link)
    if reference is None:
        print(f"  the paper gives no best mu for {sc.name} at a = {link:g} m")
    else:
        err = trailer_error_at(sc, reference, args.metric, args.engine, args.settle)
        print(f"  {args.engine} error at the paper's mu = {reference:g}: {err:.6g} {unit}")
    if isinstance(sc.path, Circle):
        print(f"  closed form on a circle (a < 2R): mu = {circle_mu(sc.path.radius, link)}")
    return 0
