"""Model-mismatch Monte Carlo: how the paper's controller, which keeps the nominal model,
tracks on plants whose parameters are drawn around the nominal ones.

The plant's masses, inertias, wheel radius, track, link length and gear (mu), and on MuJoCo
the tractor's centre of mass and the friction, are drawn from their spreads (defaults: masses
+-20 %, inertias +-30 %, wheel radius and track +-2 %, link length +-1 cm, mu +-0.02, centre
of mass up to 3 cm off P along each axis, friction in [0.3, 1.0]; docs/monte-carlo.md) by a
scrambled Sobol' sequence, and every case runs on the batched plants. The cases and, unless
--no-sensitivity, Saltelli's design for the Sobol' indices (N (d + 2) runs for d sampled
parameters) go through the crash-safe sweep runner; then (--oat, default: the 3 parameters
the indices rank first) N runs for each named parameter spread alone, the rest nominal.
--convergence N1,N2,... gives the indices at those base samples too, from the same nested
design (no more runs). Writes, under --out: cases/<key>.json (one file per run, atomically;
git-ignored), cases.csv, summary.json (statistics with bootstrap intervals, the failure
probability against the path tolerance, sensitivities with the unresolved ones flagged,
the one-at-a-time runs), summary.md, histograms.png, failure.png, tornado.png and
convergence.png. OUT defaults to runs/mismatch/SCENARIO-ENGINE (git-ignored); a folder holding
an earlier Monte Carlo is replaced whole (its case files too, except those this run resumes
from), one holding other files is refused. An interrupted run (Ctrl-C, or a killed process:
its workers exit with it) continues with --resume.

A spread file (TOML) holds one key per parameter: a number is a half-width (a fraction of
the nominal value for masses, inertias, wheel radius and track; in the parameter's unit
otherwise), [low, high] an interval, 0 keeps the nominal value.

Example: ttwr-mj monte-carlo --scenario cycloid --engine analytic --cases 8 --t-end 2 \\
    --out /tmp/mc
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ttwr_mj.cli.args import (
    BOUNDARY_ERRORS,
    RUNS,
    add_runner_arguments,
    interrupted,
    name_option,
    output_folder,
)
from ttwr_mj.jobs.cases import case_path
from ttwr_mj.jobs.sweep import run_sweep
from ttwr_mj.sim.config import PRESETS
from ttwr_mj.sim.engines import ANALYTIC, MUJOCO, names
from ttwr_mj.studies import mismatch
from ttwr_mj.studies.mismatch.cases import MonteCarlo, plan_monte_carlo, sweep_of
from ttwr_mj.studies.mismatch.report import metric_table
from ttwr_mj.studies.mismatch.spreads import read_spread_file
from ttwr_mj.studies.mismatch.stats import OAT_COUNT, rank_for_oat, reference_rows, summarize

#: ``--oat`` values besides a list of parameters.
OAT_AUTO, OAT_NONE = "auto", "none"


def _rungs(text: str) -> tuple[int, ...]:
    """``--convergence 32,64,128``: integers (their range is checked by the plan)."""
    try:
        return tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a comma-separated list of "
                                         "integers") from None


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--scenario", default="cycloid", metavar="S",
                        help=f"the nominal scenario: {', '.join(PRESETS)} or a scenario file "
                             "NAME.toml (default cycloid)")
    parser.add_argument("--cases", type=int, default=32, metavar="N",
                        help="Monte Carlo cases, >= 2 (default %(default)s)")
    parser.add_argument("--seed", type=int, default=0, metavar="K",
                        help="seed of the Sobol' sampler and the bootstrap (default 0)")
    parser.add_argument("--engine", choices=names(), default="mujoco",
                        help="plant: MuJoCo or the slip-free analytic model (default mujoco)")
    parser.add_argument("--spread", metavar="FILE.toml",
                        help="spreads that replace the defaults (see above)")
    parser.add_argument("--spread-scale", type=float, default=1.0, metavar="X",
                        help="multiplies every spread, >= 0 (0: the nominal robot in every "
                             "case; default 1)")
    parser.add_argument("--t-end", type=float,
                        help="time limit [s] at speed scale 1 (default: the scenario's)")
    parser.add_argument("--no-sensitivity", action="store_true",
                        help="only the N cases, no Sobol' indices (N (d + 1) runs fewer)")
    parser.add_argument("--convergence", type=_rungs, default=(), metavar="N1,N2,...",
                        help="also give the Sobol' indices at these base samples (each <= "
                             "--cases), from the same nested design: no more runs")
    parser.add_argument("--oat", default=OAT_AUTO, metavar="P1,P2,...",
                        help=f"parameters spread one at a time, N runs each, the rest "
                             f"nominal: {OAT_AUTO!r} (default: the {OAT_COUNT} the indices "
                             f"rank first, run after them), {OAT_NONE!r} or a comma-separated "
                             "list")
    parser.add_argument("--reference", type=Path, metavar="DIR",
                        help="the folder of a Monte Carlo of the same cases (seed, spreads, "
                             "scenario) on other settings, such as half the time step: the "
                             "summary says how the statuses of its runs of design A agree")
    parser.add_argument("--out", type=Path,
                        help=f"output folder (default {RUNS}/mismatch/SCENARIO-ENGINE)")
    add_runner_arguments(parser, batch=None, batch_help="most cases per batch (default: the "
                         f"engine's, {MUJOCO.batch_size} on MuJoCo, "
                         f"{ANALYTIC.batch_size} analytic)")


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    auto = args.oat == OAT_AUTO
    named = () if auto or args.oat == OAT_NONE else tuple(args.oat.split(","))

    def planned(oat: tuple[str, ...]) -> MonteCarlo:
        return plan_monte_carlo(args.scenario, args.engine, args.cases, args.seed,
                                spreads=spreads, spread_scale=args.spread_scale,
                                sensitivity=not args.no_sensitivity, t_end=args.t_end,
                                oat=oat, convergence=args.convergence)

    try:
        spreads = read_spread_file(args.spread) if args.spread else None
        plan = planned(named)
        if args.reference is not None:  # the same cases, checked before any run
            reference_rows(plan, mismatch.read_reference(args.reference))
        folder = output_folder(args.out, RUNS / "mismatch" / f"{plan.nominal.name}-{args.engine}",
                               mismatch.FILES)
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
    out = folder.path
    sweep = sweep_of(args.engine, args.batch)
    phases = []  # the sweeps before the last
    try:
        result = run_sweep(sweep, plan.configs(), out, workers=args.workers,
                           scheduler=args.scheduler, resume=args.resume)
        ranked = tuple(rank_for_oat(summarize(plan, result.records))) if auto else ()
        if ranked:  # the one-at-a-time runs of the parameters the indices rank first
            print(f"one at a time: {', '.join(ranked)}")
            plan = planned(ranked)
            phases.append(result)
            result = run_sweep(sweep, plan.configs(), out, workers=args.workers,
                               scheduler=args.scheduler, resume=True)
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
    except KeyboardInterrupt:
        return interrupted(parser, args, folder)
    summary = mismatch.write(out, plan, result.records, args.command_line, args.reference)
    folder.finish(keep=[case_path(out, r["key"]) for r in result.records])
    for done in (*phases, result):
        print(f"{len(done.records)} runs: {done.ran} run, {done.skipped} already finished, "
              f"{done.corrupt} corrupt and {done.stale} stale case files rerun")
    fp = summary["failure_probability"]
    print(f"failure probability {fp['value']:.3g} [{fp['ci'][0]:.3g}, {fp['ci'][1]:.3g}] "
          f"({fp['failed']} of {fp['cases']} cases)")
    print(metric_table(summary))
    for param, verdict in (summary["verdicts"] or {}).items():
        drives = f", drives {', '.join(verdict['drives'])}" if verdict["drives"] else ""
        print(f"{param}: {verdict['verdict']}{drives}")
    failed = [r for r in result.records if r["status"] in ("error", "timeout")]
    for rec in failed:
        cfg = rec["config"]
        print(f"  {rec['status']}: {cfg['design']} {cfg['parameter'] or ''} row {cfg['row']}: "
              f"{rec['message']}")
    print(f"wrote {out}/")
    return 1 if failed else 0
