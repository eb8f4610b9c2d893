"""Benchmarks of the testbed; writes results/bench.json (merged with earlier keys).

Measures the analytic closed loop, the MuJoCo stepping rate raw and in closed loop, the
vectorised analytic grid of Fig. 7, batched sweeps, the model-mismatch Monte Carlo and
rendering. Every ratio in the file is
formed from numbers measured in the same run.

Example: ttwr-mj bench --quick --out /tmp/bench.json
"""

from __future__ import annotations

import argparse
import json
import time

from ttwr_mj import bench
from ttwr_mj.cli.args import RESULTS
from ttwr_mj.core.files import atomic_write_json
from ttwr_mj.sim.run import versions


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="smoke-sized measurements")
    parser.add_argument("--only", nargs="+", choices=list(bench.registry()),
                        help="run only these")
    parser.add_argument("--out", default=str(RESULTS / "bench.json"),
                        help="output JSON (default %(default)s)")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    benches = bench.registry()
    try:
        with open(args.out) as fh:
            results = json.load(fh)
    except (FileNotFoundError, json.JSONDecodeError):
        results = {}
    results.update({"quick": args.quick, "machine": bench.machine(), "versions": versions(),
                    "date": time.strftime("%Y-%m-%d %H:%M:%S"), "command": args.command_line})
    for name in args.only or benches:
        print(f"[bench] {name} ...", flush=True)
        measured = benches[name](args.quick)
        for key, value in measured.items():
            print(f"  {key} = {value:.4g}" if isinstance(value, float) else f"  {key} = {value}")
        results.update(measured)
    atomic_write_json(args.out, results)
    print(f"wrote {args.out}")
    return 0
