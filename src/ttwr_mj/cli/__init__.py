"""The command line: ``ttwr-mj COMMAND [options]``, one module per command.

Each command module has a docstring (its ``--help`` description), ``configure(parser)``
(its options) and ``run(args, parser) -> int`` (the exit status: 0 on success, 1 when a run
did not end as asked, 2 for bad input through ``parser.error``). The scripts in ``scripts/``
call :func:`main` with their command's name.
"""

from __future__ import annotations

import argparse
import importlib
import os
import shlex
import sys

#: Command name -> module of :mod:`ttwr_mj.cli`, in the order ``--help`` lists them.
COMMANDS = {
    "validate": "validate",
    "simulate": "simulate",
    "sweep": "sweep",
    "monte-carlo": "monte_carlo",
    "render": "render",
    "reproduce": "reproduce",
    "optimal-mu": "optimal_mu",
    "bench": "bench",
    "compare": "compare",
    "controllers": "controllers",
}


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``) and run the command; return its status."""
    os.environ.setdefault("MUJOCO_GL", "egl")  # before mujoco is imported: offscreen GL
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        import mujoco  # noqa: F401 (loads the OpenGL backend that MUJOCO_GL names)
    except Exception as exc:  # an unusable MUJOCO_GL fails inside mujoco's import
        print(f"ttwr-mj: error: mujoco does not import with MUJOCO_GL="
              f"{os.environ['MUJOCO_GL']!r} ({type(exc).__name__}: {exc}); set MUJOCO_GL=egl "
              "(a GPU driver or Mesa's llvmpipe) or MUJOCO_GL=osmesa", file=sys.stderr)
        return 1
    parser = argparse.ArgumentParser(
        prog="ttwr-mj", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    if argv and argv[0] in COMMANDS:  # import only the command that runs
        chosen = [argv[0]]
    else:
        chosen = list(COMMANDS)
    modules = {}
    for name in chosen:
        module = importlib.import_module(f"ttwr_mj.cli.{COMMANDS[name]}")
        doc = module.__doc__ or ""
        command = sub.add_parser(name, help=doc.split("\n")[0], description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
        module.configure(command)
        modules[name] = (module, command)
    args = parser.parse_args(argv)
    args.command_line = shlex.join(["ttwr-mj", *argv])  # recorded with the results
    module, command = modules[args.command]
    return module.run(args, command)
