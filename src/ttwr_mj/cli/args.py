"""Every argparse helper of the command line: scenario options, video options, grid lists
and output paths, validated at parse time.

Every bad value becomes ``parser.error`` (exit status 2, a one-line message naming the option,
the value and the valid range) before any simulation starts; an error about a parameter the
user set on the command line names the option (:func:`name_option`).

Outputs: by default every command writes under :data:`RUNS` (``runs/``, git-ignored); the
committed ``results/`` is written only where ``--out`` names it. An output folder holds one
run's files (:class:`~ttwr_mj.jobs.files.OutputFolder`), checked before the work.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import tomllib
from collections.abc import Callable, Sequence
from dataclasses import replace
from pathlib import Path

import numpy as np

from ttwr_mj.core.errors import ConfigError, InputError, ModelError, ParameterError, PathError
from ttwr_mj.core.params import ACTUATORS, MIN_FRICTION, RobotParams
from ttwr_mj.jobs.cases import MAX_CASES
from ttwr_mj.jobs.files import OutputFolder
from ttwr_mj.sim.config import PRESETS, load_scenario, preset, scenario_file
from ttwr_mj.sim.engines import check_scenario, names
from ttwr_mj.sim.loader import from_spec, with_limit
from ttwr_mj.sim.scenario import Scenario

#: Where commands write by default: ``runs/`` of the working directory (git-ignored), or
#: ``$TTWR_RUNS``. The committed ``results/`` is written only where ``--out`` names it.
RUNS = Path(os.environ.get("TTWR_RUNS", "runs"))
#: Bad input, reported through ``parser.error``; a bad output path (OutputError) is reported
#: by :func:`ttwr_mj.cli.main` in one line.
BOUNDARY_ERRORS = (ParameterError, PathError, ModelError, ConfigError)

#: The option that sets each parameter, by the ``(owner, field)`` of the error about it
#: (:class:`~ttwr_mj.core.errors.InputError`).
OPTIONS = {
    ("RobotParams", "mu"): "mu",
    ("RobotParams", "link_length"): "link",
    ("Scenario", "t_end"): "t_end",
    ("Scenario", "speed_scale"): "speed_scale",
    ("Ground", "friction"): "friction",
    ("optimal_mu", "settle"): "settle",
    ("sweep", "trailers"): "trailers",
    ("optimal_gears", "trailers"): "trailers",
}


def name_option(exc: InputError, args: argparse.Namespace) -> str:
    """The message of a boundary error, led by the option and the value the user typed where
    the error is about a parameter set on the command line (``--mu 1.0: RobotParams.mu =
    1.0 is out of range: must be < 1``): the parameter is the error's ``owner`` and
    ``field``, whatever its text says."""
    text = str(exc)
    dest = OPTIONS.get((exc.owner, exc.field))
    value = getattr(args, dest, None) if dest else None
    if value is None or isinstance(value, list | tuple):
        return text
    return f"--{dest.replace('_', '-')} {value!r}: {text}"


def output_folder(out: str | Path | None, default: Path, owns: Sequence[str]) -> OutputFolder:
    """The output folder ``--out`` (or ``default``), checked before any work: a folder that
    can be written and holds nothing but earlier files of this command (``owns``, see
    :class:`~ttwr_mj.jobs.files.OutputFolder`); raises
    :class:`~ttwr_mj.core.errors.OutputError` naming it."""
    folder = default if out is None else Path(out)
    what = f"--out {folder}" if out is not None else f"the output folder {folder} (the default)"
    return OutputFolder(folder, what, owns)


def interrupted(parser: argparse.ArgumentParser, args: argparse.Namespace,
                folder: OutputFolder) -> int:
    """Report a sweep stopped by Ctrl-C (its finished cases are on disk) with the command that
    continues it; return the exit status 130."""
    again = args.command_line if args.resume else f"{args.command_line} --resume"
    print(f"{parser.prog}: interrupted; the finished cases are kept in "
          f"{folder.path / 'cases'}/: continue with\n  {again}", file=sys.stderr)
    return 130


#: Where --help reads each parameter's default in a scenario file: (section, key, the
#: value where the file leaves it out).
PARAMETERS = {"mu": ("robot", "mu", RobotParams.mu),
              "link_length": ("robot", "link_length", RobotParams.link_length),
              "t_end": ("run", "t_end", Scenario.t_end)}


def preset_values(name: str) -> str:
    """``cycloid 0, polynomial 0.6, circle 0.5``: the parameter ``name`` (a key of
    :data:`PARAMETERS`) of each preset, for --help, read from its file (a few milliseconds,
    where building the presets would take a tenth of a second at every start)."""
    section, key, default = PARAMETERS[name]
    values = []
    for preset_name in PRESETS:
        doc = tomllib.loads(scenario_file(preset_name).read_text(encoding="utf-8"))
        values.append(f"{preset_name} {doc.get(section, {}).get(key, default):g}")
    return ", ".join(values)


def add_actuator_argument(parser: argparse.ArgumentParser, *, controller: bool = True
                          ) -> None:
    """``--actuator {motor,ideal}``: the drives of every run of the command (and
    ``--controller``, :func:`add_controller_argument`, unless ``controller`` is false)."""
    parser.add_argument("--actuator", choices=ACTUATORS,
                        help="motor: the DC-motor drives of the scenario's [motor] (torque and "
                             "speed limits, the default); ideal: the paper's unlimited torque "
                             "sources (default: the scenario's, motor unless it says ideal)")
    if controller:
        add_controller_argument(parser)


def with_actuator(scenario: Scenario, args: argparse.Namespace) -> Scenario:
    """``scenario`` with the ``--actuator``, ``--controller`` and ``--controller-limit`` of
    ``args`` (unchanged without them)."""
    if getattr(args, "actuator", None) is not None:
        scenario = replace(scenario, actuator=args.actuator)
    return with_controller(scenario, getattr(args, "controller", None),
                           getattr(args, "controller_limit", None))


def add_controller_argument(parser: argparse.ArgumentParser) -> None:
    """``--controller FILE.py:ClassName`` (or ``module:ClassName``, ``paper``,
    ``baseline``): the controller of every run of the command."""
    parser.add_argument("--controller", metavar="SPEC",
                        help="the controller: FILE.py:ClassName or module:ClassName (a class "
                             "with reset(scenario) and __call__(obs) -> (T_r, T_l), "
                             "docs/controllers.md), paper (the paper's) or baseline (the "
                             "position-feedback baseline); replaces the scenario's, without "
                             "its [controller] keyword arguments (default: the scenario's)")
    parser.add_argument("--controller-limit", type=parse_positive, metavar="SECONDS",
                        help="wall-clock limit of each call of a user's controller: it runs "
                             "in a child process, and a call that takes longer ends its run "
                             "with status error (default: no limit, in this process)")


def with_controller(scenario: Scenario, spec: str | None, limit_s: float | None = None
                    ) -> Scenario:
    """``scenario`` driven by the controller ``spec`` (``--controller``; None: the
    scenario's), each call within ``limit_s`` seconds (``--controller-limit``; None: no
    limit).

    Raises
    ------
    ConfigError
        The controller does not load or does not build (:mod:`ttwr_mj.sim.loader`).
    ParameterError
        A limit for the paper's controller (:func:`~ttwr_mj.sim.loader.with_limit`).
    """
    user = scenario.controller_class if spec is None else from_spec(spec)
    return replace(scenario, controller_class=with_limit(user, limit_s))


def add_scenario_arguments(parser: argparse.ArgumentParser, *, engine: bool = True,
                           trailers: bool = False) -> None:
    """Options that pick and modify one scenario (shared by simulate.py and render.py);
    ``trailers``: --trailers too (render.py)."""
    if engine:
        parser.add_argument("--engine", choices=names(), default="analytic",
                            help="plant: the slip-free analytic model, MuJoCo or the tyre-force "
                                 "plant (docs/tyre.md) (default analytic)")
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--scenario", default="cycloid", metavar="{" + ",".join(PRESETS) + "}",
                       help=f"paper scenario: {', '.join(PRESETS)} (default cycloid)")
    which.add_argument("--config", metavar="FILE",
                       help="scenario file (TOML, see docs/scenario-files.md) instead of "
                            "--scenario; the options below override it")
    add_parameter_arguments(parser, "the scenario's")
    parser.add_argument("--target", choices=("dynamic", "static"),
                        help="tracking target: dynamic (Eq. 36) or static (Eq. 35) (default: "
                             "the scenario's, dynamic for the paper's three)")
    parser.add_argument("--disturbance", choices=("none", "d1", "d2"),
                        help="disturbance of Eq. 37 (Section 6.1) (default: the scenario's, "
                             "none for the paper's three)")
    parser.add_argument("--speed-scale", type=float,
                        help="multiplies the tangential speed target (same path, faster; "
                             "default: the scenario's, 1 for the paper's three)")
    parser.add_argument("--friction", type=float,
                        help="ground friction coefficient of the plants with contacts, >= "
                             f"{MIN_FRICTION:g} (MuJoCo's smallest; default: the scenario's, 1 "
                             "for the paper's three)")
    if trailers:
        parser.add_argument("--trailers", type=_parse_count, metavar="N",
                            help="trailers in all, N >= 1 (1: the robot's own; more: a train, "
                                 "the scenario's [[trailers]] cut to N - 1 or extended by "
                                 "copies of the robot's trailer; default: the scenario's)")
    add_actuator_argument(parser)


def _parse_count(text: str) -> int:
    """An option's integer >= 1 (``type=`` of argparse)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{value} is out of range: must be an integer >= 1")
    return value


