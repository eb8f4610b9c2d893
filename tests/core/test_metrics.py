"""The metrics on trajectories whose answers are known by construction: points at a known
distance from a circle and off the ends of a line, J_r of offset and sampled graphs (Eq. 38),
the curvature error of a run on a circle (Eq. 31), the speed error, the steady radii of the
last lap, the deviation of two runs at equal arc length, and the contact metrics."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ttwr_mj.core.curves import Circle, Polynomial
from ttwr_mj.core.errors import PathError
from ttwr_mj.core.metrics import (
    KE_MIN_SPEED,
    PROGRESS_REACH,
    Progress,
    circle_steady_state,
    contact_metrics,
    cross_track,
    curvature_error,
    deviation,
    j_r,
    path_metrics,
    progress,
    speed_error,
)
from ttwr_mj.core.profiles import RampCruise
from ttwr_mj.core.trajectory import BASE_COLUMNS, Trajectory

LINE = Polynomial((0.0, 0.5), (0.0, 4.0))  # y = x / 2 for x in [0, 4]
HEADING = math.atan(0.5)


def trajectory(**columns: np.ndarray) -> Trajectory:
    """A trajectory with the given columns, zeros elsewhere."""
    n = len(next(iter(columns.values())))
    data = {c: np.zeros(n) for c in BASE_COLUMNS}
    data.update({k: np.asarray(v, dtype=float) for k, v in columns.items()})
    return Trajectory(data=data)


def circle_run(radius: float, speed: float, laps: float, tractor: float, trailer: float,
               n: int = 2001) -> tuple[Circle, Trajectory]:
    """A run at constant speed along a left circle of ``radius`` about its centre (0, R), P
    at radius ``tractor`` and Q at ``trailer`` from the centre."""
    path = Circle(radius=radius, laps=laps)
    t = np.linspace(0.0, laps * 2 * math.pi * radius / speed, n)
    angle = speed * t / radius
    s = speed * t
    cx, cy = path.center
    return path, trajectory(
        t=t, s=s, v=np.full(n, speed), omega=np.full(n, speed / radius),
        x=cx + tractor * np.sin(angle), y=cy - tractor * np.cos(angle),
        x0=cx + trailer * np.sin(angle - 0.3), y0=cy - trailer * np.cos(angle - 0.3),
        phi=np.full(n, 0.25))


def test_cross_track_is_the_distance_to_the_curve_and_to_its_end_tangents() -> None:
    normal = np.array([-math.sin(HEADING), math.cos(HEADING)])
    tangent = np.array([math.cos(HEADING), math.sin(HEADING)])
    end = np.array([4.0, 2.0])
    points = np.array([
        [2.0, 1.0] + 0.3 * normal,  # beside the middle: 0.3
        [0.0, 0.0] - 1.0 * tangent + 0.2 * normal,  # before the start: 0.2 from the tangent
        end + 2.0 * tangent - 0.4 * normal,  # past the end: 0.4 from the end tangent
        [0.0, 0.0] - 0.5 * tangent,  # on the start tangent, behind the start: 0
    ])
    np.testing.assert_allclose(cross_track(LINE, points), [0.3, 0.2, 0.4, 0.0], atol=1e-12)
    # on a circle (centre (0, 2)): the radial distance, outside or inside
    circle = Circle(radius=2.0)
    angle = np.array([0.5, 2.0, 4.0])
    radius = np.array([2.1, 1.8, 2.5])
    ring = np.column_stack([radius * np.sin(angle), 2.0 - radius * np.cos(angle)])
    np.testing.assert_allclose(cross_track(circle, ring), [0.1, 0.2, 0.5], atol=1e-12)


def test_j_r_sums_the_squared_offset_over_the_common_x_window() -> None:
    # Eq. 38 with h = 1e-4: a trailer 0.1 above y = x / 2 over x in [1, 3] sums 20001 squares
    # of 0.1; the target covers [0, 4], so the window is the trailer's.
    x = np.linspace(1.0, 3.0, 41)
    assert j_r(LINE, np.column_stack([x, x / 2 + 0.1])) == pytest.approx(20001 * 0.01, rel=1e-9)
    # a trailer on the curve but past its end: only [3, 4] counts, where the offset is x - 3
    x = np.linspace(3.0, 6.0, 3001)
    jr = j_r(LINE, np.column_stack([x, x / 2 + np.maximum(x - 3.0, 0.0) * (x <= 4.0)]))
    k = np.arange(30000, 40001) * 1e-4
    assert jr == pytest.approx(float(np.sum((k - 3.0) ** 2)), rel=1e-6)
    # with a coarser step the sum has fewer terms
    assert j_r(LINE, np.column_stack([x, x / 2 + 0.1]), step=1e-2) == pytest.approx(
        101 * 0.01, rel=1e-9)


def test_j_r_refuses_paths_that_are_not_graphs() -> None:
    with pytest.raises(PathError, match=r"needs a target curve that is a graph y\(x\)"):
        j_r(Circle(radius=1.0), np.array([[0.0, 0.0], [1.0, 1.0]]))
    with pytest.raises(PathError, match="whose x increases monotonically"):
        j_r(LINE, np.array([[0.0, 0.0], [1.0, 0.5], [0.5, 0.3]]))
    with pytest.raises(PathError, match="whose x increases monotonically"):
        j_r(LINE, np.array([[1.0, 0.5]]))


def test_curvature_error_is_omega_over_v_minus_k_where_the_robot_moves() -> None:
    path, traj = circle_run(radius=2.0, speed=0.5, laps=0.5, tractor=2.0, trailer=1.9)
    traj.data["omega"] = traj["omega"] + 0.02  # omega / v - k = 0.04 1/m
    traj.data["v"][:5] = KE_MIN_SPEED  # not moving enough: left out
    ke = curvature_error(path, traj)
    assert len(ke) == len(traj) - 5
    np.testing.assert_allclose(ke, 0.04, rtol=1e-9)


def test_speed_error_is_v_minus_the_target_at_each_sample() -> None:
    speed = RampCruise(speed=0.8, alpha=1.3)
    t = np.linspace(0.0, 5.0, 11)
    target = np.array([speed(ti)[0] for ti in t])
    traj = trajectory(t=t, v=target + 0.05 * t)
    np.testing.assert_allclose(speed_error(speed, traj), 0.05 * t, atol=1e-15)


def test_path_metrics_of_a_run_on_a_circle() -> None:
    path, traj = circle_run(radius=2.0, speed=0.5, laps=2.0, tractor=2.03, trailer=1.6)
    speed = RampCruise(speed=0.5, alpha=1.0)
    m = path_metrics(path, traj, speed)
    assert m["status"] == "ok"
    assert (m["t_end_s"], m["s_end_m"]) == (traj["t"][-1], traj["s"][-1])
    assert m["path_length_m"] == path.length
    assert m["tractor"]["cross_track_rms_m"] == pytest.approx(0.03, abs=1e-9)
    assert m["tractor"]["cross_track_max_m"] == pytest.approx(0.03, abs=1e-9)
    assert m["trailer"]["cross_track_max_m"] == pytest.approx(0.4, abs=1e-9)
    assert m["trailer"]["J_r"] is None  # a circle is no graph y(x)
    assert m["curvature_error_max_per_m"] == pytest.approx(0.0, abs=1e-12)
    dv = speed_error(speed, traj)
    assert m["speed_error_rms_mps"] == pytest.approx(math.sqrt(np.mean(dv**2)), rel=1e-12)
    assert m["speed_error_max_mps"] == pytest.approx(np.abs(dv).max(), rel=1e-12)
    assert m["circle"]["tractor_radius_m"] == pytest.approx(2.03, rel=1e-12)
    near = path.nearest(traj.tractor_xy())  # given, the tractor's nearest points are used
    assert path_metrics(path, traj, speed, near) == m
    off = path_metrics(path, traj, speed, (near[0] + 0.5, near[1]))["tractor"]
    assert off["cross_track_max_m"] == pytest.approx(0.53, abs=1e-9)
    # a graph has a J_r, and no speed target means no speed error
    x = np.linspace(0.0, 4.0, 81)
    line = path_metrics(LINE, trajectory(x=x, y=x / 2, x0=x, y0=x / 2 + 0.1, v=np.ones(81),
                                         s=x * math.hypot(1.0, 0.5)))
    assert line["trailer"]["J_r"] == pytest.approx(40001 * 0.01, rel=1e-9)
    assert "speed_error_rms_mps" not in line and "circle" not in line


def test_rms_is_the_root_of_the_mean_square() -> None:
    x = np.linspace(0.0, 4.0, 5)
    normal = np.array([-math.sin(HEADING), math.cos(HEADING)])
    offsets = np.array([0.1, -0.2, 0.3, 0.0, 0.4])
    pts = np.column_stack([x, x / 2]) + offsets[:, None] * normal
    m = path_metrics(LINE, trajectory(x=pts[:, 0], y=pts[:, 1], x0=x, y0=x / 2,
                                      s=np.arange(5.0), v=np.ones(5)))
    assert m["tractor"]["cross_track_rms_m"] == pytest.approx(
        math.sqrt(np.mean(offsets**2)), rel=1e-12)
    assert m["tractor"]["cross_track_max_m"] == pytest.approx(0.4, rel=1e-12)


def test_circle_steady_state_averages_the_last_lap_only() -> None:
    path, traj = circle_run(radius=1.5, speed=1.0, laps=3.0, tractor=1.5, trailer=1.2)
    lap = 2 * math.pi * 1.5
    early = traj["s"] < traj["s"][-1] - lap
    traj.data["x0"][early] += 5.0  # the transient before the last lap does not count
    traj.data["phi"][early] = 1.0
    traj.data["phi"][~early] = np.linspace(0.2, 0.3, int((~early).sum()))
    steady = circle_steady_state(path, traj)
    assert steady["tractor_radius_m"] == pytest.approx(1.5, rel=1e-12)
    assert steady["trailer_radius_m"] == pytest.approx(1.2, rel=1e-12)
    assert steady["trailer_radius_spread_m"] == pytest.approx(0.0, abs=1e-12)
    assert steady["hitch_angle_rad"] == pytest.approx(0.25, rel=1e-12)
    traj.data["y0"][~early] += np.linspace(0.0, 0.1, int((~early).sum()))
    assert circle_steady_state(path, traj)["trailer_radius_spread_m"] > 0.05


def test_deviation_compares_two_runs_at_equal_arc_length() -> None:
    # the same straight path sampled at different s; the second run's trailer is 0.2 m off
    # where s > 2 and its tractor 0.1 m off at s = 3.5 (a spike between its samples)
    s_a = np.linspace(0.0, 4.0, 9)
    s_b = np.linspace(0.0, 5.0, 21)
    a = trajectory(s=s_a, x=s_a, y=0 * s_a, x0=s_a - 1.0, y0=0 * s_a)
    y_b = np.where(np.isclose(s_b, 3.5), 0.1, 0.0)
    b = trajectory(s=s_b, x=s_b, y=y_b, x0=s_b - 1.0, y0=np.where(s_b > 2.0, 0.2, 0.0))
    dev = deviation(a, b)
    assert dev["tractor_max_m"] == pytest.approx(0.1, rel=1e-12)  # at b's sample, exactly
    assert dev["trailer_max_m"] == pytest.approx(0.2, rel=1e-12)
    assert deviation(b, a) == pytest.approx(dev, rel=1e-12)
    assert deviation(a, a) == {"tractor_max_m": 0.0, "trailer_max_m": 0.0}
    # however short the runs: 2 mm in common, b 5 cm off at one sample in between
    s_c = np.array([0.0, 1e-3, 2e-3])
    c = trajectory(s=s_c, x=s_c, y=[0.0, 0.05, 0.0], x0=s_c - 1.0, y0=0 * s_c)
    short = deviation(trajectory(s=s_c[::2], x=s_c[::2], y=[0.0, 0.0], x0=s_c[::2] - 1.0,
                                 y0=[0.0, 0.0]), c)
    assert short == pytest.approx({"tractor_max_m": 0.05, "trailer_max_m": 0.0}, abs=1e-15)
    # runs that drift apart: the largest distance is at the end of the common range, s = 1.5,
    # which only the shorter run samples (either run first)
    s_d, s_e = np.array([0.0, 0.7, 1.5]), np.array([0.0, 0.4, 1.1, 2.0])
    d = trajectory(s=s_d, x=s_d, y=0 * s_d, x0=s_d - 1.0, y0=0 * s_d)
    e = trajectory(s=s_e, x=s_e, y=0.1 * s_e, x0=s_e - 1.0, y0=0.2 * s_e)
    for first, second in ((d, e), (e, d)):
        assert deviation(first, second) == pytest.approx(
            {"tractor_max_m": 0.15, "trailer_max_m": 0.3}, rel=1e-12)
    with pytest.raises(ValueError, match="arc length s never decreases"):
        deviation(a, trajectory(s=s_a[::-1], x=s_a, y=s_a, x0=s_a, y0=s_a))
    with pytest.raises(ValueError, match="arc length s never decreases"):
        deviation(trajectory(s=s_a[::-1], x=s_a, y=s_a, x0=s_a, y0=s_a), a)


def test_contact_metrics_read_the_contact_columns_and_are_empty_without_them() -> None:
    assert contact_metrics(trajectory(t=np.zeros(3))) == {}
    slips = {"lat_slip_a": [1e-4, -3e-4, 2e-4], "lat_slip_b": [0.0, 1e-4, -1e-4]}
    traj = trajectory(t=np.zeros(3), **slips, long_slip_a=[0.0, 2e-5, 0.0],
                      friction_use_a=[0.1, 0.5, 0.2], friction_use_b=[0.7, 0.1, 0.0],
                      gear_residual=[1e-6, -4e-6, 2e-6])
    m = contact_metrics(traj)
    assert m["max_lateral_slip_mps"] == pytest.approx(3e-4)
    assert m["rms_lateral_slip_mps"] == pytest.approx(math.sqrt(16e-8 / 6), rel=1e-12)
    assert (m["max_lat_slip_a"], m["max_lat_slip_b"]) == (pytest.approx(3e-4),
                                                          pytest.approx(1e-4))
    assert m["max_longitudinal_slip_mps"] == pytest.approx(2e-5)
    assert m["rms_longitudinal_slip_mps"] == pytest.approx(math.sqrt(4e-10 / 3), rel=1e-12)
    assert m["max_friction_use"] == 0.7
    assert m["max_gear_residual_rad"] == pytest.approx(4e-6)


def test_the_metrics_edge_cases_standing_still_two_samples_and_no_motion() -> None:
    from ttwr_mj.core import metrics

    assert math.isnan(metrics._rms(np.empty(0)))  # nothing to average: NaN, not 0
    # a line off the origin: only the end has points beyond it
    line = Polynomial((1.0, 0.5), (0.0, 4.0))  # y = 1 + x / 2
    tangent = np.array([math.cos(HEADING), math.sin(HEADING)])
    normal = np.array([-tangent[1], tangent[0]])
    beyond = np.array([4.0, 3.0]) + 1.5 * tangent + 0.25 * normal
    np.testing.assert_allclose(cross_track(line, beyond[None, :]), [0.25], atol=1e-12)
    # J_r of a two-sample trailer path; equal x twice is no graph
    two = np.array([[1.0, 1.6], [3.0, 2.6]])
    assert j_r(line, two) == pytest.approx(20001 * 0.01, rel=1e-9)
    with pytest.raises(PathError) as err:
        j_r(line, np.array([[1.0, 1.5], [1.0, 1.6], [2.0, 2.0]]))
    assert str(err.value) == "J_r (Eq. 38) needs a trailer path whose x increases monotonically"
    with pytest.raises(PathError) as err:
        j_r(Circle(radius=1.0), two)
    assert str(err.value) == "J_r (Eq. 38) needs a target curve that is a graph y(x)"
    # a robot that stood still for a while has repeated s: a run, not an error
    s = np.array([0.0, 0.5, 0.5, 1.0, 2.0])
    a = trajectory(s=s, x=s, y=1.0 + 0 * s, x0=s - 1.0, y0=2.0 + 0 * s)
    b = trajectory(s=s, x=s, y=1.2 + 0 * s, x0=s - 1.0, y0=2.5 + 0 * s)
    dev = deviation(a, b)
    assert dev == pytest.approx({"tractor_max_m": 0.2, "trailer_max_m": 0.5}, rel=1e-12)
    assert deviation(b, a) == pytest.approx(dev, rel=1e-12)
    with pytest.raises(ValueError) as err:
        deviation(a, trajectory(s=s[::-1], x=s, y=s, x0=s, y0=s))
    assert str(err.value) == "deviation needs runs whose arc length s never decreases"
    # a run that never moved faster than KE_MIN_SPEED has no curvature error at all
    x = np.linspace(0.0, 4.0, 5)
    still = path_metrics(LINE, trajectory(x=x, y=x / 2, x0=x, y0=x / 2 + 0.1, s=x,
                                          v=np.full(5, 0.5 * KE_MIN_SPEED)))
    assert still["curvature_error_max_per_m"] is None
    assert still["trailer"]["cross_track_rms_m"] == pytest.approx(
        0.1 * math.cos(HEADING), rel=1e-9)


def test_cross_track_measures_a_tight_arc_radially_away_from_its_ends() -> None:
    # an arc of 4 rad on R = 0.3 m turns by more than half a turn within its last metre: a
    # point beside it 0.975 m (3.25 rad) before the end lies past the end's tangent line, yet
    # its distance is the radial one (only a foot at the end itself uses the end's tangent)
    arc = Circle.arc(0.3, 4.0)
    cx, cy = arc.center
    angle = 4.0 - 3.25
    point = np.array([[cx + 0.35 * math.sin(angle), cy - 0.35 * math.cos(angle)]])
    end, heading = arc.position(arc.length), float(arc.heading(arc.length))
    assert (point[0] - end) @ [math.cos(heading), math.sin(heading)] > 0.0
    np.testing.assert_allclose(cross_track(arc, point), [0.05], atol=1e-12)


def test_path_covered_is_the_tractors_progress_along_the_path_not_its_odometry() -> None:
    # a run that stopped at (3, 1.5) on the 4.47 m line y = x / 2 has covered 3.354 m of it,
    # whatever its odometry says: 1.5 m (a wheel that skidded backwards) or 1.5 L (a skid)
    length = LINE.length
    x = np.linspace(0.0, 3.0, 31)
    for s_end in (1.5, 1.5 * length):
        partial = path_metrics(LINE, trajectory(x=x, y=x / 2, x0=x, y0=x / 2,
                                                s=np.linspace(0.0, s_end, 31)))
        assert partial["path_covered"] == pytest.approx(math.hypot(3.0, 1.5) / length,
                                                        rel=1e-9)
        assert partial["s_end_m"] == s_end


def test_progress_is_the_nearest_path_point_followed_lap_by_lap_and_never_back() -> None:
    # two laps of a circle of radius 1 m, P d = 5 cm outside it: progress is the arc length
    # to within the polyline's error (the foot of a point d out on a chord of PROGRESS_STEP
    # = 2 mm moves along it by up to d PROGRESS_STEP / (2 R) = 5e-5 m; 1e-4 allows twice
    # that), never the other lap's, and it holds still while P reverses
    circle = Circle(radius=1.0, laps=2.0)
    s = np.linspace(0.0, circle.length, 400)
    centre = np.asarray(circle.center)
    out = centre + 1.05 * (circle.position(s) - centre)
    np.testing.assert_allclose(progress(circle, out), s, atol=1e-4)
    back = np.concatenate([out[:200], out[199:150:-1]])  # back by a quarter lap
    got = progress(circle, back)
    assert np.all(np.diff(got) >= 0.0)
    np.testing.assert_allclose(got[200:], s[199], atol=1e-4)


@pytest.mark.parametrize("case", ["tracking", "laps and reversal", "jumps"])
def test_progress_of_a_whole_run_is_its_points_taken_one_by_one_bit_for_bit(case: str) -> None:
    # Progress.extend runs the feet's running maximum at once while every foot is within
    # reach; it must give what update, one point at a time, gives: on a run that tracks, on
    # two laps with a reversal (the other lap's feet out of reach), and on points that jump
    # off the path and back (the window searched)
    rng = np.random.default_rng(7)
    circle = Circle(radius=1.0, laps=2.0 if case == "laps and reversal" else 1.0)
    s = np.linspace(0.0, circle.length, 3000)
    centre = np.asarray(circle.center)
    points = centre + (1.0 + 0.02 * rng.standard_normal((len(s), 1))) * (
        circle.position(s) - centre)
    if case == "laps and reversal":
        points = np.concatenate([points[:2000], points[1999:1200:-1], points[1200:]])
    elif case == "jumps":
        far = rng.choice(len(points), 40, replace=False)
        points[far] += rng.uniform(-1.5, 1.5, (40, 2))
    feet = circle.nearest(points)[1]
    one_by_one = Progress(circle)
    expected = [one_by_one.update(p, f) for p, f in zip(points.tolist(), feet.tolist(),
                                                         strict=True)]
    whole = Progress(circle)
    assert whole.extend(points[:1000], feet[:1000]) + whole.extend(points[1000:], feet[1000:]) \
        == expected  # in two calls, as the Gymnasium environment's state carries over
    assert progress(circle, points).tolist() == expected


def test_progress_at_the_paths_end_stays_there_without_searching_the_laps_after_it(
        monkeypatch: pytest.MonkeyPatch) -> None:
    # a run that drives on around a one-lap circle for 1.5 laps more (the circle preset
    # runs several laps of its path): past the end every foot is on the first lap, out of
    # reach of the progress, and progress = min(max(length, foot), length) = length exactly,
    # so the points after the end need no window search; before it, the searches and values
    # are those of a Progress that searches every point
    circle = Circle(radius=1.0)
    s = np.linspace(0.0, 2.5 * circle.length, 2500)
    centre = np.asarray(circle.center)
    points = centre + 1.02 * (Circle(radius=1.0, laps=2.5).position(s) - centre)
    feet = circle.nearest(points)[1]
    searched: list[float] = []
    search = Progress._search

    def counted(self: Progress, at: float, pt: tuple[float, float], reach: float) -> float:
        searched.append(at)
        return search(self, at, pt, reach)

    monkeypatch.setattr(Progress, "_search", counted)
    got = progress(circle, points, (None, feet))
    end = int(np.argmax(got >= circle.length))
    assert 0 < end < 1100 and got[end] == circle.length
    assert all(value == circle.length for value in got[end:].tolist())
    assert all(at < circle.length for at in searched)  # none from the end on
    monkeypatch.setattr(Progress, "_walk", _searching_walk)
    assert progress(circle, points, (None, feet)).tolist() == got.tolist()


def _searching_walk(self: Progress, points: list[list[float]], feet: list[float]
                    ) -> list[float]:
    """Progress's walk as it was before it stopped at the path's end: every point whose
    foot is out of reach searched, even at the end (the reference of the test above)."""
    s, (x0, y0), out = self.s, self._pt, []
    for (x, y), foot in zip(points, feet, strict=True):
        reach = math.hypot(x - x0, y - y0) + PROGRESS_REACH
        if abs(foot - s) > reach:
            foot = self._search(s, (x, y), reach)
        s = min(max(s, foot), self.path.length)
        x0, y0 = x, y
        out.append(s)
    self.s, self._pt = s, [x0, y0]
    return out


def test_j_r_outside_the_targets_x_range_is_refused_with_the_whole_message() -> None:
    with pytest.raises(PathError) as err:
        j_r(LINE, np.array([[5.0, 0.0], [6.0, 0.5]]))
    assert str(err.value) == (
        "J_r (Eq. 38): the trailer's path covers none of the target's x range")
