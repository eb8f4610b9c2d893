"""Stories of the statuses that describe the regime (core/regime.py): a run is judged rolled,
slipped, lost, stalled, incomplete or jackknifed by the stated criteria, a failure keeps its
status, a run that ended early says how much of the path it covered, and the criteria are
recorded."""

from __future__ import annotations

import numpy as np
import pytest

from ttwr_mj.core.curves import Circle, WaypointSpline
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.params import WHEELS
from ttwr_mj.core.regime import (
    CRITERIA,
    HITCH_LIMIT,
    Criteria,
    contact_wheels,
    covered_path,
    jackknifed_hitch,
    judge,
    slip_summary,
)
from ttwr_mj.core.trajectory import BASE_COLUMNS, Status, Trajectory

LINE = WaypointSpline(points=[[0.0, 0.0], [5.0, 0.0], [10.0, 0.0]])


def _run(x: np.ndarray, y: np.ndarray, t: np.ndarray, *, slip: float | None = None,
         status: Status = Status.OK) -> Trajectory:
    """A trajectory of P along (x, y) at times t (s the arc length travelled)."""
    s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    data = {c: np.zeros(len(t)) for c in BASE_COLUMNS}
    data.update(t=t, x=x, y=y, x0=x - 0.2, y0=y, s=s)
    if slip is not None:
        for w in WHEELS:
            data[f"lat_slip_{w}"] = np.full(len(t), slip)
            data[f"long_slip_{w}"] = np.zeros(len(t))
            data[f"load_{w}"] = np.full(len(t), 35.0)
            data[f"slip_power_{w}"] = np.full(len(t), 2.0)
    return Trajectory(data, {}, status, "")


def test_a_run_along_the_whole_path_rolled():
    x = np.linspace(0.0, 10.0, 101)
    tr = judge(LINE, _run(x, 0.01 * np.ones(101), np.linspace(0, 10, 101), slip=5e-4))
    assert tr.status is Status.OK and tr.message == ""
    assert tr.meta["regime"]["path_covered"] == pytest.approx(1.0)
    assert tr.meta["regime"]["criteria"] == CRITERIA.to_dict()
    assert covered_path(tr)


def test_wheels_sliding_faster_than_the_criterion_make_a_finished_run_slipped():
    x = np.linspace(0.0, 10.0, 101)
    tr = judge(LINE, _run(x, np.zeros(101), np.linspace(0, 10, 101), slip=0.05))
    assert tr.status is Status.SLIPPED
    assert "slipped for 10 s (up to 0.05 m/s, criterion 0.01 m/s)" in tr.message
    summary = slip_summary(tr)
    # every sample slips: 10 s, 10 m of P's path, 4 wheels x 0.05 m/s x 10 s, 4 x 2 W x 10 s
    assert summary["slip_time_s"] == pytest.approx(10.0)
    assert summary["slip_arc_m"] == pytest.approx(10.0)
    assert summary["slip_distance_m"] == pytest.approx(2.0)
    assert summary["slip_energy_j"] == pytest.approx(80.0)


def test_a_tractor_beyond_the_path_tolerance_is_lost_even_at_the_end_of_the_path():
    # the near-hairpin a new user tries: the run ends 2.2 m off the path
    x = np.linspace(0.0, 10.0, 101)
    y = np.where(x > 8.0, 1.1 * (x - 8.0), 0.0)
    tr = judge(LINE, _run(x, y, np.linspace(0, 10, 101)))
    assert tr.status is Status.LOST
    assert tr.message.startswith("the tractor left the path: 2.2 m off at t = 10 s "
                                 "(tolerance 0.1 m)")


def test_a_judgement_given_the_nearest_path_points_uses_them_and_matches_its_own_search():
    x = np.linspace(0.0, 10.0, 101)
    y = np.where(x > 8.0, 1.1 * (x - 8.0), 0.0)
    run = _run(x, y, np.linspace(0, 10, 101))
    near = LINE.nearest(run.tractor_xy())
    searched, given = judge(LINE, run), judge(LINE, run, near=near)
    assert (given.status, given.message, given.meta) == (searched.status, searched.message,
                                                        searched.meta)
    closer = (near[0] * 0.01, near[1])  # distances a hundredth of the truth: not lost
    assert judge(LINE, run, near=closer).status is not Status.LOST


def test_an_unfinished_run_is_stalled_when_it_stopped_and_incomplete_while_moving():
    t = np.linspace(0.0, 10.0, 101)
    stopped = np.minimum(t, 4.0)  # stops at x = 4 m at t = 4 s
    tr = judge(LINE, _run(stopped, np.zeros(101), t))
    assert tr.status is Status.STALLED
    assert tr.message == ("40.0 % of the path covered by t = 10 s, 6 m from the goal; P "
                          "moved 0 m in the last 1 s")
    tr = judge(LINE, _run(0.5 * t, np.zeros(101), t))
    assert tr.status is Status.INCOMPLETE and tr.message.startswith("50.0 % of the path")
    assert not covered_path(tr)


def test_a_run_shorter_than_the_stall_time_is_incomplete_not_stalled():
    # 0.5 s from rest, P moved 9 mm: too short a run to say it stopped moving
    t = np.linspace(0.0, 0.5, 51)
    tr = judge(LINE, _run(0.036 * t * t, np.zeros(51), t))
    assert tr.status is Status.INCOMPLETE
    assert tr.message.endswith("P moved 0.009 m in the last 0.5 s")


