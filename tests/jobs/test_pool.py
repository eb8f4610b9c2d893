"""The local pool's fork server: started early, its workers fork with the modules it was
started with already imported."""

from __future__ import annotations

import subprocess
import sys

from ttwr_mj import cli
from ttwr_mj.studies import validation

#: A fresh process (the fork server is one a process): the modules a worker holds before it
#: unpickles its first task (``eval`` is a builtin: unpickling it imports nothing), with the
#: server started by ``start_server`` first, or by the pool itself.
_HELD = """
import sys
from ttwr_mj.jobs.pool import LocalExecutor, start_server
if sys.argv[1] == "early":
    start_server(["colorsys", "ttwr_mj.studies.validation"])
executor = LocalExecutor(1)
held = executor.submit(eval, "sorted(m for m in ('colorsys', 'ttwr_mj.studies.validation') "
                             "if m in __import__('sys').modules)").result()
executor.close()
print(" ".join(held) or "-")
"""


def _held(how: str) -> str:
    out = subprocess.run([sys.executable, "-c", _HELD, how], capture_output=True, text=True,
                         check=True, timeout=120)
    return out.stdout.split("\n")[-2]


def test_a_server_started_early_gives_its_workers_its_modules_and_a_later_pool_keeps_it():
    # the pool of the second process asks for no modules, so without the early start its
    # worker holds neither; with it, both (the later pool's empty preload changes nothing)
    assert _held("early") == "colorsys ttwr_mj.studies.validation"
    assert _held("late") == "-"


def test_validate_starts_the_server_with_the_modules_its_workers_import():
    assert cli.WORKER_MODULES["validate"] == validation.WORKER_MODULES
