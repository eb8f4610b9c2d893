"""Find the steering coefficient mu that keeps the trailer closest to the target curve.

Scans mu on the slip-free analytic plant (all cases in one vectorised run), refines the best
scan interval by bounded Brent, and prints "mu_opt = VALUE" on a line of its own, then the
trailer's error there and at the paper's value (where the paper gives one), on the engine
chosen (analytic, or MuJoCo to check the analytic optimum on the contact model). On a circle
it also prints the closed-form answer, mu = 1/2 (ttwr_mj.studies.optimal.circle_mu), which
exists for a link shorter than the circle's diameter (a < 2R). An optimum at the first or
last mu of the scan is flagged: the error may fall further outside the scanned interval.

--trailers N (N >= 2) pulls a train of N copies of the scenario's trailer and finds one gear
per hitch, the vector (mu_0 .. mu_{N-1}) that minimises the sum (--objective sum) or the
largest (max) of the trailers' errors: a bounded Nelder-Mead search on the slip-free plant
from the one-trailer optimum on every hitch (ttwr_mj.studies.optimal.optimal_gears), which
prints "mu_opt = V0 V1 ...", each trailer's error there, at mu = 0 and at 1/2, its iterations
and whether its simplex shrank to --xatol (a local optimum: docs/trains.md). --trailers 1 is
the one-trailer search above, unchanged.

Examples:
  ttwr-mj optimal-mu --scenario cycloid --link 0.4
  ttwr-mj optimal-mu --scenario polynomial --link 1 --metric jr --engine mujoco
  ttwr-mj optimal-mu --scenario circle --link 1 --settle 8.9
  ttwr-mj optimal-mu --scenario cycloid --trailers 3 --objective max
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace

import numpy as np
from tqdm import tqdm

from ttwr_mj.cli.args import (
    BOUNDARY_ERRORS,
    add_actuator_argument,
    name_option,
    preset_values,
    with_actuator,
)
from ttwr_mj.core.curves import Circle
from ttwr_mj.sim.config import PRESETS, load_scenario, preset
from ttwr_mj.sim.engines import check_scenario, get, names
from ttwr_mj.sim.run import run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.optimal import (
    GEARS_XATOL,
    METRICS,
    MU_BOUNDS,
    OBJECTIVES,
    TrainErrors,
    check_settle,
    check_trailers,
    circle_mu,
    optimal_gears,
    optimal_mu,
    trailer_error,
    trailer_error_at,
    with_gears,
)
from ttwr_mj.studies.paper.figures import paper_mu

UNITS = {"rms": "m", "jr": "m^2"}
#: Most mu of the coarse scan (its runs are one vectorised batch in memory).
MAX_SCAN = 1000


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", choices=list(PRESETS), default="cycloid",
                        help="paper scenario (default cycloid)")
    parser.add_argument("--config", metavar="FILE",
                        help="scenario file (TOML) instead of --scenario")
    parser.add_argument("--link", type=float,
                        help="link length a > 0 [m] (default: the scenario's: "
                             f"{preset_values('link_length')})")
    parser.add_argument("--metric", choices=METRICS, default="rms",
                        help="trailer error: RMS cross-track (default) or J_r of Eq. 38")
    parser.add_argument("--engine", choices=names(), default="analytic",
                        help="plant that evaluates the optimum and the paper's value")
    parser.add_argument("--settle", type=float, default=0.0,
                        help="tractor arc length [m], in [0, path length), before which the "
                             "error is not scored (default 0)")
    parser.add_argument("--scan", type=int, default=23,
                        help=f"number of mu of the coarse scan over {MU_BOUNDS}, 3 to "
                             f"{MAX_SCAN} (default %(default)s)")
    parser.add_argument("--trailers", type=int, default=1,
                        help="trailers of the train, each a copy of the scenario's, an integer "
                             ">= 1 (default 1: the one-trailer search)")
    parser.add_argument("--objective", choices=OBJECTIVES, default="sum",
                        help="with --trailers >= 2: the train's error, the sum of the "
                             "trailers' errors (default) or the largest")
    parser.add_argument("--xatol", type=float, default=GEARS_XATOL,
                        help="with --trailers >= 2: tolerance on each mu of the search, > 0 "
                             "(default %(default)s)")
    add_actuator_argument(parser)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    if not 3 <= args.scan <= MAX_SCAN:
        parser.error(f"--scan {args.scan} is out of range: must be an integer in [3, "
                     f"{MAX_SCAN}] (one vectorised run per mu)")
    try:
        sc = with_actuator(load_scenario(args.config) if args.config
                           else preset(args.scenario), args)
        if args.link is not None:
            sc = replace(sc, robot=replace(sc.robot, link_length=args.link))
        check_trailers(args.trailers)
        check_scenario(with_gears(sc, [sc.robot.mu] * args.trailers) if args.trailers > 1
                       else sc, args.engine)
        check_settle(sc, args.settle)
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
    if not args.xatol > 0.0:
        parser.error(f"--xatol {args.xatol!r} is out of range: must be > 0")
    link = sc.robot.link_length
    chord = isinstance(sc.path, Circle) and link < 2.0 * sc.path.radius
    if isinstance(sc.path, Circle) and not chord:
        print(f"note: a = {link:g} m >= 2R = {2.0 * sc.path.radius:.4g} m: no mu puts the "
              "trailer on the tractor's circle (the chord QP is at most the diameter); the "
              "scan finds the least error anyway", flush=True)
    bar = tqdm(desc="optimal-mu", unit="run", file=sys.stderr, disable=None, smoothing=0.1)
    try:
        with bar:  # the scan's runs, then the refinement's (as many as Brent needs)
            opt = optimal_mu(sc, args.metric, scan=np.linspace(*MU_BOUNDS, args.scan),
                             settle=args.settle, progress=bar.update)
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
    except ArithmeticError as exc:
        print(f"{parser.prog}: error: {exc}", file=sys.stderr)
        return 1
    if args.trailers > 1:
        return train_report(sc, opt.mu, args, parser)
    unit = UNITS[args.metric]
    print(f"scenario {sc.name}, a = {link:g} m, metric {args.metric}, "
          f"{opt.evaluations} refinement runs after a {len(opt.scan_mu)}-point scan")
    print(f"mu_opt = {opt.mu:.6g}")
    if opt.at_edge:
        print(f"  note: mu_opt is at the edge of the scan [{opt.scan_mu[0]:g}, "
              f"{opt.scan_mu[-1]:g}]: the error may fall further outside it, so this is only "
              "the best mu within the scan")
    print(f"  analytic error at mu_opt: {opt.error:.6g} {unit}")
    if not get(args.engine).capabilities.slip_free:
        err = trailer_error_at(sc, opt.mu, args.metric, args.engine, args.settle)
        print(f"  {args.engine} error at mu_opt: {err:.6g} {unit}")
    reference = paper_mu(sc.name, link)
    if reference is None:
        print(f"  the paper gives no best mu for {sc.name} at a = {link:g} m")
    else:
        err = trailer_error_at(sc, reference, args.metric, args.engine, args.settle)
        text = f"{err:.6g} {unit}" if np.isfinite(err) else "none (the run did not end ok)"
        print(f"  {args.engine} error at the paper's mu = {reference:g}: {text}")
    if chord:
        print(f"  closed form on a circle (a < 2R): mu = {circle_mu(sc.path.radius, link)}")
    elif isinstance(sc.path, Circle):
        print("  closed form on a circle: none for a >= 2R")
    return 0


def train_report(sc: Scenario, start: float, args: argparse.Namespace,
                 parser: argparse.ArgumentParser) -> int:
    """Search the gears of a train of ``args.trailers`` from the one-trailer optimum
    ``start`` on every hitch, and print them (module notes)."""
    n, unit = args.trailers, UNITS[args.metric]
    bar = tqdm(desc="optimal-gears", unit="run", file=sys.stderr, disable=None)
    with bar:
        errors = TrainErrors(sc, args.metric, args.settle, progress=bar.update)
        try:
            opt = optimal_gears(errors, [start] * n, args.objective, xatol=args.xatol)
        except ArithmeticError as exc:
            print(f"{parser.prog}: error: {exc}", file=sys.stderr)
            return 1
        fixed = {m: errors([m] * n) for m in (0.0, 0.5)}
    print(f"scenario {sc.name}, {n} trailers of a = {sc.robot.link_length:g} m, metric "
          f"{args.metric}, objective {args.objective}: {opt.iterations} Nelder-Mead "
          f"iterations, {opt.evaluations} runs from mu = {start:.6g} on every hitch")
    print("mu_opt = " + " ".join(f"{m:.6g}" for m in opt.mu))
    print(f"  {'converged' if opt.converged else 'NOT converged (its budget of runs ran out)'}"
          f": the last simplex within {opt.spread:.3g} of mu_opt on every hitch (xatol "
          f"{opt.xatol:g}); a local optimum near the start")
    if any(opt.at_bound):
        print(f"  note: the gears of hitches {[k for k, b in enumerate(opt.at_bound) if b]} "
              f"are at the bounds {MU_BOUNDS}: the error may fall further outside them")
    print(f"  analytic {args.objective} error at mu_opt: {opt.error:.6g} {unit}")
    rows = {"mu_opt": opt.errors, "mu = 0": fixed[0.0], "mu = 1/2": fixed[0.5]}
    if not get(args.engine).capabilities.slip_free:
        train = with_gears(sc, opt.mu)
        traj = run_scenario(train, args.engine)
        rows[f"{args.engine} at mu_opt"] = tuple(
            trailer_error(train.path, traj, args.metric, args.settle, k) for k in range(n))
    for name, values in rows.items():
        print(f"  trailers' errors at {name}: " + " ".join(f"{e:.6g}" for e in values)
              + f" {unit}")
    if isinstance(sc.path, Circle) and sc.robot.link_length < 2.0 * sc.path.radius:
        print("  closed form on a circle (a < 2R): mu = 1/2 on every hitch (docs/model.md "
              "section 10)")
    return 0
