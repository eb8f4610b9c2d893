"""Trains: the paper's robot pulling N copies of its trailer, on the slip-free plant.

Writes OUT/gears.json (for each preset and N = 2, 3: the gears of every hitch that minimise
the sum and the largest of the trailers' cross-track RMS, found by a bounded Nelder-Mead
search from the best of the one-trailer optimum, 0 and 1/2 on every hitch, with its
iterations and convergence; whether 1/2 stays optimal per hitch; the errors at the optimum,
at mu = 0 and at 1/2), OUT/offsets.json and OUT/offsets.png (the last trailer's offset
against N = 1 .. 5 at mu = 0, at 1/2 and at the optimum), then OUT/onset.json and
OUT/onset.png (where trains break: the onset friction of N = 1, 2, 3 trailers on each preset
on MuJoCo, bracketed by bisection, and the regime just below it;
ttwr_mj.studies.trains.onset). docs/trains.md tells the methods.
OUT defaults to runs/trains (git-ignored); a folder holding an earlier run is replaced whole,
one holding other files is refused.

Example: ttwr-mj trains --out /tmp/trains
"""

from __future__ import annotations

import argparse
import time

from ttwr_mj.cli.args import RUNS, output_folder
from ttwr_mj.jobs.cases import SweepError
from ttwr_mj.jobs.pool import check_workers
from ttwr_mj.studies.trains import gears, onset


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", help=f"output folder (default {RUNS / 'trains'})")
    parser.add_argument("--quick", action="store_true",
                        help="one preset, the train of two, coarse searches (a check that "
                             "the command runs, not results)")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes, an integer >= 1 (default: all cores)")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        workers = check_workers(args.workers)
    except SweepError as exc:
        parser.error(str(exc))
    folder = output_folder(args.out, RUNS / "trains", (*gears.FILES, *onset.FILES))
    start = time.perf_counter()
    record = gears.write(folder.path, args.command_line, quick=args.quick, workers=workers)
    onsets = onset.measure(folder.path, quick=args.quick, workers=workers,
                           command=args.command_line)
    folder.finish()
    for v in record["verdicts"]:
        half = v["half_optimal"]
        print(f"{v['scenario']}, {v['trailers']} trailers, {v['objective']}: "
              + ("no start kept the train on the path" if half is None else
                 "1/2 optimal on hitches "
                 f"{[k for k, h in enumerate(half) if h]} of {len(half)}"))
    for e in onsets["cases"]:
        below = e["post_onset"]
        print(f"{e['scenario']}, {e['trailers']} trailers: "
              + (f"the slip-free twin is {e['twin_status']}: no friction onset"
                 if e["limit"] == "slip-free" else
                 f"onset in {e['bracket']} (Coulomb {e['predicted']:.3g})"
                 + (f", {below['status']} below it" if below else "")))
    print(f"wrote {folder.path}/ in {time.perf_counter() - start:.0f} s")
    return 0
