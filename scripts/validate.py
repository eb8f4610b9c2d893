"""The main job: the paper's three scenarios (cycloid, polynomial, circle) on the slip-free
analytic plant and on the MuJoCo plant, driven by the same controller, and compared.

Writes ``results/validate/summary.json`` (per scenario: each plant's metrics under
``analytic`` and ``mujoco``, their deviation, the largest lateral slip and gear residual),
``summary.md`` (the table), ``<scenario>_paths.png`` (target, analytic and MuJoCo paths) and
``<scenario>_slip.png`` (slip and gear residual over time), and prints the table.

Example: python scripts/validate.py --scenario circle --engine analytic
"""

from __future__ import annotations

import argparse
import sys

from ttwr_mj.cli import BOUNDARY_ERRORS, RESULTS
from ttwr_mj.config import load_scenario
from ttwr_mj.scenario import PRESETS, preset
from ttwr_mj.simulate import ENGINES
from ttwr_mj.validation import summary_markdown, validate


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--scenario", nargs="+", choices=list(PRESETS), default=list(PRESETS),
                        help="scenarios to run (default: all three)")
    parser.add_argument("--config", nargs="+", metavar="FILE",
                        help="scenario files (TOML) to validate instead of the presets")
    parser.add_argument("--engine", nargs="+", choices=ENGINES, default=list(ENGINES),
                        help="plants (default: both)")
    parser.add_argument("--out", default=str(RESULTS / "validate"), help="output folder")
    args = parser.parse_args(argv)
    try:
        scenarios = ([load_scenario(f) for f in args.config] if args.config
                     else [preset(name) for name in args.scenario])
    except BOUNDARY_ERRORS as exc:
        parser.error(str(exc))
    summary = validate(scenarios, args.engine, args.out)
    print(summary_markdown(summary))
    print(f"wrote {args.out}/")
    bad = [n for n, e in summary.items() for eng in args.engine if e[eng]["status"] != "ok"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
