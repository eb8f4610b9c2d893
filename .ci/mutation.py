#!/usr/bin/env python3
"""Mutation testing of the physics and control core with mutmut (not part of CI: it runs for
tens of minutes on two cores). See docs/testing.md.

    python .ci/mutation.py                       # every module, then the summary
    python .ci/mutation.py model controller      # some modules
    python .ci/mutation.py --summary-only        # rebuild results/mutation/ from the last runs

Each module is mutated in its own workspace (``--work``, default /tmp/ttwr-mutation/<module>):
a copy of ``src/`` (with the package data ``models/`` and ``scenarios/`` placed inside the
package, where an installed wheel has them), ``tests/``, ``docs/`` and ``pyproject.toml`` with a
``[tool.mutmut]`` section for that module only: the file to mutate, the tests of the module's
own folder (mutmut then runs, for each mutant, only those of them that call the mutated
function), the slow tests left out. mutmut keeps its results in the workspace, so a second run
re-checks only what changed (``--fresh`` starts over). One mutmut runs at a time.

Then ``results/mutation/summary.json`` (per module: killed, survived, equivalent and the score
killed / (killed + survived)) and ``results/mutation/REPORT.md`` (every surviving mutant with
its id and diff, and the argument for each one that is equivalent) are written from mutmut's
results and ``.ci/mutation-equivalent.toml``, where an equivalent mutant is recognised by its
function and the lines its diff removes and adds (not by its number, which moves when the code
around it changes); an entry without ``added`` argues for every surviving mutant of those
lines. A survivor whose diff matches no argument counts as survived, and so does one whose
argument starts with "not equivalent" (a survivor explained, not argued away).
"""

from __future__ import annotations

import argparse
import ast
import hashlib
import json
import os
import re
import shlex
import shutil
import subprocess
import sys
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
EQUIVALENT_FILE = ROOT / ".ci" / "mutation-equivalent.toml"
OUT_DIR = ROOT / "results" / "mutation"


@dataclass(frozen=True)
class Target:
    """One module under mutation: its source, the tests that may kill its mutants, and the
    score it must reach."""

    source: str  # path from the checkout root (a pattern of only_mutate for a package)
    tests: tuple[str, ...]  # pytest selection: the tests of the module's own folder
    goal: float  # least mutation score killed / (killed + survived)
    deselect: tuple[str, ...] = ()  # slow tests of that folder left out
    #: mutate only these functions (all when empty): the state mapping of the MuJoCo plant
    functions: tuple[str, ...] = ()
    pytest_args: tuple[str, ...] = field(default=("-m", "not slow"))


TARGETS: dict[str, Target] = {
    # The tests of each module's own folder that check it directly; the closed-loop tests of
    # the folder (tests/core/test_paper_controller.py and test_saturation.py, seconds each) only for
    # the controller.
    "model": Target("src/ttwr_mj/core/model.py",
                    ("tests/core/test_model.py", "tests/core/test_coulomb.py"), 0.9),
    "controller": Target("src/ttwr_mj/core/paper_controller.py",
                         ("tests/core/test_paper_controller.py",
                          "tests/core/test_saturation.py"), 0.9),
    "curves": Target("src/ttwr_mj/core/curves/*.py", ("tests/core/test_curves.py",), 0.8),
    "metrics": Target("src/ttwr_mj/core/metrics.py", ("tests/core/test_metrics.py",), 0.8),
    "target": Target("src/ttwr_mj/core/profiles.py", ("tests/core/test_profiles.py",), 0.8),
    # The MuJoCo plant's state mapping: what turns sensors into the measured state.
    "plant_state": Target(
        "src/ttwr_mj/plants/mujoco/plant.py", ("tests/plants/mujoco/test_plant.py",), 0.8,
        deselect=(
            # the acceptance section: twelve closed-loop runs of both plants, 20 s each
            "tests/plants/mujoco/test_plant.py::test_paper_circle_trailer_radius_is_the_slip_free_one",
            "tests/plants/mujoco/test_plant.py::test_paper_paths_on_mujoco_are_the_analytic_ones",
            "tests/plants/mujoco/test_plant.py::test_gear_residual_and_caster_loads_on_every_preset",
            "tests/plants/mujoco/test_plant.py::test_the_same_closed_loop_run_twice_gives_identical_trajectories",
            "tests/plants/mujoco/test_plant.py::test_theorem_1_holds_in_closed_loop_on_the_paper_circle",
        ),
        functions=("reset", "_update", "measure", "tractor_pose", "trailer_pose",
                   "trailer_speed", "hitch_angle"),
    ),
}


