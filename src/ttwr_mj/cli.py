"""Command-line plumbing shared by the scripts: scenario options, validated at parse time.

Every bad value becomes ``parser.error`` (exit status 2, a one-line message naming the option,
the value and the valid range) before any simulation starts.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import replace
from pathlib import Path

from .config import REPO_ROOT, load_scenario
from .errors import ConfigError, ModelError, ParameterError, PathError
from .scenario import PRESETS, Scenario, preset
from .simulate import ENGINES

#: Where scripts write by default: ``results/`` of the checkout, or ``$TTWR_RESULTS``.
RESULTS = Path(os.environ.get("TTWR_RESULTS", REPO_ROOT / "results"))
BOUNDARY_ERRORS = (ParameterError, PathError, ModelError, ConfigError)


def add_scenario_arguments(parser: argparse.ArgumentParser, *, engine: bool = True) -> None:
    """Options that pick and modify one scenario (shared by simulate.py and render.py)."""
    if engine:
        parser.add_argument("--engine", choices=ENGINES, default="analytic",
                            help="plant: slip-free analytic model or MuJoCo (default analytic)")
    parser.add_argument("--scenario", default="cycloid",
                        help=f"paper scenario: {', '.join(PRESETS)} (default cycloid)")
    parser.add_argument("--config", metavar="FILE",
                        help="scenario file (TOML, see docs/scenario-files.md); replaces "
                             "--scenario, and the options below override it")
    parser.add_argument("--mu", type=float, help="steering coefficient mu < 1 (beta = mu phi)")
    parser.add_argument("--link", type=float, help="link length a > 0 [m]")
    parser.add_argument("--target", choices=("dynamic", "static"),
                        help="tracking target: dynamic (Eq. 36) or static (Eq. 35)")
    parser.add_argument("--disturbance", choices=("none", "d1", "d2"),
                        help="disturbance of Eq. 37 (Section 6.1)")
    parser.add_argument("--speed-scale", type=float,
                        help="multiplies the tangential speed target (same path, faster)")
    parser.add_argument("--t-end", type=float, help="time limit [s] at speed scale 1")
    parser.add_argument("--friction", type=float,
                        help="ground friction coefficient of the MuJoCo plant (> 0)")


def scenario_from_args(args: argparse.Namespace, parser: argparse.ArgumentParser) -> Scenario:
    """Build the scenario the options describe, or exit through ``parser.error``."""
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
            changes["mujoco"] = replace(sc.mujoco, friction=args.friction)
        return replace(sc, **changes)
    except BOUNDARY_ERRORS as exc:
        parser.error(str(exc))
        raise  # unreachable: parser.error exits
