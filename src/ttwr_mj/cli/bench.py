"""Benchmarks of the testbed; writes OUT (default runs/bench.json, git-ignored; the committed
results/bench.json only with --out results/bench.json), merged with the keys of an earlier
benchmark record there (a figure no benchmark measures any more moves into its history:
ttwr_mj.bench.report).

Measures the analytic closed loop, the MuJoCo stepping rate raw and in closed loop, the
vectorised analytic grid of Fig. 7, batched sweeps, the model-mismatch Monte Carlo,
rendering and the cost of a control period against the number of trailers. Every ratio in
the file is formed from numbers measured in the same run.

Example: ttwr-mj bench --quick --out /tmp/bench.json
"""

from __future__ import annotations

import argparse
from collections.abc import Iterator
from typing import Any

from ttwr_mj import bench
from ttwr_mj.bench import report
from ttwr_mj.cli.args import RUNS
from ttwr_mj.jobs.files import check_file


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--quick", action="store_true", help="smoke-sized measurements")
    parser.add_argument("--only", nargs="+", choices=list(bench.registry()),
                        help="run only these")
    parser.add_argument("--out", default=str(RUNS / "bench.json"),
                        help="output JSON (default %(default)s)")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    benches = bench.registry()
    out = check_file(args.out, f"--out {args.out}", ".json")

    def measured() -> Iterator[tuple[str, dict[str, Any]]]:
        for name in args.only or benches:
            print(f"[bench] {name} ...", flush=True)
            figures = benches[name](args.quick)
            for key, value in figures.items():
                print(f"  {key} = {value:.4g}" if isinstance(value, float)
                      else f"  {key} = {value}")
            yield name, figures

    report.write(out, f"--out {out}", report.header(args.quick, args.command_line), measured())
    print(f"wrote {out}")
    return 0