# ----------------------------------------------------------------------------- workspace
def _copy_tree(src: Path, dst: Path) -> None:
    shutil.copytree(src, dst, dirs_exist_ok=True,
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", ".pytest_cache"))


def mutmut_section(name: str, target: Target) -> str:
    """The ``[tool.mutmut]`` section of ``name``'s workspace."""
    args = [*target.pytest_args, "-p", "no:cacheprovider", "-q",
            *(f"--deselect={t}" for t in target.deselect)]
    lines = [
        "[tool.mutmut]",
        'source_paths = ["src/"]',
        'also_copy = ["docs/"]',
        f"only_mutate = {json.dumps([target.source])}",
        f"pytest_add_cli_args_test_selection = {json.dumps(list(target.tests))}",
        f"pytest_add_cli_args = {json.dumps(args)}",
        "mutate_only_covered_lines = false",
    ]
    return "\n".join(lines) + "\n"


def only_functions(source: str, keep: tuple[str, ...]) -> str:
    """``source`` with mutmut's ``# pragma: no mutate block`` on the header of every function
    not in ``keep``, so that mutmut mutates only those (the workspace's copy; the checkout's
    source is not touched)."""
    lines = source.splitlines()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef) and node.name not in keep:
            header = node.body[0].lineno - 2  # the line ending the signature, 0-based
            if not lines[header].rstrip().endswith(":"):
                raise SystemExit(f"cannot mark {node.name} (line {header + 1}): unusual header")
            lines[header] = lines[header].rstrip() + "  # pragma: no mutate block"
    return "\n".join(lines) + "\n"


def _tree_hash(*paths: Path) -> str:
    digest = hashlib.sha256()
    for base in paths:
        files = (p for p in base.rglob("*") if p.is_file() and "__pycache__" not in p.parts)
        for file in sorted(files):
            digest.update(str(file.relative_to(ROOT)).encode())
            digest.update(file.read_bytes())
    return digest.hexdigest()


def prepare(name: str, target: Target, work: Path, fresh: bool) -> Path:
    """Lay out (or refresh) the workspace of ``name``; return its folder."""
    space = work / name
    if fresh and space.exists():
        shutil.rmtree(space)
    space.mkdir(parents=True, exist_ok=True)
    # A changed source tree invalidates mutmut's mutants (it copies the sources only once).
    stamp = space / ".source-hash"
    digest = _tree_hash(ROOT / "src", ROOT / "models", ROOT / "scenarios") + repr(target)
    if stamp.exists() and stamp.read_text() != digest:
        shutil.rmtree(space / "mutants", ignore_errors=True)
        shutil.rmtree(space / "src", ignore_errors=True)
    _copy_tree(ROOT / "src", space / "src")
    if target.functions:
        copy = space / target.source
        copy.write_text(only_functions(copy.read_text(), target.functions))
    for data in ("models", "scenarios"):
        _copy_tree(ROOT / data, space / "src" / "ttwr_mj" / data)
    for folder in ("tests", "docs"):  # docs: tests read the numbers the pages quote
        shutil.rmtree(space / folder, ignore_errors=True)
        _copy_tree(ROOT / folder, space / folder)
    project = (ROOT / "pyproject.toml").read_text()
    (space / "pyproject.toml").write_text(project + "\n" + mutmut_section(name, target))
    stamp.write_text(digest)
    return space


def run_mutmut(space: Path, max_children: int, mutants: list[str] | None = None) -> None:
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
           "PYTHONDONTWRITEBYTECODE": "1"}
    cmd = [sys.executable, "-m", "mutmut", "run", "--max-children", str(max_children),
           *(mutants or [])]
    print(f"== {space.name}: {shlex.join(cmd)}", flush=True)
    done = subprocess.run(cmd, cwd=space, env=env)
    if done.returncode != 0:
        raise SystemExit(f"mutmut failed in {space} (exit status {done.returncode})")