def test_a_run_whose_odometry_covered_the_path_but_that_ended_far_from_the_goal_is_not_complete():
    # P drives 9 m, then skids from side to side in place (odometry past the 10 m line)
    # and ends 1 m short of the goal, on the line: progress is 9 m, the run is incomplete
    x = np.concatenate([np.linspace(0.0, 9.0, 91), np.full(50, 9.0)])
    y = np.concatenate([np.zeros(91), 0.09 * np.sin(np.linspace(0, 12 * np.pi, 50))])
    t = np.linspace(0.0, 14.0, 141)
    run = _run(x, y, t)
    assert run["s"][-1] > LINE.length
    tr = judge(LINE, run)
    assert tr.status is Status.INCOMPLETE and not covered_path(tr)
    assert tr.meta["regime"]["path_covered"] == pytest.approx(0.9, abs=1e-3)
    assert tr.meta["regime"]["goal_distance_m"] == pytest.approx(1.0, abs=0.01)


def test_the_trailer_is_judged_against_its_slip_free_twins_path():
    # the twin's trailer settles 0.3 m inside the path (as on the circle); a run whose
    # trailer follows the twin's is not lost, one whose trailer swings 0.2 m off it is, and
    # the regime says which body left
    x = np.linspace(0.0, 10.0, 101)
    t = np.linspace(0, 10, 101)
    twin = _run(x, np.zeros(101), t)
    twin.data["y0"] = np.full(101, 0.3)
    same = _run(x, np.zeros(101), t)
    same.data["y0"] = np.full(101, 0.3 + 0.02)
    assert judge(LINE, same, twin=twin).status is Status.OK
    swung = _run(x, np.zeros(101), t)
    swung.data["y0"] = 0.3 + 0.2 * np.exp(-((x - 5.0) ** 2))
    tr = judge(LINE, swung, twin=twin)
    assert tr.status is Status.LOST and tr.meta["regime"]["left_path"] == "trailer"
    assert tr.meta["regime"]["trailer_off_twin_max_m"] == pytest.approx(0.2, abs=2e-3)
    assert tr.message.startswith("the trailer left its slip-free twin's path: 0.2 m off")
    assert judge(LINE, swung).status is Status.OK  # no twin: the trailer is not judged


def test_a_failure_keeps_its_status_and_records_the_fraction_covered():
    t = np.linspace(0.0, 0.02, 3)
    run = _run(1e-3 * t, np.zeros(3), t, status=Status.DIVERGED)
    run.message = "the robot left the ground"
    tr = judge(LINE, run)
    assert (tr.status, tr.message) == (Status.DIVERGED, "the robot left the ground")
    assert tr.meta["regime"]["path_covered"] < 1e-5 and not tr.meta["regime"]["complete"]
    assert not covered_path(tr)


def test_the_path_tolerance_is_measured_against_the_path_and_its_end_tangents():
    circle = Circle(radius=2.0, laps=1.0)
    s = np.linspace(0.0, circle.length, 200)
    centre = np.asarray(circle.center)
    xy = circle.position(s) - centre
    for scale, status in ((1.04, Status.OK), (1.06, Status.LOST)):  # 8 cm and 12 cm off
        out = centre + scale * xy
        tr = judge(circle, _run(out[:, 0], out[:, 1], np.linspace(0, 20, 200)))
        assert tr.status is status
        assert tr.meta["regime"]["tractor_off_path_max_m"] == pytest.approx(
            2.0 * (scale - 1.0), rel=1e-6)


@pytest.mark.parametrize(("kwargs", "message"), [
    ({"slip_speed": 0.0}, "Criteria.slip_speed = 0.0 is out of range: must be > 0"),
    ({"completion": 1.5}, r"Criteria.completion = 1.5 is out of range: must be in \(0.0, 1.0\]"),
])
def test_bad_criteria_are_refused(kwargs, message):
    with pytest.raises(ParameterError, match=message):
        Criteria(**kwargs)


def test_a_hitch_at_its_limit_is_jackknifed_unless_the_robot_left_the_path_first():
    x = np.linspace(0.0, 10.0, 101)
    t = np.linspace(0, 10, 101)
    beta = np.where(t >= 6.0, HITCH_LIMIT, 0.5)  # the hitch reaches its limit at t = 6 s
    on = _run(x, np.zeros(101), t)
    on.data["beta"] = beta
    tr = judge(LINE, on)
    assert tr.status is Status.JACKKNIFED and jackknifed_hitch(tr) == 0
    assert tr.message.startswith("t = 6.0000 s: hitch 0 (beta) reached the hitch limit")
    assert tr.meta["regime"]["hitch_limit"] == {"hitch": 0, "sample": 60, "t_s": 6.0,
                                                "left_path_t_s": None}
    assert not covered_path(tr)
    # P 0.5 m off the line from t = 3 s: lost first, and lost it stays
    off = _run(x, np.where(t >= 3.0, 0.5, 0.0), t)
    off.data["beta"] = beta
    tr = judge(LINE, off)
    assert tr.status is Status.LOST and jackknifed_hitch(tr) is None
    assert tr.meta["regime"]["hitch_limit"]["left_path_t_s"] == 3.0
    # a run that never reaches it has no record of it (today's summaries, key for key)
    assert "hitch_limit" not in judge(LINE, _run(x, np.zeros(101), t)).meta["regime"]


def test_every_wheel_of_a_train_counts_for_the_slip():
    x = np.linspace(0.0, 10.0, 101)
    run = _run(x, np.zeros(101), np.linspace(0, 10, 101), slip=5e-4)
    for w in ("trailer_1_right", "trailer_1_left"):  # the second trailer's wheels slide
        run.data.update({f"lat_slip_{w}": np.full(101, 0.05), f"long_slip_{w}": np.zeros(101),
                         f"load_{w}": np.full(101, 30.0), f"slip_power_{w}": np.zeros(101)})
    assert contact_wheels(run) == [*WHEELS, "trailer_1_right", "trailer_1_left"]
    assert judge(LINE, run).status is Status.SLIPPED