def add_parameter_arguments(parser: argparse.ArgumentParser, default: str) -> None:
    """--mu, --link and --t-end, which replace the scenario's values; ``default`` says whose
    values they are otherwise ("the scenario's", "each scenario's")."""
    for option, text, name in (
            ("--mu", "steering coefficient mu < 1, beta = mu phi", "mu"),
            ("--link", "link length a > 0 [m]", "link_length"),
            ("--t-end", "time limit [s] at speed scale 1", "t_end")):
        parser.add_argument(option, type=float,
                            help=f"{text} (default: {default}: {preset_values(name)})")


def scenario_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser,
                       engine: str = "analytic") -> Scenario:
    """Build the scenario the options describe and check that ``engine`` can run it
    (:func:`~ttwr_mj.sim.engines.check_scenario`), or exit through ``parser.error``."""
    try:
        if args.config:
            sc = load_scenario(args.config)
        elif args.scenario not in PRESETS:
            raise ParameterError(
                f"--scenario {args.scenario!r} is not one of {', '.join(PRESETS)}")
        else:
            sc = preset(args.scenario)
        robot = sc.robot
        if args.mu is not None:
            robot = replace(robot, mu=args.mu)
        if args.link is not None:
            robot = replace(robot, link_length=args.link)
        changes: dict = {"robot": robot}
        for name in ("target", "disturbance", "speed_scale", "t_end"):
            value = getattr(args, name)
            if value is not None:
                changes[name] = value
        if args.friction is not None:
            changes["ground"] = replace(sc.ground, friction=args.friction)
        sc = with_actuator(replace(sc, **changes), args)
        if getattr(args, "trailers", None) is not None:  # only where the command has it
            sc = sc.with_trailer_count(args.trailers)
        check_scenario(sc, engine)
        return sc
    except BOUNDARY_ERRORS as exc:
        parser.error(name_option(exc, args))
        raise  # unreachable: parser.error exits


