"""The main job: the paper's three scenarios (cycloid, polynomial, circle) on the slip-free
analytic plant and on the MuJoCo plant, driven by the same controller, and compared.

``--engine analytic tyre`` compares the tyre plant instead (the default pair is
:func:`ttwr_mj.studies.validation.default_engines`). Writes OUT/summary.json (per scenario:
each plant's metrics under its engine's name, their deviation, the largest lateral slip and
gear residual), summary.md
(the table), <scenario>_paths.png (target and each plant's paths) and <scenario>_slip.png
(slip and gear residual over time), and prints the table. Exits 1 when a run failed
(diverged; a physical regime such as slipped or lost is a result). OUT defaults to
runs/validate (git-ignored); a folder holding an earlier validate run is replaced whole, one
holding other files is refused. The six runs go to one worker process per core (``--workers``),
with the same files as one by one (``--workers 1``).

Examples:
  ttwr-mj validate --scenario circle --engine analytic
  ttwr-mj validate --engine analytic tyre
"""

from __future__ import annotations

import argparse

from ttwr_mj.cli.args import (
    BOUNDARY_ERRORS,
    RUNS,
    add_actuator_argument,
    output_folder,
    with_actuator,
)
from ttwr_mj.core.trajectory import FAILURES
from ttwr_mj.jobs.pool import check_workers
from ttwr_mj.sim.config import PRESETS, load_scenario, preset
from ttwr_mj.sim.engines import check_scenario, names
from ttwr_mj.studies.validation import FILES, default_engines, summary_markdown, validate


def configure(parser: argparse.ArgumentParser) -> None:
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--scenario", nargs="+", choices=list(PRESETS), default=list(PRESETS),
                       help="scenarios to run (default: all three)")
    which.add_argument("--config", nargs="+", metavar="FILE",
                       help="scenario files (TOML) to validate instead of the presets")
    parser.add_argument("--engine", nargs="+", choices=names(), default=default_engines(),
                        help="plants (default: the slip-free plant and the first with "
                             f"contacts, {' '.join(default_engines())}: the pair whose "
                             "deviation the summary gives)")
    parser.add_argument("--out", help=f"output folder (default {RUNS / 'validate'})")
    parser.add_argument("--workers", type=int,
                        help="worker processes of the runs (default: all cores; 1: one by "
                             "one in this process)")
    add_actuator_argument(parser)


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    try:
        scenarios = [with_actuator(sc, args) for sc in (
            [load_scenario(f) for f in args.config] if args.config
            else [preset(name) for name in args.scenario])]
        for scenario in scenarios:
            for engine in args.engine:
                check_scenario(scenario, engine)
        workers = check_workers(args.workers)
    except BOUNDARY_ERRORS as exc:
        parser.error(str(exc))
    folder = output_folder(args.out, RUNS / "validate", FILES)
    summary = validate(scenarios, args.engine, folder.path, command=args.command_line,
                       workers=workers)
    folder.finish()
    print(summary_markdown(summary))
    print(f"wrote {folder.path}/")
    bad = [n for n, e in summary.items() for eng in args.engine
           if e[eng]["status"] in FAILURES]
    return 1 if bad else 0