# ----------------------------------------------------------------------------- results
#: mutmut's exit codes of a mutant's test run (mutmut.stats.status_by_exit_code)
STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests",
          34: "skipped", 36: "timeout", 37: "caught by type check", -24: "timeout",
          24: "timeout", 152: "timeout", 255: "timeout", -11: "segfault", -9: "segfault",
          None: "not checked"}


def mutant_results(space: Path, target: Target) -> dict[str, str]:
    """Mutant id -> status, from mutmut's ``.meta`` file of the target's source."""
    meta = space / "mutants" / (target.source + ".meta")
    if not meta.exists():
        raise SystemExit(f"no mutmut results in {meta}: run the module first")
    codes = json.loads(meta.read_text())["exit_code_by_key"]
    return {k: STATUS.get(v, "suspicious") for k, v in sorted(codes.items(), key=_natural)}


def _natural(item: tuple[str, object]) -> tuple[str, int]:
    head, _, number = item[0].rpartition("_")
    return head, int(number) if number.isdigit() else 0


_DIFFS = """
import json, sys
from mutmut.__main__ import find_mutant
from mutmut.mutation.diff_apply import get_diff_for_mutant
out = {}
for name in json.loads(sys.stdin.read()):
    out[name] = get_diff_for_mutant(name, path=find_mutant(name).path)
print(json.dumps(out))
"""


def diffs_of(space: Path, mutants: list[str]) -> dict[str, str]:
    """The unified diff of each mutant (what ``mutmut show`` prints), without its header
    lines; one mutmut process for all of them."""
    if not mutants:
        return {}
    done = subprocess.run([sys.executable, "-c", _DIFFS], cwd=space, input=json.dumps(mutants),
                          capture_output=True, text=True, check=True)
    return {name: "\n".join(line for line in diff.splitlines()
                             if not line.startswith(("--- ", "+++ ")))
            for name, diff in json.loads(done.stdout.splitlines()[-1]).items()}


def changed_lines(diff: str) -> tuple[list[str], list[str]]:
    """The lines a diff removes and adds, stripped."""
    removed = [line[1:].strip() for line in diff.splitlines() if line.startswith("-")]
    added = [line[1:].strip() for line in diff.splitlines() if line.startswith("+")]
    return removed, added


def function_of(mutant: str) -> str:
    """The mutated function of a mutant id, e.g. ``SlipFreeModel.terms``."""
    name = mutant.rsplit("__mutmut_", 1)[0].split(".")[-1]
    parts = [p for p in re.split("ǁ", name) if p and p != "x"]
    return ".".join(parts).removeprefix("x_")


def load_equivalent() -> list[dict[str, object]]:
    if not EQUIVALENT_FILE.exists():
        return []
    return tomllib.loads(EQUIVALENT_FILE.read_text()).get("mutant", [])


def argument_for(module: str, mutant: str, diff: str,
                 arguments: list[dict[str, object]]) -> str | None:
    """The argument that the mutant is equivalent, if one matches its function and diff."""
    removed, added = changed_lines(diff)
    for entry in arguments:
        if entry.get("module") != module or entry.get("function") != function_of(mutant):
            continue
        # an entry without "added" argues for every survivor that changes those lines
        if list(entry.get("removed", [])) == removed and (
                "added" not in entry or list(entry["added"]) == added):
            return str(entry["reason"])
    return None


