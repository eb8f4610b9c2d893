"""Compare the paper's controller with the position-feedback baseline on the paper's paths,
on both plants, on the bare floor and across an ice patch.

The baseline is Kanayama's pose-tracking law with PI velocity loops
(ttwr_mj.core.tracking.PoseTracker, docs/controllers.md). --controller FILE.py:ClassName adds
yours as a third controller, named by its class, in every case. Writes OUT/runs.json and runs.csv
(tractor and trailer cross-track RMS and max, torque RMS, status, whether the tractor came
back to the path after a slip), OUT/REPORT.md and OUT/cross_track.png. OUT defaults to
runs/controllers (git-ignored); a folder holding an earlier comparison is replaced whole, one
holding other files is refused.

Example: ttwr-mj controllers --out /tmp/controllers
"""

from __future__ import annotations

import argparse

from ttwr_mj.cli.args import BOUNDARY_ERRORS, RUNS, output_folder
from ttwr_mj.sim.config import PRESETS
from ttwr_mj.studies import controllers


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", nargs="+", choices=list(PRESETS), default=list(PRESETS),
                        help="paper paths (default all)")
    parser.add_argument("--t-end", type=float,
                        help="time limit [s] of every run (default each scenario's)")
    parser.add_argument("--controller", metavar="SPEC",
                        help="your controller, FILE.py:ClassName or module:ClassName (a class "
                             "with reset(scenario) and __call__(obs) -> (T_r, T_l), "
                             "docs/controllers.md): a third controller in the comparison "
                             "(default: the paper's and the baseline only)")
    parser.add_argument("--out", help=f"output folder (default {RUNS / 'controllers'})")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    if args.t_end is not None and not args.t_end > 0.0:
        parser.error(f"--t-end {args.t_end!r} is out of range: must be > 0")
    try:
        compared = controllers.with_user(args.controller)
    except BOUNDARY_ERRORS as exc:
        parser.error(str(exc))
    folder = output_folder(args.out, RUNS / "controllers", controllers.FILES)
    rows, _ = controllers.write(folder.path, args.command_line, args.scenario,
                                t_end=args.t_end, controllers=compared)
    folder.finish()
    print(controllers.report_markdown(rows, controllers.verdicts(rows), args.command_line))
    print(f"wrote {folder.path}/")
    return 1 if any(r["status"] in ("diverged", "error", "timeout") for r in rows) else 0