#: Smallest frame side of a video [px].
MIN_PIXELS = 16


def _parse_pixels(limit: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not an integer") from None
        if not (MIN_PIXELS <= value <= limit and value % 2 == 0):
            raise argparse.ArgumentTypeError(
                f"{value} is out of range: must be an even integer in [{MIN_PIXELS}, {limit}] "
                f"(the offscreen buffer of the scene is {limit} px; H.264 needs even sizes)")
        return value
    return parse


def parse_positive(text: str) -> float:
    """An option's finite number > 0 (``type=`` of argparse)."""
    return _parse_number(text, zero=False)


def parse_nonnegative(text: str) -> float:
    """An option's finite number >= 0 (``type=`` of argparse)."""
    return _parse_number(text, zero=True)


def _parse_number(text: str, *, zero: bool) -> float:
    bound = ">= 0" if zero else "> 0"
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{value!r} is out of range: must be a finite number "
                                         f"{bound}")
    if value < 0.0 or (value == 0.0 and not zero):
        raise argparse.ArgumentTypeError(f"{value!r} is out of range: must be {bound}")
    return value


def _parse_frictions(text: str) -> tuple[float, ...]:
    try:
        values = tuple(float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not a comma-separated list of numbers") from None
    bad = [v for v in values if not (math.isfinite(v) and v >= MIN_FRICTION)]
    if bad:
        raise argparse.ArgumentTypeError(
            f"{text!r}: {bad[0]!r} is out of range: each friction must be >= "
            f"{MIN_FRICTION:g} (MuJoCo's smallest)")
    return values


def add_video_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``ttwr-mj render`` beyond the scenario's; sizes are checked against
    the offscreen buffer of the default scene."""
    from ttwr_mj.output.video import CAMERAS, QUALITIES, offscreen_buffer

    max_width, max_height = offscreen_buffer()
    parser.add_argument("--camera", choices=CAMERAS, default="follow",
                        help="follow: a camera tracking the robot; overview: the scene's "
                             "fixed camera (default follow)")
    parser.add_argument("--width", type=_parse_pixels(max_width), default=640,
                        help=f"frame (montage: panel) width, even, <= {max_width} px "
                             "(default 640)")
    parser.add_argument("--height", type=_parse_pixels(max_height), default=480,
                        help=f"frame (montage: panel) height, even, <= {max_height} px "
                             "(default 480)")
    parser.add_argument("--fps", type=parse_positive, default=30.0,
                        help="video frame rate: a frame at each t_k = k / fps of simulated "
                             "time (default 30)")
    parser.add_argument("--quality", choices=QUALITIES, default="fast",
                        help="fast: no shadows, reflections, skybox or multisampling (about "
                             "4x faster on a CPU); full: all four (default fast)")
    parser.add_argument("--duration", type=parse_positive, metavar="SECONDS",
                        help="render the first SECONDS of the run (default the whole run; "
                             "unlike --t-end the controller is unchanged)")
    parser.add_argument("--montage-friction", type=_parse_frictions, metavar="F1,F2,...",
                        help="one panel per ground friction, side by side (e.g. "
                             "1.0,0.3,0.1,0.03: a 2 x 2 grid)")
    parser.add_argument("--out", type=Path, help="video file, .mp4 (default "
                        f"{RUNS}/videos/SCENARIO-CAMERA[-montage][-ENGINES].mp4)")
    parser.add_argument("--poster", type=Path,
                        help="PNG of the last frame, .png (default the video's name with .png)")


def frictions_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser,
                        scenario: Scenario) -> tuple[float, ...]:
    """The frictions to render (one, or the montage's), after the checks that need the
    scenario; a bad combination exits through ``parser.error``."""
    if args.fps > 1.0 / scenario.control_period:
        parser.error(f"--fps {args.fps!r} is out of range: must be <= 1 / control period = "
                     f"{1.0 / scenario.control_period:g} (one frame per control step)")
    if args.montage_friction is None:
        return (scenario.ground.friction,)
    if args.friction is not None:
        parser.error("--friction and --montage-friction exclude each other")
    return args.montage_friction


def add_runner_arguments(parser: argparse.ArgumentParser, *, batch: int | None,
                         batch_help: str) -> None:
    """The options of the crash-safe sweep runner (shared by ``sweep`` and ``monte-carlo``):
    ``--workers``, ``--scheduler``, ``--resume`` and ``--batch`` (default ``batch``)."""
    parser.add_argument("--workers", type=int, help="worker processes (default: all cores)")
    parser.add_argument("--scheduler", metavar="ADDR",
                        help="run on Dask: 'local' (a LocalCluster of --workers processes) or "
                             "the address of a running scheduler, tcp://HOST:8786")
    parser.add_argument("--resume", action="store_true",
                        help="skip finished cases, retry failed ones (error, timeout)")
    parser.add_argument("--batch", type=int, default=batch, help=batch_help)


def parse_grid(text: str, option: str, *, log: bool) -> list[float]:
    """Values of a LIST option: comma-separated numbers, or ``START:STOP:N``, N values from
    START to STOP inclusive, log-spaced if ``log`` else linearly spaced; each finite, > 0
    and given once.

    Raises
    ------
    ParameterError
        Naming the option: empty, not a number, N not an integer in [1, MAX_CASES], (log)
        START or STOP not > 0, a value not finite and > 0, or a value given twice.
    """
    values = _grid_values(text, option, log=log)
    bad = [v for v in values if not (math.isfinite(v) and v > 0.0)]
    if bad:
        raise ParameterError(f"{option} {text.strip()!r}: {bad[0]!r} is out of range: each "
                             "value must be a finite number > 0")
    twice = sorted({v for v in values if values.count(v) > 1})
    if twice:
        raise ParameterError(f"{option} {text.strip()!r} gives {twice[0]:g} more than once: "
                             "each value must be different")
    return values


def _grid_values(text: str, option: str, *, log: bool) -> list[float]:
    text = text.strip()
    if not text:
        raise ParameterError(f"{option} is empty: give comma-separated values or START:STOP:N")
    try:
        if ":" in text:
            parts = text.split(":")
            if len(parts) != 3:
                raise ValueError("a range is START:STOP:N")
            start, stop, count = float(parts[0]), float(parts[1]), parts[2]
            if not (math.isfinite(start) and math.isfinite(stop)):
                raise ValueError("START and STOP must be finite numbers")
            if not count.strip().isdigit() or not 1 <= int(count) <= MAX_CASES:
                raise ValueError(f"N = {count!r} must be an integer in [1, {MAX_CASES:g}] (a "
                                 "sweep's most cases)")
            n = int(count)
            if log and (start <= 0.0 or stop <= 0.0):
                raise ValueError("a log-spaced range needs START and STOP > 0")
            values = np.geomspace(start, stop, n) if log else np.linspace(start, stop, n)
            return [float(f"{v:.6g}") for v in values]
        return [float(v) for v in text.split(",")]
    except ValueError as exc:
        raise ParameterError(f"{option} {text!r} is not a LIST: {exc}") from None
