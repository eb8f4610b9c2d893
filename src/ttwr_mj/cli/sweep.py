"""Friction x speed sweep on MuJoCo: where the slip-free regime of Assumption 1 ends, beside a
first-principles Coulomb estimate of where it should end.

Each case runs one paper scenario at one speed scale and one ground friction coefficient on the
MuJoCo plant (batched with the other frictions of its scenario and speed scale) and compares
it with its analytic twin (the same scenario on the slip-free plant). Writes, under --out:
cases/<key>.json (one file per case, written atomically; git-ignored), cases.csv (one row per
case), onset.json (measured and predicted onset per scenario and speed scale), summary.md,
slip_<scenario>.png and heatmap.png. OUT defaults to runs/friction (git-ignored); a folder
holding an earlier sweep is replaced whole (its case files too, except those this sweep
resumes from), one holding other files is refused. An interrupted sweep (Ctrl-C, or a
killed process: its workers exit with it) continues with --resume.

A LIST is comma-separated values (0.05,0.1,1) or START:STOP:N: N values from START to STOP,
log-spaced for --friction and --patch-friction, linearly spaced for --speed-scale.

--patch-friction sweeps the friction of the ground patches of scenario files that have them
([[ground.patches]], e.g. scenarios/ice-patch.toml) instead of the floor's: every patch gets
each value, the floor keeps the scenario's friction (or --friction), and the onset is the
patches'. Runs use the scenarios' drives (motor by default; --actuator ideal for the paper's
unlimited torques).

--trailers N sweeps a train (N copies of the scenario's trailer; a scenario file's
[[trailers]] without it): every wheel of the train counts for the slip and every trailer
against its twin's path for the regime, and the Coulomb estimate uses every wheel's load
(``mu_required_<body>`` per axle in cases.csv's metrics; docs/model.md, section 12).

Example: ttwr-mj sweep --scenario circle --friction 0.01:1.5:8 --speed-scale 1,2
"""

from __future__ import annotations

import argparse
import json
from dataclasses import replace

from ttwr_mj.cli.args import (
    BOUNDARY_ERRORS,
    RUNS,
    add_actuator_argument,
    add_parameter_arguments,
    add_runner_arguments,
    interrupted,
    name_option,
    output_folder,
    parse_grid,
)
from ttwr_mj.jobs.cases import case_path
from ttwr_mj.sim.config import PRESETS
from ttwr_mj.studies import friction
from ttwr_mj.studies.ensemble import MEMBERS, check_members
from ttwr_mj.studies.friction.cases import (
    DEFAULT_FRICTIONS,
    DEFAULT_SPEED_SCALES,
    FRICTION_SWEEP,
    friction_configs,
)
from ttwr_mj.studies.friction.report import onset_table


def configure(parser: argparse.ArgumentParser) -> None:
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--scenario", nargs="+", default=list(PRESETS), metavar="S",
                       help=f"paper scenarios: {', '.join(PRESETS)} (default all)")
    which.add_argument("--config", nargs="+", metavar="FILE",
                       help="scenario files (TOML) to sweep instead of --scenario")
    parser.add_argument("--friction", metavar="LIST",
                        help="ground friction coefficients >= 1e-5; START:STOP:N is "
                             "log-spaced (default 18 values log-spaced from 0.01 to 1.5; with "
                             "--patch-friction: each scenario's own)")
    parser.add_argument("--patch-friction", metavar="LIST",
                        help="sweep the ground patches' friction instead (scenario files with "
                             "[[ground.patches]]); START:STOP:N is log-spaced")
    parser.add_argument("--speed-scale", default=",".join(f"{k:g}" for k in DEFAULT_SPEED_SCALES),
                        metavar="LIST",
                        help="speed scales > 0 (same path, kappa times faster); START:STOP:N "
                             "is linearly spaced (default 0.5,1,2,3)")
    add_parameter_arguments(parser, "each scenario's")
    parser.add_argument("--out", help=f"output folder (default {RUNS / 'friction'})")
    add_runner_arguments(parser, batch=FRICTION_SWEEP.batch_size,
                         batch_help="most cases per MuJoCo batch (default %(default)s)")
    add_actuator_argument(parser)
    parser.add_argument("--members", type=int, default=MEMBERS, metavar="K",
                        help="runs from perturbed starts (1 mm, 1 mrad) of every case past "
                             "the onset: its statuses' probabilities (default %(default)s: a "
                             "difference of 0.3 detected with power 0.8)")
    parser.add_argument("--trailers", type=int, metavar="N",
                        help="sweep a train of N trailers: N copies of each scenario's "
                             "trailer (--mu and --link set every one); a scenario file's "
                             "[[trailers]] are its train without this option (default: the "
                             "scenario's own)")
    parser.add_argument("--no-refine", action="store_true",
                        help="skip locating each onset to 2 %% in friction (extra runs "
                             "inside its bracket)")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        patch = (None if args.patch_friction is None
                 else parse_grid(args.patch_friction, "--patch-friction", log=True))
        frictions = (parse_grid(args.friction, "--friction", log=True)
                     if args.friction is not None
                     else None if patch is not None else list(DEFAULT_FRICTIONS))
        speeds = parse_grid(args.speed_scale, "--speed-scale", log=False)
        configs = friction_configs(args.config or args.scenario, frictions, speeds, mu=args.mu,
                                   link=args.link, t_end=args.t_end, actuator=args.actuator,
                                   patch_frictions=patch, controller=args.controller,
                                   controller_limit=args.controller_limit,
                                   trailers=args.trailers)
        members = check_members(args.members, "--members")
        sweep = replace(FRICTION_SWEEP, batch_size=args.batch)
        folder = output_folder(args.out, RUNS / "friction", friction.FILES)
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
    try:
        records, ran = friction.run_study(sweep, configs, folder.path, members=members,
                                          refine=not args.no_refine, workers=args.workers,
                                          scheduler=args.scheduler, resume=args.resume)
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
    except KeyboardInterrupt:
        return interrupted(parser, args, folder)
    out = folder.path
    names = list(dict.fromkeys(c["scenario"] for c in configs))
    onset = friction.write(out, records, names, args.command_line)
    folder.finish(keep=[case_path(out, r["key"]) for r in records])
    print(f"{len(configs)} cases on the grid, {len(records)} runs with the onsets' "
          f"refinement and the ensembles: {ran} run, {len(records) - ran} already finished")
    print(onset_table(onset))
    failed = [r for r in records if r["status"] in ("error", "timeout")]
    for rec in failed:
        where = {k: rec["config"][k] for k in ("scenario", "friction", "patch_friction",
                                                "speed_scale")}
        print(f"  {rec['status']}: {json.dumps(where)} {rec['message']}")
    print(f"wrote {out}/")
    return 1 if failed else 0
