"""Regenerate the committed results/: every command that writes a folder or file of it, in
turn, with the options it was made with, each recording its own provenance (the commit, the
versions, its command line).

For the exact versions the committed results were made with, install with
constraints/results.txt first (README). The benchmarks run last and want a quiet machine.
Mutation testing is not part of it (docs/testing.md: python .ci/mutation.py).

Examples:
  ttwr-mj regenerate                       # everything into results/ (about half an hour)
  ttwr-mj regenerate --only validate paper  # those steps only
  ttwr-mj regenerate --skip bench
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

#: The steps, in order: name -> the command (its arguments after ``ttwr-mj``), with the
#: results folder ``{out}`` to fill in.
STEPS: dict[str, tuple[str, ...]] = {
    "validate": ("validate", "--out", "{out}/validate"),
    "paper": ("reproduce", "--out", "{out}/paper"),
    "friction": ("sweep", "--out", "{out}/friction"),
    "ice-patch": ("sweep", "--config", "scenarios/ice-patch.toml", "--patch-friction",
                  "0.01:1:8", "--speed-scale", "1", "--out", "{out}/ice-patch"),
    "mismatch-cycloid-analytic": ("monte-carlo", "--scenario", "cycloid", "--engine",
                                  "analytic", "--cases", "64",
                                  "--out", "{out}/mismatch/cycloid-analytic"),
    "mismatch-polynomial-analytic": ("monte-carlo", "--scenario", "polynomial", "--engine",
                                     "analytic", "--cases", "64",
                                     "--out", "{out}/mismatch/polynomial-analytic"),
    "mismatch-cycloid-mujoco": ("monte-carlo", "--scenario", "cycloid", "--cases", "32",
                                "--out", "{out}/mismatch/cycloid-mujoco"),
    "mismatch-polynomial-mujoco": ("monte-carlo", "--scenario", "polynomial", "--cases", "32",
                                   "--out", "{out}/mismatch/polynomial-mujoco"),
    "controllers": ("controllers", "--out", "{out}/controllers"),
    "video": ("render", "--scenario", "circle", "--duration", "20",
              "--out", "{out}/videos/circle-follow.mp4"),
    "video-montage": ("render", "--scenario", "circle", "--duration", "20",
                      "--montage-friction", "1.0,0.05,0.02,0.01", "--width", "320",
                      "--height", "240", "--out", "{out}/videos/circle-follow-montage.mp4"),
    "bench": ("bench", "--out", "{out}/bench.json"),
}


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="the results folder (default %(default)s)")
    parser.add_argument("--only", nargs="+", choices=list(STEPS), metavar="STEP",
                        help=f"run only these steps ({', '.join(STEPS)})")
    parser.add_argument("--skip", nargs="+", choices=list(STEPS), metavar="STEP", default=(),
                        help="leave these steps out")


def commands(out: Path, only: list[str] | None = None,
             skip: tuple[str, ...] | list[str] = ()) -> list[tuple[str, list[str]]]:
    """(step, arguments) of each step to run, in order."""
    return [(name, [a.format(out=out) for a in args]) for name, args in STEPS.items()
            if (only is None or name in only) and name not in skip]


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from ttwr_mj.cli import main

    steps = commands(args.out, args.only, args.skip)
    if not steps:
        parser.error("--only and --skip leave no step to run")
    failed = []
    for k, (name, argv) in enumerate(steps, start=1):
        print(f"[regenerate {k}/{len(steps)}] {name}: ttwr-mj {' '.join(argv)}", flush=True)
        start = time.perf_counter()
        status = main(argv)
        print(f"[regenerate {k}/{len(steps)}] {name}: exit {status} in "
              f"{time.perf_counter() - start:.0f} s", flush=True)
        if status not in (0, 1):  # 1: some run ended in a failure, a result of its own
            failed.append(name)
    if failed:
        print(f"ttwr-mj regenerate: these steps did not run: {', '.join(failed)}")
        return 2
    return 0
