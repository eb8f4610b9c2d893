"""The command line: ``ttwr-mj COMMAND [options]``, one module per command.

Each command module has a docstring (its ``--help`` description), ``configure(parser)``
(its options) and ``run(args, parser) -> int`` (the exit status: 0 on success, 1 when a run
did not end as asked, 2 for bad input through ``parser.error``). The scripts in ``scripts/``
call :func:`main` with their command's name.

Bad input, whether argparse or a command finds it, is one line on stderr naming the option,
the value and the valid range, then one line pointing to ``--help`` (:class:`Parser`; no
usage block). Whatever a command raises at the boundary ends the same way, no traceback: a
bad output path (:class:`~ttwr_mj.core.errors.OutputError`, status 2); a failed write such as
a full disk (:class:`OSError`, status 1) and Ctrl-C (status 130) are the one line alone.
"""

from __future__ import annotations

import argparse
import gc
import importlib
import os
import re
import shlex
import sys
from typing import NoReturn

from ttwr_mj.core.errors import OutputError
from ttwr_mj.jobs.pool import start_server
from ttwr_mj.output.gl import advice, choose_backend

#: What ``ttwr-mj --help`` says first.
DESCRIPTION = ("ttwr-mj: the tractor-trailer robot with a gear-coupled trailer steering, on the "
               "slip-free model and on MuJoCo.\n`ttwr-mj COMMAND --help` tells a command's "
               "options; `ttwr-mj validate` is the main job.")

#: Command name -> module of :mod:`ttwr_mj.cli`, in the order ``--help`` lists them.
COMMANDS = {
    "validate": "validate",
    "simulate": "simulate",
    "sweep": "sweep",
    "convergence": "convergence",
    "cross-validate": "cross_validate",
    "tyre": "tyre",
    "monte-carlo": "monte_carlo",
    "render": "render",
    "reproduce": "reproduce",
    "optimal-mu": "optimal_mu",
    "trains": "trains",
    "bench": "bench",
    "compare": "compare",
    "controllers": "controllers",
    "regenerate": "regenerate",
}

#: Commands that run on a pool of local workers by default, and the modules their workers
#: import (named here, not imported: ``ttwr_mj.studies.validation.WORKER_MODULES``):
#: :func:`main` starts the workers' fork server with them before it imports the command
#: (:func:`ttwr_mj.jobs.pool.start_server`), so that the server's imports run on another
#: core beside this process's own.
WORKER_MODULES = {"validate": ("ttwr_mj.studies.validation",)}


class Parser(argparse.ArgumentParser):
    """The parser of ``ttwr-mj`` and of each command: an error is the message, then where the
    options are told (not argparse's usage block)."""

    def error(self, message: str) -> NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n{help_line(self.prog)}\n")


def help_line(prog: str) -> str:
    """The line after an error message: where the options are told."""
    return f"see `{prog} --help`"


def summary(doc: str) -> str:
    """What ``ttwr-mj --help`` says of a command: the first paragraph of its docstring, whole
    sentences on one line (argparse wraps it)."""
    return " ".join(doc.split("\n\n")[0].split())


def console() -> int:
    """The ``ttwr-mj`` command (the console script): :func:`main` on ``sys.argv``, then the
    garbage collector's objects frozen (``gc.freeze``) for the interpreter's exit.

    After a command every file is written and closed; what is left is the exit, whose last
    collections traverse every object the command made (for ``ttwr-mj validate``, a tenth
    of its time by hand); frozen, they are not traversed, and the exit handlers and the
    modules' teardown run as before. A caller of :func:`main` in its own process (the
    tests, a user's script) keeps its collector.
    """
    status = main()
    gc.freeze()
    return status


def main(argv: list[str] | None = None) -> int:
    """Parse ``argv`` (default ``sys.argv[1:]``) and run the command; return its status."""
    choose_backend()  # before mujoco is imported: offscreen GL
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] in WORKER_MODULES:  # the server inherits the GL backend chosen
        start_server(WORKER_MODULES[argv[0]])
    try:
        import mujoco  # noqa: F401 (loads the OpenGL backend that MUJOCO_GL names)
    except Exception as exc:  # an unusable MUJOCO_GL fails inside mujoco's import
        backend = os.environ["MUJOCO_GL"]
        print(f"ttwr-mj: error: mujoco does not import with MUJOCO_GL={backend!r} "
              f"({type(exc).__name__}: {exc}); {advice(backend)}", file=sys.stderr)
        return 1
    parser = Parser(
        prog="ttwr-mj", description=DESCRIPTION,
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
        command = sub.add_parser(name, help=summary(doc), description=doc,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
        # a value that starts with a minus and a number is a value, not an option (_VALUE:
        # --friction -0.5,1 reaches the option's own check; argparse alone would take it for
        # an unknown option and say "expected one argument")
        command._negative_number_matcher = _VALUE
        module.configure(command)
        modules[name] = (module, command)
    args = parser.parse_args(argv)
    args.command_line = shlex.join(["ttwr-mj", *argv])  # recorded with the results
    module, command = modules[args.command]
    try:
        return module.run(args, command)
    except OutputError as exc:
        print(f"{command.prog}: error: {exc}\n{help_line(command.prog)}", file=sys.stderr)
        return 2
    except OSError as exc:  # a full disk, a folder removed under the run, ...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"{command.prog}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"{command.prog}: interrupted", file=sys.stderr)
        return 130


#: Arguments argparse reads as values although they start with "-": a minus, then a digit, a
#: point or an infinity or NaN (-0.5, -.5, -1e-3, -0.5,1, -inf).
_VALUE = re.compile(r"^-(\.?\d|inf|nan)", re.IGNORECASE)
