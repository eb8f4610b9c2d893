"""Benchmarks of the testbed; writes ``results/bench.json`` (merged with earlier keys).

Measures the analytic closed loop, the MuJoCo stepping rate raw and in closed loop, the
vectorised analytic grid of Fig. 7, batched sweeps and rendering, as far as they exist. Every
ratio in the file is formed from numbers measured in the same run.

Example: python scripts/bench.py --quick
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: the render benchmark

from ttwr_mj.bench import machine, registry
from ttwr_mj.cli import RESULTS
from ttwr_mj.io import atomic_write_json
from ttwr_mj.simulate import versions


def main(argv: list[str] | None = None) -> int:
    benches = registry()
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="smoke-sized measurements")
    parser.add_argument("--only", nargs="+", choices=list(benches), help="run only these")
    parser.add_argument("--out", default=str(RESULTS / "bench.json"), help="output JSON")
    args = parser.parse_args(argv)
    try:
        with open(args.out) as fh:
            results = json.load(fh)
    except (FileNotFoundError, json.JSONDecodeError):
        results = {}
    results.update({"quick": args.quick, "machine": machine(), "versions": versions(),
                    "date": time.strftime("%Y-%m-%d %H:%M:%S")})
    for name in args.only or benches:
        print(f"[bench] {name} ...", flush=True)
        measured = benches[name](args.quick)
        for key, value in measured.items():
            print(f"  {key} = {value:.4g}" if isinstance(value, float) else f"  {key} = {value}")
        results.update(measured)
    atomic_write_json(args.out, results)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
