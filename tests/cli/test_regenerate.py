"""`ttwr-mj regenerate` runs the commands that made results/: every step is a command line
its command accepts, and the steps cover every folder and file of results/ that a command
writes."""

from __future__ import annotations

from pathlib import Path

import pytest

from ttwr_mj.cli import COMMANDS, main
from ttwr_mj.cli.regenerate import LONG_STEPS, STEPS, commands, refresh_includes

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.parametrize("step", [*STEPS, *LONG_STEPS])
def test_every_step_is_a_command_line_its_command_accepts(step, capsys):
    """argparse reads the whole line (each option known, each value of its type) and stops at
    --help without running anything."""
    (_, argv), = commands(Path("results"), only=[step])
    assert argv[0] in COMMANDS
    with pytest.raises(SystemExit) as exit_:
        main([*argv, "--help"])
    assert exit_.value.code == 0
    assert "error" not in capsys.readouterr().err


def test_the_steps_write_into_the_folder_asked_for_and_cover_results():
    """Each step writes under --out; results/ holds nothing a step does not write but the
    version comparisons (written once per version change, results/versions/README.md)."""
    out = Path("/somewhere/results")
    targets = set()
    for _, argv in [*commands(out), *commands(out, long=True)]:
        target = Path(argv[argv.index("--out") + 1])
        assert out in target.parents
        targets.add(target.relative_to(out).parts[0])
    committed = {p.name for p in (ROOT / "results").iterdir()} - {"versions", "mutation"}
    assert committed <= targets


def test_the_long_tier_runs_on_its_own():
    assert [name for name, _ in commands(Path("r"), long=True)] == list(LONG_STEPS)
    assert not set(LONG_STEPS) & {name for name, _ in commands(Path("r"))}
    assert [name for name, _ in commands(Path("r"), only=["convergence"])] == ["convergence"]


def test_only_and_skip_choose_the_steps():
    assert [name for name, _ in commands(Path("r"), only=["bench", "validate"])] == [
        "validate", "bench"]
    assert "bench" not in [name for name, _ in commands(Path("r"), skip=["bench"])]


def test_the_docs_step_copies_the_included_tables_and_leaves_the_rest(tmp_path, monkeypatch):
    results = tmp_path / "results"
    (results / "validate").mkdir(parents=True)
    (results / "validate" / "summary.md").write_text("A title\n\n| a | b |\n|---|---|\n| 1 | 2 |\n")
    page = tmp_path / "README.md"
    page.write_text("Before\n<!--include validate/summary.md-->\n| a | b |\n| 0 | 0 |\n"
                    "<!--/include-->\nAfter\n")
    monkeypatch.chdir(tmp_path)
    assert refresh_includes(results, ("README.md",)) == [Path("README.md")]
    assert page.read_text() == ("Before\n<!--include validate/summary.md-->\n"
                                "| a | b |\n|---|---|\n| 1 | 2 |\n<!--/include-->\nAfter\n")
    assert refresh_includes(results, ("README.md",)) == []  # current: nothing to write


def test_two_tables_stay_two_tables(tmp_path, monkeypatch):
    results = tmp_path / "results"
    results.mkdir()
    (results / "t.md").write_text("| a |\n|---|\n| 1 |\n\nText\n\n| b |\n|---|\n| 2 |")
    (tmp_path / "p.md").write_text("<!--include t.md-->\n<!--/include-->\n")
    monkeypatch.chdir(tmp_path)
    refresh_includes(results, ("p.md",))
    assert (tmp_path / "p.md").read_text() == (
        "<!--include t.md-->\n| a |\n|---|\n| 1 |\n\n| b |\n|---|\n| 2 |\n<!--/include-->\n")


def test_a_run_during_which_the_sources_change_ends_in_an_error(tmp_path, monkeypatch, capsys):
    """The files name the commit the run started on: if it moved, they may lie."""
    from ttwr_mj.sim import provenance

    commits = iter(["a" * 40, "b" * 40])

    def source():
        return {"commit": next(commits), "dirty": False, "checkout": "/x"}

    source.cache_clear = lambda: None
    monkeypatch.setattr(provenance, "source", source)
    monkeypatch.chdir(tmp_path)  # no pages: the docs step changes nothing
    (tmp_path / "results").mkdir()
    assert main(["regenerate", "--only", "docs", "--out", str(tmp_path / "results")]) == 1
    assert "the sources changed during the run" in capsys.readouterr().out
