"""The tyre-force plant against the slip-free plant (docs/tyre.md): the deviation of its paths
at friction 1 at the published tyre stiffnesses, its convergence as the tyres stiffen, its
onsets against the Coulomb estimate and the steady cornering check on the circle.

Each preset runs on the slip-free plant and on the tyre plant at the soft end, the defaults
and the stiff end of the published stiffness range (the whole runs, one batch); then at the
stiff end and --stiffer multiples of it (both stiffnesses scaled together) on the first
--ladder-t-end seconds, for the slope of log deviation against log C (about -1) with its
interval; then the tyre plant's onset (--points frictions, --rounds rounds). Writes, under
--out: summary.json (every number, with the provenance), summary.md (the tables) and
convergence.png (log deviation against log C, the slope -1 guide). OUT defaults to runs/tyre
(git-ignored); a folder holding an earlier tyre study is replaced whole, one holding other
files is refused.

Example: ttwr-mj tyre --scenario cycloid --stiffer 3,10 --t-end 2
"""

from __future__ import annotations

import argparse
from dataclasses import replace

from ttwr_mj.cli.args import (
    BOUNDARY_ERRORS,
    RUNS,
    name_option,
    output_folder,
    parse_grid,
    parse_positive,
)
from ttwr_mj.sim.config import PRESETS, preset
from ttwr_mj.studies import tyre
from ttwr_mj.studies.tyre.report import summary_markdown


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", nargs="+", choices=list(PRESETS), default=list(PRESETS),
                        help="paper scenarios (default all three; the cornering check needs "
                             "the circle)")
    parser.add_argument("--stiffer", default=",".join(f"{m:g}" for m in tyre.STIFFER),
                        metavar="LIST",
                        help="the ladder's multiples of the stiff end of the published range, "
                             f"two or more, each in (1, {tyre.MAX_STIFFER:g}] (default "
                             "%(default)s)")
    parser.add_argument("--ladder-t-end", type=parse_positive, default=tyre.LADDER_T_END,
                        metavar="S", help="the ladder's runs [s] (default %(default)s)")
    parser.add_argument("--t-end", type=parse_positive, metavar="S",
                        help="cut every run at S seconds (default: the presets' own)")
    parser.add_argument("--points", type=int, default=8,
                        help="frictions of each round of the onset's bracket (default "
                             "%(default)s)")
    parser.add_argument("--rounds", type=int, default=2,
                        help="rounds of the onset's bracket (default %(default)s)")
    parser.add_argument("--out", help=f"output folder (default {RUNS / 'tyre'})")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        multiples = tyre.check_stiffer(parse_grid(args.stiffer, "--stiffer", log=True))
        scenarios = [preset(name) for name in args.scenario]
        if args.t_end is not None:
            scenarios = [replace(sc, t_end=args.t_end) for sc in scenarios]
        folder = output_folder(args.out, RUNS / "tyre", tyre.FILES)
        study = tyre.run_study(scenarios, multiples, ladder_t_end=args.ladder_t_end,
                               points=args.points, rounds=args.rounds, progress=True)
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
    summary = tyre.write(folder.path, study, args.command_line)
    folder.finish()
    print(summary_markdown(summary))
    print(f"wrote {folder.path}/")
    return 0