def summarise(names: list[str], work: Path, command: str) -> None:
    """Write results/mutation/summary.json and REPORT.md from the workspaces of ``names``."""
    import mutmut

    arguments = load_equivalent()
    summary: dict[str, object] = {"mutmut_version": mutmut.__version__, "command": command,
                                  "python": sys.version.split()[0], "modules": {}}
    report = ["# Mutation testing of the core", "",
              f"Generated by `{command}` with mutmut {mutmut.__version__} "
              "(docs/testing.md). Score = killed / (killed + survived); a survivor argued",
              "equivalent below counts in neither. Timeouts count as killed (the mutant "
              "made the tests hang).", ""]
    table = ["| module | source | mutants | killed | survived | equivalent | score | goal |",
             "|---|---|---|---|---|---|---|---|"]
    sections: list[str] = []
    for name in names:
        target = TARGETS[name]
        space = work / name
        results = mutant_results(space, target)
        counts = {"killed": 0, "survived": 0, "equivalent": 0, "other": 0}
        survivors, equivalents = [], []
        alive = [m for m, status in results.items() if status in ("survived", "no tests")]
        diffs = diffs_of(space, alive)
        for mutant, status in results.items():
            if status in ("killed", "timeout", "segfault", "caught by type check"):
                counts["killed"] += 1
            elif status in ("survived", "no tests"):
                diff = diffs[mutant]
                reason = argument_for(name, mutant, diff, arguments)
                if reason is None or reason.startswith("not equivalent"):
                    counts["survived"] += 1
                    survivors.append((mutant, reason or "not yet killed nor argued", diff))
                else:
                    counts["equivalent"] += 1
                    equivalents.append((mutant, reason, diff))
            else:
                counts["other"] += 1
        scored = counts["killed"] + counts["survived"]
        score = counts["killed"] / scored if scored else 1.0
        summary["modules"][name] = {
            "source": target.source, "tests": list(target.tests),
            "deselected": list(target.deselect), "functions": list(target.functions) or "all",
            "mutants": len(results), **counts, "score": score, "goal": target.goal,
            "meets_goal": score >= target.goal,
            "survived_ids": [m for m, _, _ in survivors],
            "equivalent_ids": [m for m, _, _ in equivalents]}
        table.append(f"| {name} | `{target.source}` | {len(results)} | {counts['killed']} | "
                     f"{counts['survived']} | {counts['equivalent']} | {score:.3f} | "
                     f"{target.goal} |")
        sections += [f"## {name}", ""]
        if target.functions:
            sections += [f"Mutated functions: {', '.join(target.functions)}.", ""]
        if not survivors and not equivalents:
            sections += ["No surviving mutant.", ""]
        for mutant, note, diff in survivors:
            sections += [f"- **{mutant}** (survived): {note}", "",
                         "  ```diff", *("  " + line for line in diff.splitlines()), "  ```", ""]
        for mutant, reason, diff in equivalents:
            removed, added = changed_lines(diff)
            change = "; ".join(f"`{r}` -> `{a}`" for r, a in
                               zip(removed, added, strict=False)) or diff.replace("\n", " ")
            sections += [f"- `{mutant}` equivalent: {reason} ({change})"]
        sections.append("")
    OUT_DIR.mkdir(parents=True, exist_ok=True)
    from ttwr_mj.sim.provenance import provenance  # the commit and versions it ran on

    summary["provenance"] = provenance(command)
    (OUT_DIR / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    (OUT_DIR / "REPORT.md").write_text("\n".join([*report, *table, "", *sections]).rstrip()
                                       + "\n")
    print("\n".join(table))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("modules", nargs="*", metavar="MODULE",
                        help=f"modules to mutate, of {', '.join(TARGETS)} (default: all)")
    parser.add_argument("--work", type=Path, default=Path("/tmp/ttwr-mutation"),
                        help="workspace folder (default /tmp/ttwr-mutation)")
    parser.add_argument("--max-children", type=int, default=2,
                        help="mutants tested in parallel (default 2)")
    parser.add_argument("--fresh", action="store_true", help="forget earlier results")
    parser.add_argument("--summary-only", action="store_true",
                        help="only rebuild results/mutation/ from the workspaces")
    parser.add_argument("--mutant", action="append", default=[], metavar="ID",
                        help="re-check only this mutant (repeatable; with one MODULE)")
    args = parser.parse_args(argv)
    unknown = sorted(set(args.modules) - set(TARGETS))
    if unknown:
        parser.error(f"unknown module(s) {', '.join(unknown)}: choose from {', '.join(TARGETS)}")
    names = list(args.modules) or list(TARGETS)
    if args.mutant and len(names) != 1:
        parser.error("--mutant needs exactly one MODULE")
    if not args.summary_only:
        for name in names:
            run_mutmut(prepare(name, TARGETS[name], args.work, args.fresh), args.max_children,
                       args.mutant)
    done = sorted(n for n in TARGETS if (args.work / n / "mutants").exists())
    summarise([n for n in TARGETS if n in done], args.work,
              "python .ci/mutation.py" + (f" --work {args.work}"
                                          if args.work != Path("/tmp/ttwr-mutation") else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
