"""Regenerate the committed results/: every command that writes a folder or file of it, in
turn, with the options it was made with, each recording its own provenance (the commit, the
versions, its command line).

For the exact versions the committed results were made with, install with
constraints/results.txt first (README). The benchmarks run last and want a quiet machine.
Every file records the commit the run started on; a run during which the sources change
(a commit, or an edit of src/, models/, scenarios/ or pyproject.toml) ends with an error.
The last step, docs, copies the tables the pages include (<!--include FILE--> blocks of
README.md, models/ and docs/, from the results folder; tests/test_quotes.py checks them).
Mutation testing is not part of it (docs/testing.md: python .ci/mutation.py).

The long tier (--long: the trains study, the convergence ladder, results/convergence/, the
cross-validation, the tyre study and the MuJoCo Monte Carlo's index convergence) does not fit
the hour and runs on its own.

Examples:
  ttwr-mj regenerate                       # the regular tier into results/ (under an hour)
  ttwr-mj regenerate --long                # the long tier (about 100 min)
  ttwr-mj regenerate --only validate paper  # those steps only
  ttwr-mj regenerate --skip bench
"""

from __future__ import annotations

import argparse
import re
import time
from pathlib import Path

#: The steps, in order: name -> the command (its arguments after ``ttwr-mj``), with the
#: results folder ``{out}`` to fill in.
STEPS: dict[str, tuple[str, ...]] = {
    "validate": ("validate", "--out", "{out}/validate"),
    "paper": ("reproduce", "--out", "{out}/paper"),
    "friction": ("sweep", "--friction", "0.02:1.5:12", "--speed-scale", "1,2",
                 "--out", "{out}/friction"),
    "ice-patch": ("sweep", "--config", "scenarios/ice-patch.toml", "--patch-friction",
                  "0.01:1:8", "--speed-scale", "1", "--out", "{out}/ice-patch"),
    # the slip-free Monte Carlo with its index convergence (the ladder costs its largest
    # rung: the design is nested) to 1024 base samples on the cycloid (12289 runs and 3072
    # one-at-a-time ones: 477 s on 2 cores) and to 256 on the polynomial (235 s, 2 cores
    # partly shared); docs/monte-carlo.md, "Cost"
    "mismatch-cycloid-analytic": ("monte-carlo", "--scenario", "cycloid", "--engine",
                                  "analytic", "--cases", "1024", "--convergence",
                                  "32,64,128,256,512,1024",
                                  "--out", "{out}/mismatch/cycloid-analytic"),
    "mismatch-polynomial-analytic": ("monte-carlo", "--scenario", "polynomial", "--engine",
                                     "analytic", "--cases", "256", "--convergence",
                                     "32,64,128,256",
                                     "--out", "{out}/mismatch/polynomial-analytic"),
    # MuJoCo at 32 base samples (481 runs and 96 or 128 one-at-a-time ones a path: 184 s on
    # 2 cores for the cycloid's 609): the indices of `failed` are unresolved there and
    # flagged; the ladder to 256 is in the long tier
    "mismatch-cycloid-mujoco": ("monte-carlo", "--scenario", "cycloid", "--cases", "32",
                                "--out", "{out}/mismatch/cycloid-mujoco"),
    "mismatch-polynomial-mujoco": ("monte-carlo", "--scenario", "polynomial", "--cases", "32",
                                   "--out", "{out}/mismatch/polynomial-mujoco"),
    # the cycloid's 64 first cases on MuJoCo at the preset's time step and at half of it
    # (docs/examples/cycloid-half-step.toml), compared run by run (--reference): do the
    # statuses past the onset survive the solver? 65 runs each, about 1 and 2 min on 2 cores
    "mismatch-cycloid-mujoco-64": ("monte-carlo", "--scenario", "cycloid", "--cases", "64",
                                   "--no-sensitivity",
                                   "--out", "{out}/mismatch/cycloid-mujoco-64"),
    "mismatch-cycloid-mujoco-half-step": (
        "monte-carlo", "--scenario", "docs/examples/cycloid-half-step.toml", "--cases", "64",
        "--no-sensitivity", "--reference", "{out}/mismatch/cycloid-mujoco-64",
        "--out", "{out}/mismatch/cycloid-mujoco-half-step"),
    "controllers": ("controllers", "--out", "{out}/controllers"),
    "video": ("render", "--scenario", "circle", "--duration", "20",
              "--out", "{out}/videos/circle-follow.mp4"),
    "video-montage": ("render", "--scenario", "circle", "--duration", "20",
                      "--montage-friction", "1.0,0.05,0.02,0.01", "--width", "320",
                      "--height", "240", "--out", "{out}/videos/circle-follow-montage.mp4"),
    # MuJoCo (live) beside the tyre plant (the MuJoCo model posed from its trajectory), the
    # whole cycloid (601 frames, two 640x480 panels): about 2.5 min wall (50 s of CPU) on 2
    # busy cores and 1.6 MB, extrapolated from --duration 2 and 5 of the same command
    "video-engines": ("render", "--scenario", "cycloid", "--engine", "mujoco", "tyre",
                      "--out", "{out}/videos/engines-cycloid.mp4"),
    # a train of three trailers in all (--trailers 3: the robot's and two more) on the
    # cycloid at the gears the trains study finds optimal (1/2 on every hitch,
    # results/trains/gears.json), MuJoCo live, the whole run (601 frames, 640x480): 69 to
    # 108 s wall (28 s of CPU) on 2 busy cores. Ideal actuators: with the drives the train's
    # torque map asks more than their limit (docs/model.md, section 9); friction 1.5: at 1
    # the train of three is below its onset (results/trains/onset.json) and slides
    "video-train": ("render", "--scenario", "cycloid", "--trailers", "3", "--mu", "0.5",
                    "--actuator", "ideal", "--friction", "1.5",
                    "--out", "{out}/videos/train-cycloid.mp4"),
    "bench": ("bench", "--out", "{out}/bench.json"),
}

