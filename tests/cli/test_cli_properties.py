"""Property-based stories of the command line: any values of the options, typed as a user
would, give a run (exit status 0 or 1) or a clear error (status 2, one ``error:`` line, no
traceback), never an exception. Runs are kept short (at most 0.3 s of simulated time) and
the examples few, so that the whole file takes seconds.

numpy's RuntimeWarnings stay warnings here, as they are on the command line (printed, not
raised): an unstable run (a link so short, or a gear ratio so small, that RK4 at the control
period blows the slip-free plant up) overflows in its metrics; its status is the regime
classification's to give, and the property here is that the command ends, with a status."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import ttwr_mj.cli.optimal_mu
import ttwr_mj.cli.sweep
from ttwr_mj.cli import main

FEW = settings(max_examples=15, deadline=None,
               suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

#: Numbers as typed: anything float() reads, the edges that matter, and the odd spellings.
anything = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True).map(repr),
    st.sampled_from(["0", "-0", "1", "-1", "1e-300", "1e300", "nan", "inf", "-inf", "0.99",
                     "1.0", "-8", "1e-4", "abc", "", "1,2", "-.5", "0x10"]),
)
#: Values that keep a run short where they are valid.
short_t_end = st.one_of(st.floats(min_value=1e-3, max_value=0.3).map(repr), anything.filter(
    lambda text: not _long(text)))
speed_scale = st.one_of(st.floats(min_value=1.0, max_value=4.0).map(repr),
                        anything.filter(lambda text: not _long(text, above=1.0)))


def _long(text: str, above: float = 0.3) -> bool:
    """A valid value past ``above`` would make a long run (a large t_end, a small scale)."""
    try:
        value = float(text)
    except ValueError:
        return False
    return value > above if above < 1.0 else 0.0 < value < above


def options(engine: str) -> st.SearchStrategy[list[str]]:
    picks = {
        "--mu": anything, "--link": anything, "--friction": anything,
        "--target": st.sampled_from(["dynamic", "static", "sideways"]),
        "--disturbance": st.sampled_from(["none", "d1", "d2", "d3"]),
        "--scenario": st.sampled_from(["cycloid", "polynomial", "circle", "spiral"]),
    }
    chosen = st.dictionaries(st.sampled_from(sorted(picks)), st.none(), max_size=4).flatmap(
        lambda keys: st.fixed_dictionaries({k: picks[k] for k in keys}))
    return st.tuples(chosen, short_t_end, speed_scale).map(
        lambda c: ["--engine", engine, *[x for k, v in c[0].items() for x in (k, v)],
                   "--t-end", c[1], "--speed-scale", c[2]])


def runs_or_refuses(argv: list[str], capsys: pytest.CaptureFixture) -> None:
    try:
        code = main(argv)
    except SystemExit as stop:
        code = stop.code
        err = capsys.readouterr().err
        lines = err.strip().splitlines()  # the error, then where the options are told
        assert code == 2 and lines[-1] == f"see `ttwr-mj {argv[0]} --help`", (argv, err)
        assert len(lines) >= 2 and lines[-2].startswith(f"ttwr-mj {argv[0]}: error: "), (
            argv, err)
        return
    err = capsys.readouterr().err
    assert code in (0, 1), (argv, code, err)
    assert "Traceback" not in err


@pytest.mark.filterwarnings("default::RuntimeWarning")
@FEW
@given(argv=options("analytic"))
def test_simulate_runs_or_refuses_any_options(argv: list[str], tmp_path: Path,
                                              capsys: pytest.CaptureFixture) -> None:
    runs_or_refuses(["simulate", *argv, "--out", str(tmp_path / "run")], capsys)


@pytest.mark.filterwarnings("default::RuntimeWarning")
@settings(FEW, max_examples=8)
@given(argv=options("mujoco"))
def test_simulate_on_mujoco_runs_or_refuses_any_options(argv: list[str], tmp_path: Path,
                                                        capsys: pytest.CaptureFixture) -> None:
    runs_or_refuses(["simulate", *argv, "--out", str(tmp_path / "run")], capsys)


class Reached(Exception):
    """The command got past its checks to the work."""


def reached(*args: object, **kwargs: object) -> None:
    raise Reached


lists = st.one_of(
    anything,
    st.lists(anything, min_size=1, max_size=4).map(",".join),
    st.tuples(anything, anything, st.integers(-1, 5)).map(lambda p: f"{p[0]}:{p[1]}:{p[2]}"),
)


@FEW
@given(friction=lists, speed=lists, mu=anything, link=anything)
def test_sweep_accepts_or_refuses_any_lists(friction: str, speed: str, mu: str, link: str,
                                            tmp_path: Path, capsys: pytest.CaptureFixture,
                                            monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ttwr_mj.cli.sweep.friction, "run_study", reached)
    try:
        runs_or_refuses(["sweep", "--scenario", "circle", "--friction", friction,
                         "--speed-scale", speed, "--mu", mu, "--link", link,
                         "--out", str(tmp_path / "sweep")], capsys)
    except Reached:
        pass


@FEW
@given(settle=anything, link=anything, scan=st.one_of(st.integers(-5, 10**12),
                                                      st.sampled_from([3, 23])))
def test_optimal_mu_accepts_or_refuses_any_options(settle: str, link: str, scan: int,
                                                   capsys: pytest.CaptureFixture,
                                                   monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(ttwr_mj.cli.optimal_mu, "optimal_mu", reached)
    try:
        runs_or_refuses(["optimal-mu", "--scenario", "circle", "--settle", settle,
                         "--link", link, "--scan", str(scan)], capsys)
    except Reached:
        pass
