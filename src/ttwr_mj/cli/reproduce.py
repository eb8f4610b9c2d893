"""Reproduce the paper's Fig. 3-9 on the analytic plant (and MuJoCo beside it where the MuJoCo
plant works) and judge each of the paper's claims.

The analytic and MuJoCo columns use the paper's ideal torque sources; with --actuator motor
(the default) a third column runs MuJoCo with the default DC-motor drives, --actuator ideal
leaves it out.

Writes into OUT (default runs/paper/, git-ignored): fig3.png ... fig9.png, the data behind
each figure as fig3.json ... fig9.json (and checks.json: initial hitch angle scan),
meta.json (versions, engines, MuJoCo status, timings) and REPRODUCTION.md, generated from
the JSON data: one row per claim with the paper's value, ours and the verdict, and the
checks made before calling anything a disagreement. A folder holding an earlier
reproduction is replaced whole (with --only or --replot the other figures' data in it are
kept and used); one holding other files is refused.

Examples:
  ttwr-mj reproduce                  # everything (MuJoCo if it works)
  ttwr-mj reproduce --no-mujoco      # analytic only
  ttwr-mj reproduce --only fig7      # recompute Fig. 7, reuse the other JSON
  ttwr-mj reproduce --replot         # redraw figures and REPRODUCTION.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ttwr_mj.cli.args import RUNS, add_actuator_argument, output_folder
from ttwr_mj.studies import paper


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, help=f"output folder (default {RUNS / 'paper'})")
    parser.add_argument("--no-mujoco", action="store_true", help="analytic plant only")
    what = parser.add_mutually_exclusive_group()
    what.add_argument("--only", nargs="+", choices=paper.FIGURES,
                      help="recompute only these; the others are read from OUT")
    what.add_argument("--replot", action="store_true",
                      help="recompute nothing: redraw and rewrite REPRODUCTION.md from OUT")
    add_actuator_argument(parser, controller=False)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    folder = output_folder(args.out, RUNS / "paper", paper.FILES)
    out = folder.path
    if args.replot and not (out / "meta.json").exists():
        parser.error(f"--replot needs {out / 'meta.json'}: run without --replot first")
    rows = paper.reproduce(out, command=args.command_line, mujoco=not args.no_mujoco,
                           motor=args.actuator != "ideal", only=args.only, replot=args.replot,
                           log=lambda line: print(line, flush=True))
    if not (args.only or args.replot):  # a whole reproduction replaces the folder's set
        folder.finish()
    for row in rows:
        print(f"  [{row['verdict']}] {row['source']}: {row['claim']} -> {row['analytic']}")
    print(f"wrote {out}/")
    return 0