#: The long tier (``--long``): the studies that do not fit the hour, run and committed on
#: their own, each with its provenance.
LONG_STEPS: dict[str, tuple[str, ...]] = {
    # trains (docs/trains.md): the gears on the slip-free plant (the one-trailer optima, 12
    # Nelder-Mead searches, the offsets at fixed gears to N = 5, about 400 runs: about
    # 5.5 min on 2 free cores; gears.json's cpu_s) and the onset against N on MuJoCo (9
    # trains, bisections of 5 halvings, a post-onset ensemble of 16 each: about 210 runs);
    # 1307 s wall on 2 cores shared with a CI run (1302 s of it the command's)
    "trains": ("trains", "--out", "{out}/trains"),
    # 24 runs an ensemble: a difference of 0.4 in a status probability detected with power
    # 0.8 (studies.ensemble.members_for(0.4)); the default 44 (0.3) takes about twice as long
    "convergence": ("convergence", "--members", "24", "--out", "{out}/convergence"),
    # the presets at 6 multiples of their Coulomb estimates and the ice patch at 3 frictions,
    # on MuJoCo and the tyre plant: 16 members past the onset (a difference of 0.48 detected
    # with power 0.8), 8 at each end of the tyre's stiffness range; 612 runs
    # (docs/cross-validation.md): 368 s on 2 cores shared with other work
    "cross-validation": ("cross-validate", "--ice-patch", "scenarios/ice-patch.toml",
                         "--out", "{out}/cross-validation"),
    # the tyre plant against the slip-free plant (docs/tyre.md): the whole presets at three
    # stiffnesses, the ladder's first 5 s at 3 substeps, 2 x 8 onset runs a preset: 384 s of
    # one core (measured on a 2-core machine shared with other work: 15.6 min at 41 % of a
    # core), more than the few minutes a step of the regular tier takes
    "tyre": ("tyre", "--out", "{out}/tyre"),
    # the MuJoCo index convergence to 256 base samples on the cycloid: 3841 runs and 768
    # one-at-a-time ones, 1277 s on 2 cores partly shared with other work (0.55 s of CPU a
    # run in batches of 64; docs/monte-carlo.md, "Cost")
    "mismatch-cycloid-mujoco-256": ("monte-carlo", "--scenario", "cycloid", "--cases", "256",
                                    "--convergence", "32,64,128,256",
                                    "--out", "{out}/mismatch/cycloid-mujoco-256"),
}
#: The step after the commands: the pages' included tables, refreshed from the results.
DOCS = "docs"

#: The pages (files, or folders of Markdown pages) whose include blocks ``docs`` refreshes,
#: relative to the working directory (the checkout).
PAGES = ("README.md", "models", "docs")

INCLUDE = re.compile(r"(<!--include (\S+)-->\n)(.*?)(<!--/include-->)", re.S)


def refresh_includes(results: Path, pages: tuple[str, ...] = PAGES) -> list[Path]:
    """Replace the body of every ``<!--include FILE-->`` ... ``<!--/include-->`` block of the
    ``pages`` by the Markdown tables of ``results/FILE`` (a blank line between two tables);
    return the pages changed."""
    changed = []
    files = [p for name in pages for p in ([Path(name)] if Path(name).is_file()
                                          else sorted(Path(name).glob("*.md")))]
    for page in files:
        text = page.read_text()

        def body(match: re.Match[str]) -> str:
            source = (results / match[2]).read_text()
            tables = re.findall(r"^(?:\|.*\n?)+", source, re.M)  # runs of table rows
            return match[1] + "\n".join(t if t.endswith("\n") else t + "\n"
                                         for t in tables) + match[4]

        new = INCLUDE.sub(body, text)
        if new != text:
            page.write_text(new)
            changed.append(page)
    return changed


def configure(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=Path, default=Path("results"),
                        help="the results folder (default %(default)s)")
    parser.add_argument("--long", action="store_true",
                        help=f"run the long tier instead ({', '.join(LONG_STEPS)}: about "
                             "100 min on 2 cores), then the docs step")
    names = [*STEPS, *LONG_STEPS, DOCS]
    parser.add_argument("--only", nargs="+", choices=names, metavar="STEP",
                        help=f"run only these steps ({', '.join(names)})")
    parser.add_argument("--skip", nargs="+", choices=names, metavar="STEP", default=(),
                        help="leave these steps out")


def commands(out: Path, only: list[str] | None = None,
             skip: tuple[str, ...] | list[str] = (), long: bool = False
             ) -> list[tuple[str, list[str]]]:
    """(step, arguments) of each step to run, in order: the steps of the regular tier, or
    with ``long`` those of the long tier (``--only`` picks from either)."""
    tier = {**STEPS, **LONG_STEPS} if only is not None else LONG_STEPS if long else STEPS
    return [(name, [a.format(out=out) for a in args]) for name, args in tier.items()
            if (only is None or name in only) and name not in skip]


def run(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    from ttwr_mj.cli import main
    from ttwr_mj.sim.provenance import source

    steps = commands(args.out, args.only, args.skip, args.long)
    docs = (args.only is None or DOCS in args.only) and DOCS not in args.skip
    if not steps and not docs:
        parser.error("--only and --skip leave no step to run")
    before = source()  # every file records this commit (provenance.source is cached)
    if before["dirty"]:
        print("ttwr-mj regenerate: warning: the package's sources have uncommitted changes; "
              "every file will say so (provenance: dirty)", flush=True)
    failed = []
    for k, (name, argv) in enumerate(steps, start=1):
        print(f"[regenerate {k}/{len(steps)}] {name}: ttwr-mj {' '.join(argv)}", flush=True)
        start = time.perf_counter()
        status = main(argv)
        print(f"[regenerate {k}/{len(steps)}] {name}: exit {status} in "
              f"{time.perf_counter() - start:.0f} s", flush=True)
        if status not in (0, 1):  # 1: some run ended in a failure, a result of its own
            failed.append(name)
    if docs:
        changed = refresh_includes(args.out)
        print(f"[regenerate] docs: {len(changed)} pages' included tables refreshed"
              + "".join(f"\n  {page}" for page in changed), flush=True)
    source.cache_clear()
    after = source()
    if after != before:  # a step may have run other code than the commit its files name
        print(f"ttwr-mj regenerate: error: the sources changed during the run (commit "
              f"{before['commit']}, dirty {before['dirty']} -> {after['commit']}, dirty "
              f"{after['dirty']}): the files name the first; regenerate again")
        return 1
    if failed:
        print(f"ttwr-mj regenerate: these steps did not run: {', '.join(failed)}")
        return 2
    return 0
