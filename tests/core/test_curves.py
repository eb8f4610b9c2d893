"""Reference curves: arc length, curvature, inversion, nearest point, validation."""

from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from scipy.integrate import quad

from ttwr_mj.core.curves import Circle, CompositeCurve, Curve, Cycloid, Polynomial, WaypointSpline
from ttwr_mj.core.errors import PathError

C8 = math.cos(math.pi / 8)


def cycloid_k(s: np.ndarray) -> np.ndarray:
    """Closed-form curvature of Eq. 34 in arc length (corrected form of the paper's k(s))."""
    return -1.0 / np.sqrt(16.0 - (4.0 * C8 - s) ** 2)


@pytest.fixture(scope="module")
def cycloid() -> Cycloid:
    return Cycloid()


@pytest.fixture(scope="module")
def poly() -> Polynomial:
    return Polynomial()


# -- cycloid (Section 6.1) ------------------------------------------------------------------

def test_cycloid_length_is_8cos_pi_8(cycloid):
    assert cycloid.length == pytest.approx(8.0 * C8, rel=1e-12, abs=0)
    assert abs(cycloid.length - 8.0 * C8) < 1e-9 * 8.0 * C8


def test_cycloid_curvature_matches_closed_form(cycloid):
    s = np.linspace(0.0, cycloid.length, 13)
    np.testing.assert_allclose(cycloid.curvature(s), cycloid_k(s), atol=1e-6, rtol=0)
    # the paper's printed k(s), without the factor s in 8 s cos(pi/8), is a different curve
    printed = -1.0 / math.sqrt(16 - 16 * C8**2 - 2.0**2 + 8 * C8)
    assert abs(float(cycloid.curvature(2.0)) - printed) > 0.1


def test_cycloid_curvature_rate_matches_finite_difference_of_closed_form(cycloid):
    s = np.linspace(0.05, cycloid.length - 0.05, 11)
    h = 1e-5
    fd = (cycloid_k(s + h) - cycloid_k(s - h)) / (2 * h)
    np.testing.assert_allclose(cycloid.curvature_rate(s), fd, atol=1e-7, rtol=0)


def test_cycloid_position_is_exact_at_the_analytic_arc_length(cycloid):
    t = np.linspace(0.0, 1.5 * math.pi, 17)
    s = 4 * C8 - 4 * np.cos(t / 2 + math.pi / 8)  # paper, after Eq. 35
    expected = np.stack([t + math.pi / 4 - np.sin(t + math.pi / 4),
                         1 - np.cos(t + math.pi / 4)], axis=-1)
    np.testing.assert_allclose(cycloid.position(s), expected, atol=1e-12)


def test_cycloid_starts_with_heading_3pi_8(cycloid):
    x, y, theta = cycloid.start_pose()
    assert theta == pytest.approx(3 * math.pi / 8, abs=1e-12)
    assert (x, y) == pytest.approx((math.pi / 4 - math.sin(math.pi / 4),
                                    1 - math.cos(math.pi / 4)), abs=1e-12)
    # the tangent turns clockwise by the whole arc: heading at the end is 3pi/8 - 3pi/4
    assert cycloid.heading(cycloid.length) == pytest.approx(-3 * math.pi / 8, abs=1e-12)


@pytest.mark.parametrize(("D", "H"), [(3.0, 1.5), (2.0, 1.2), (50.0, 0.5)])
def test_cycloid_from_span_round_trips(D, H):
    c = Cycloid.from_span(D, H)
    assert c.c1 * (math.pi - c.c3 + math.sin(c.c3)) == pytest.approx(D, rel=1e-12)
    assert c.c1 * (1 + math.cos(c.c3)) == pytest.approx(H, rel=1e-12)
    # geometrically: the apex (tau = pi, half way along) is D to the right and H above the start
    x0, y0, _ = c.start_pose()
    apex = c.position(c.length / 2)
    assert apex == pytest.approx([x0 + D, y0 + H], abs=1e-9)
    assert c.length == pytest.approx(8 * c.c1 * math.cos(c.c3 / 2), rel=1e-12)


def test_cycloid_from_span_paper_parameters():
    D = math.pi - math.pi / 4 + math.sin(math.pi / 4)
    H = 1 + math.cos(math.pi / 4)
    c = Cycloid.from_span(D, H)
    assert (c.c1, c.c3) == pytest.approx((1.0, math.pi / 4), abs=1e-12)


@pytest.mark.parametrize("ratio", [math.pi / 2, 1.0, 0.1])
def test_cycloid_from_span_unreachable_ratio(ratio):
    with pytest.raises(PathError, match=r"D/H = .* not reachable.*D/H > pi/2"):
        Cycloid.from_span(ratio, 1.0)


def test_cycloid_from_span_rejects_non_positive_span():
    with pytest.raises(PathError, match=r"from_span\.H = -1\.0 .* > 0"):
        Cycloid.from_span(2.0, -1.0)


# -- polynomial (Section 6.2) ---------------------------------------------------------------

def test_polynomial_length_against_quad(poly):
    exact, _ = quad(lambda t: math.sqrt(1 + (0.6 * t - 0.06 * t * t) ** 2), 0, 10,
                    epsabs=1e-13, epsrel=1e-13, limit=200)
    assert poly.length == pytest.approx(exact, rel=1e-11)


def test_polynomial_is_a_graph_y_of_x(poly):
    graph = poly.graph()
    assert graph is not None
    x, y = graph
    assert x[0] == 0.0 and x[-1] == pytest.approx(10.0)
    np.testing.assert_allclose(y, 0.3 * x**2 - 0.02 * x**3, atol=1e-12)
    xq = np.array([0.0, 0.37, 2.5, 7.9, 10.0])
    np.testing.assert_allclose(poly.y_of_x(xq), 0.3 * xq**2 - 0.02 * xq**3, atol=1e-12)
    assert np.interp(5.123, x, y) == pytest.approx(0.3 * 5.123**2 - 0.02 * 5.123**3, abs=1e-6)


def test_polynomial_curvature_is_graph_formula(poly):
    s = np.linspace(0, poly.length, 21)
    x = poly.position(s)[:, 0]
    d1, d2 = 0.6 * x - 0.06 * x**2, 0.6 - 0.12 * x
    np.testing.assert_allclose(poly.curvature(s), d2 / (1 + d1**2) ** 1.5, atol=1e-12)


def test_non_graph_has_no_y_of_x():
    circle = Circle(radius=1.0)
    assert circle.graph() is None
    with pytest.raises(PathError, match="not a graph"):
        circle.y_of_x(0.5)


# -- circle (Section 6.3) -------------------------------------------------------------------

@pytest.mark.parametrize("turn", ["left", "right"])
def test_circle_curvature_and_quarter_lap(turn):
    r = math.sqrt(2)
    c = Circle(radius=r, turn=turn)
    sign = 1 if turn == "left" else -1
    assert c.length == pytest.approx(2 * math.pi * r, rel=1e-13)
    assert c.center == (0.0, sign * r)
    s = np.linspace(0, c.length, 50)
    np.testing.assert_allclose(c.curvature(s), sign / r, rtol=1e-12)
    np.testing.assert_allclose(c.curvature_rate(s), 0.0, atol=1e-10)
    assert c.position(c.length / 4) == pytest.approx([r, sign * r], abs=1e-12)
    assert c.heading(c.length / 4) == pytest.approx(sign * math.pi / 2, abs=1e-12)


def test_circle_nearest_gives_radial_distance():
    r = math.sqrt(2)
    c = Circle(radius=r)
    cx, cy = c.center
    angles = np.array([0.3, 1.0, 2.5, 4.0])
    pts = np.stack([cx + (r + 0.3) * np.sin(angles), cy - (r + 0.3) * np.cos(angles)], axis=1)
    dist, s = c.nearest(pts)
    np.testing.assert_allclose(dist, 0.3, atol=1e-9)
    np.testing.assert_allclose(s, r * angles, atol=1e-9)


def test_heading_is_unwrapped_over_several_laps():
    c = Circle(radius=1.0, laps=1.5)
    assert c.heading(c.length) == pytest.approx(3 * math.pi, abs=1e-9)
    theta = c.heading(np.linspace(0, c.length, 1000))
    assert np.all(np.diff(theta) > 0)


def test_arc_is_a_partial_circle():
    a = Circle.arc(2.0, math.pi / 3, turn="right")
    assert a.length == pytest.approx(2.0 * math.pi / 3)
    assert a.heading(a.length) == pytest.approx(-math.pi / 3, abs=1e-12)


# -- waypoint spline ------------------------------------------------------------------------

WAYPOINTS = np.array([[0.0, 0.0], [1.0, 0.5], [2.0, 0.0], [3.0, -1.0], [4.5, 0.0]])


def test_waypoint_spline_passes_through_waypoints():
    w = WaypointSpline(WAYPOINTS)
    dist, s = w.nearest(WAYPOINTS)
    np.testing.assert_allclose(dist, 0.0, atol=1e-9)
    assert np.all(np.diff(s) > 0) and s[0] == 0.0 and s[-1] == pytest.approx(w.length)
    np.testing.assert_allclose(w.position(s), WAYPOINTS, atol=1e-9)
    assert w.curvature_jumps() == []


def test_closed_spline_returns_to_start():
    square = [[0, 0], [1, 0], [1, 1], [0, 1]]
    w = WaypointSpline(square, closed=True)
    # a last point equal to the first is the same closed curve
    assert WaypointSpline([*square, [0, 0]], closed=True).length == pytest.approx(w.length,
                                                                              rel=1e-15)
    assert len(WaypointSpline([*square, [0, 0]], closed=True).points) == 4
    # ... but an open spline keeps it: a loop back to the start
    assert len(WaypointSpline([*square, [0, 0]]).points) == 5
    with pytest.raises(ValueError, match="read-only"):
        w.points[0, 0] = 5.0
    assert w.position(w.length) == pytest.approx([0.0, 0.0], abs=1e-12)
    assert w.heading(w.length) - w.heading(0.0) == pytest.approx(2 * math.pi, abs=1e-9)
    assert w.curvature(0.0) == pytest.approx(w.curvature(w.length), abs=1e-9)


def test_waypoint_spline_needs_three_points():
    with pytest.raises(PathError, match=r"points has 2 point\(s\): at least 3"):
        WaypointSpline([[0, 0], [1, 1]])


def test_waypoint_spline_rejects_duplicates_and_cusps():
    with pytest.raises(PathError) as err:
        WaypointSpline([[0, 0], [1, 1], [1, 1], [2, 0]])
    assert str(err.value) == ("WaypointSpline.points[1] and points[2] coincide at [1.0, 1.0]: "
                              "consecutive waypoints must be distinct")
    # within 1e-12 of the path's total chord counts as the same point, on any scale
    with pytest.raises(PathError, match=r"points\[1\] and points\[2\] coincide"):
        WaypointSpline([[0, 0], [1, 1], [1 + 5e-13, 1], [2, 0]])
    with pytest.raises(PathError, match=r"points\[1\] and points\[2\] coincide"):
        WaypointSpline([[0, 0], [0.1, 0.1], [0.1 + 2e-13, 0.1], [0.2, 0]])
    small = WaypointSpline([[0, 0], [0.1, 0.1], [0.1 + 5e-13, 0.1], [0.2, 0]])  # 1.7e-12 of it
    assert small.length == pytest.approx(0.2976, abs=1e-4)
    with pytest.raises(PathError, match=r"speed .* vanishes at t = "):
        WaypointSpline([[0, 0], [1, 0], [2, 0], [1, 0]])  # reverses along the x axis


def test_waypoint_spline_from_csv(tmp_path):
    good = tmp_path / "route.csv"
    good.write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in WAYPOINTS) + "\n")
    w = WaypointSpline.from_csv(good)
    np.testing.assert_array_equal(w.points, WAYPOINTS)
    assert w.closed is False and WaypointSpline.from_csv(good, closed=True).closed is True
    headerless = tmp_path / "plain.csv"
    headerless.write_text("\n".join(f"{x},{y}" for x, y in WAYPOINTS))
    assert WaypointSpline.from_csv(headerless).length == pytest.approx(w.length, rel=1e-15)


@pytest.mark.parametrize(("content", "reason"), [
    ("x,y\n1.0,2.0\n", "at least 3"),
    ("x,y\n0,0\n1,one\n2,0\n", "row 2"),
    ("0,0,0\n1,1,1\n2,0,0\n", "row 1"),
])
def test_bad_csv_names_the_file(tmp_path, content, reason):
    bad = tmp_path / "bad_route.csv"
    bad.write_text(content)
    with pytest.raises(PathError, match=rf"bad_route\.csv.*{reason}"):
        WaypointSpline.from_csv(bad)


def test_missing_csv_names_the_file(tmp_path):
    with pytest.raises(PathError, match=r"nowhere\.csv"):
        WaypointSpline.from_csv(tmp_path / "nowhere.csv")


# -- composite ------------------------------------------------------------------------------

def test_composite_is_continuous_and_reports_curvature_jump():
    line = Polynomial((0.0, 0.0, 0.01), (0.0, 2.0))  # nearly straight
    arc = Circle.arc(1.0, math.pi / 2, turn="left")
    comp = CompositeCurve([line, arc])
    joint = line.length
    assert comp.length == pytest.approx(line.length + arc.length, rel=1e-13)
    eps = 1e-7
    before, after = comp.position(joint - eps), comp.position(joint + eps)
    assert np.linalg.norm(after - before) == pytest.approx(2 * eps, rel=1e-3)
    assert comp.heading(joint + eps) - comp.heading(joint - eps) == pytest.approx(0, abs=1e-6)
    # the arc starts where the polynomial ends, with its end heading
    end_heading = float(line.heading(line.length))
    assert comp.position(joint) == pytest.approx(line.position(line.length), abs=1e-12)
    assert comp.heading(comp.length) == pytest.approx(end_heading + math.pi / 2, abs=1e-12)
    (s_jump, jump), = comp.curvature_jumps()
    assert s_jump == pytest.approx(joint, abs=1e-12)
    assert jump == pytest.approx(1.0 - float(line.curvature(line.length)), abs=1e-12)
    assert comp.curvature(joint - 1e-6) == pytest.approx(line.curvature(line.length), abs=1e-5)
    assert comp.curvature(joint + 1e-6) == pytest.approx(1.0, abs=1e-9)
    json.dumps(comp.describe())


def test_composite_needs_segments():
    with pytest.raises(PathError, match="segments"):
        CompositeCurve([])
    with pytest.raises(PathError, match=r"segments\[1\]"):
        CompositeCurve([Circle(), "not a path"])


# -- table lookup and generic API -----------------------------------------------------------

def test_curvature_at_matches_vectorised_curvature(cycloid):
    rng = np.random.default_rng(0)
    s = rng.uniform(0, cycloid.length, 200)
    k_exact, dk_exact = cycloid.curvature(s), cycloid.curvature_rate(s)
    ds, k_tab, dk_tab = cycloid.curvature_table()
    assert ds <= 1e-3 and len(k_tab) == len(dk_tab) >= 20001
    # linear interpolation error bound ds^2/8 max|f''|, f'' estimated from the table itself
    tol_k = 1.1 * np.max(np.abs(np.diff(k_tab, 2))) / 8 + 1e-12
    tol_dk = 1.1 * np.max(np.abs(np.diff(dk_tab, 2))) / 8 + 1e-12
    assert tol_k < 1e-6 and tol_dk < 1e-5
    for si, ke, dke in zip(s, k_exact, dk_exact, strict=True):
        k, dk = cycloid.curvature_at(float(si))
        assert type(k) is float and type(dk) is float
        assert k == pytest.approx(ke, abs=tol_k)
        assert dk == pytest.approx(dke, abs=tol_dk)
    grid = ds * np.arange(len(k_tab))
    np.testing.assert_allclose(np.interp(s, grid, k_tab), k_exact, atol=tol_k)


def test_curvature_at_clamps_and_rejects_nan(cycloid):
    assert cycloid.curvature_at(-1.0) == cycloid.curvature_at(0.0)
    assert cycloid.curvature_at(1e9) == cycloid.curvature_at(cycloid.length)
    assert cycloid.curvature_at(0.0)[0] == pytest.approx(cycloid_k(0.0), abs=1e-12)
    with pytest.raises(PathError, match="curvature_at"):
        cycloid.curvature_at(float("nan"))


def test_sample_and_clamping(poly):
    s, pts = poly.sample(0.01)
    assert s[0] == 0.0 and s[-1] == poly.length and np.max(np.diff(s)) <= 0.01
    assert pts.shape == (len(s), 2)
    assert poly.position(-5.0) == pytest.approx(poly.position(0.0))
    assert poly.position(1e3) == pytest.approx([10.0, 0.3 * 100 - 0.02 * 1000])
    assert poly.position(np.zeros((3, 4))).shape == (3, 4, 2)


def test_nearest_off_the_ends_and_off_the_curve(poly):
    dist, s = poly.nearest(np.array([[-1.0, 0.0], [11.0, 10.0]]))
    assert s == pytest.approx([0.0, poly.length])
    assert dist == pytest.approx([1.0, 1.0], abs=1e-9)
    # a point on the normal of s = 4 at 0.2 m
    s0 = 4.0
    theta = float(poly.heading(s0))
    p = poly.position(s0) + 0.2 * np.array([-math.sin(theta), math.cos(theta)])
    dist, s = poly.nearest(p[None, :])
    assert dist[0] == pytest.approx(0.2, abs=1e-9) and s[0] == pytest.approx(s0, abs=1e-8)


def test_describe_is_json_and_complete(cycloid):
    d = json.loads(json.dumps(cycloid.describe()))
    assert d == {"kind": "Cycloid", "c1": 1.0, "c2": 1.0, "c3": math.pi / 4,
                 "length": cycloid.length}
    assert json.loads(json.dumps(Polynomial().describe()))["coefficients"] == [0, 0, 0.3, -0.02]


class _SemicubicalParabola(Curve):
    """r(t) = (t^3, t^2): a cusp at t = 0."""

    def __init__(self) -> None:
        super().__init__(-1.0, 1.0)

    def _derivative(self, t, order):
        t = np.asarray(t, dtype=float)
        x = (t**3, 3 * t**2, 6 * t, 6 + 0 * t)[order]
        y = (t**2, 2 * t, 2 + 0 * t, 0 * t)[order]
        return np.stack([x, y], axis=-1)

    def _params(self):
        return {}


def test_base_class_rejects_a_cusp_and_names_t():
    with pytest.raises(PathError, match=r"_SemicubicalParabola: the speed .* vanishes") as err:
        _SemicubicalParabola()
    t_cusp = float(re.search(r"at t = (\S+) ", str(err.value)).group(1))
    assert abs(t_cusp) < 1e-6


@pytest.mark.parametrize(("make", "name"), [
    (lambda: Cycloid(c1=0.0), "c1"),
    (lambda: Cycloid(c2=-1.0), "c2"),
    (lambda: Cycloid(c3=math.pi), "c3"),
    (lambda: Cycloid(c3=float("nan")), "c3"),
    (lambda: Polynomial(coefficients=()), "coefficients"),
    (lambda: Polynomial(coefficients=(1.0, "a")), r"coefficients\[1\]"),
    (lambda: Polynomial(t_range=(2.0, 1.0)), "t_range"),
    (lambda: Polynomial(t_range=(0.0, math.inf)), r"t_range\[1\]"),
    (lambda: Circle(radius=0.0), "radius"),
    (lambda: Circle(laps=-1.0), "laps"),
    (lambda: Circle(turn="up"), "turn"),
    (lambda: Circle.arc(1.0, 0.0), "angle"),
    (lambda: WaypointSpline(np.zeros((4, 3))), "points"),
    (lambda: Polynomial().sample(0.0), "ds"),
])
def test_invalid_arguments_name_the_parameter(make, name):
    with pytest.raises(PathError, match=name):
        make()


# -- every refusal says what was typed, the value and the valid range ------------------------

@pytest.mark.parametrize(("make", "message"), [
    (lambda: Circle(radius=0.0), "Circle.radius = 0.0 is out of range: must be > 0"),
    (lambda: Circle(laps=-1.0), "Circle.laps = -1.0 is out of range: must be > 0"),
    (lambda: Circle(turn="up"), "Circle.turn = 'up' is not one of left, right"),
    (lambda: Circle.arc(1.0, 0.0), "Circle.arc.angle = 0.0 is out of range: must be > 0"),
    (lambda: Cycloid(c1=0.0), "Cycloid.c1 = 0.0 is out of range: must be > 0"),
    (lambda: Cycloid(c2=-1.0), "Cycloid.c2 = -1.0 is out of range: must be > 0"),
    (lambda: Cycloid(c3=math.nan), "Cycloid.c3 = nan must be a finite number"),
    (lambda: Cycloid(c3=0.0), "Cycloid.c3 = 0.0 is out of range: must be in (0, pi)"),
    (lambda: Cycloid.from_span(0.0, 1.0),
     "Cycloid.from_span.D = 0.0 is out of range: must be > 0"),
    (lambda: Cycloid.from_span(1.0, -1.0),
     "Cycloid.from_span.H = -1.0 is out of range: must be > 0"),
    (lambda: Cycloid.from_span(1.0, 1.0),
     "Cycloid.from_span: D/H = 1.0 (D = 1.0, H = 1.0) is not reachable: Eq. 33 has a "
     "solution with c1 > 0, c3 in (0, pi) only for D/H > pi/2 = 1.570796"),
    (lambda: Cycloid.from_span(1e30, 1e-30),
     "Cycloid.from_span: D/H = 1e+60 needs c3 = 3.141592653589793, not representable in "
     "(0, pi): choose D/H further from pi/2"),
    (lambda: Polynomial(coefficients=()),
     "Polynomial.coefficients = () must hold at least one coefficient"),
    (lambda: Polynomial(coefficients=5),
     "Polynomial.coefficients = 5 must be a sequence of numbers"),
    (lambda: Polynomial(coefficients=(1.0, "a")),
     "Polynomial.coefficients[1] = 'a' must be a finite number"),
    (lambda: Polynomial(t_range=(1.0, 1.0)),
     "Polynomial.t_range = (1.0, 1.0) must be increasing: t0 < t1"),
    (lambda: Polynomial(t_range=5), "Polynomial.t_range = 5 must be a pair (t0, t1)"),
    (lambda: Polynomial(t_range=(math.nan, 1.0)),
     "Polynomial.t_range[0] = nan must be a finite number"),
    (lambda: Polynomial(t_range=(0.0, math.inf)),
     "Polynomial.t_range[1] = inf must be a finite number"),
    (lambda: WaypointSpline(np.zeros((4, 3))),
     "WaypointSpline.points has shape (4, 3): must be (N, 2) with N >= 3"),
    (lambda: WaypointSpline([[0, 0], [math.nan, 1], [2, 2]]),
     "WaypointSpline.points must be finite"),
    (lambda: WaypointSpline("abc"), "WaypointSpline.points must be an (N, 2) array of numbers"),
    (lambda: WaypointSpline([[0, 0], [1, 0], [0, 0]], closed=True),
     "WaypointSpline.points has 2 point(s): at least 3 are needed"),
    (lambda: WaypointSpline([[0, 0], [0, 0]], closed=True),
     "WaypointSpline.points has 1 point(s): at least 3 are needed"),
    (lambda: WaypointSpline([[0, 0]], closed=True),
     "WaypointSpline.points has 1 point(s): at least 3 are needed"),
    (lambda: CompositeCurve([]), "CompositeCurve.segments = () is empty: need at least one Curve"),
    (lambda: CompositeCurve([Circle(), "x"]), "CompositeCurve.segments[1] = 'x' is not a Curve"),
    (lambda: Circle().nearest(np.zeros((3, 3))),
     "Circle.nearest: points must be finite with shape (N, 2), got shape (3, 3)"),
    (lambda: Circle().nearest(np.array([[math.nan, 0.0]])),
     "Circle.nearest: points must be finite with shape (N, 2), got shape (1, 2)"),
    (lambda: Circle().nearest(1.0),
     "Circle.nearest: points must be finite with shape (N, 2), got shape ()"),
    (lambda: Circle().curvature_at(math.nan),
     "Circle.curvature_at: s = nan must be a finite number"),
    (lambda: Circle().position(math.nan), "Circle: arc length s must be finite, got array(nan)"),
    (lambda: Polynomial().y_of_x(math.nan),
     "Polynomial.y_of_x: x must be finite, got array(nan)"),
    (lambda: Circle().y_of_x(0.5),
     "Circle.y_of_x: the curve is not a graph y(x) (x(s) is not strictly increasing)"),
    (lambda: Polynomial().sample(0.0), "Polynomial.sample.ds = 0.0 is out of range: must be > 0"),
], ids=lambda v: v if isinstance(v, str) else "")
def test_a_refusal_names_the_parameter_the_value_and_the_range(make, message):
    with pytest.raises(PathError) as err:
        make()
    assert str(err.value) == message


class _Parametric(Curve):
    """A test curve from given r(t) and derivatives on [t0, t1]."""

    def __init__(self, t0, t1, derivatives):
        self._d = derivatives
        super().__init__(t0, t1)

    def _derivative(self, t, order):
        return self._d(np.asarray(t, dtype=float), order)

    def _params(self):
        return {}


def _still(t, order):
    return np.zeros((*np.shape(t), 2))


def _breaks_down(t, order):
    """A line whose derivatives are NaN past t = 0.5."""
    broken = np.where(t > 0.5, np.nan, 1.0)
    x = (t, broken, 0 * broken, 0 * broken)[order]
    return np.stack([x, 0 * t], axis=-1)


@pytest.mark.parametrize(("t0", "t1", "derivatives", "message"), [
    (1.0, 1.0, _still, "_Parametric: parameter range [1.0, 1.0] must be finite, t0 < t1"),
    (0.0, math.inf, _still, "_Parametric: parameter range [0.0, inf] must be finite, t0 < t1"),
    (math.nan, 1.0, _still, "_Parametric: parameter range [nan, 1.0] must be finite, t0 < t1"),
    (0.0, 1.0, _still, "_Parametric: the curve has zero length"),
])
def test_a_curve_that_cannot_be_used_is_refused(t0, t1, derivatives, message):
    with pytest.raises(PathError) as err:
        _Parametric(t0, t1, derivatives)
    assert str(err.value) == message


def test_a_speed_that_is_not_finite_is_refused_at_the_first_node_where_it_fails():
    from ttwr_mj.core.curves.base import _GL_X

    edges = np.linspace(0.0, 1.0, Curve.QUAD_PANELS + 1)
    nodes = (edges[:-1, None] + 0.5 * np.diff(edges)[:, None] * (_GL_X + 1.0)).ravel()
    first = nodes[nodes > 0.5].min()
    with pytest.raises(PathError) as err:
        _Parametric(0.0, 1.0, _breaks_down)
    assert str(err.value) == f"_Parametric: r'(t) is not finite at t = {first:.9g}"


def test_a_cusp_between_the_sample_nodes_is_found_by_the_refinement():
    # r = ((t - c)^3, (t - c)^2): the speed vanishes at t = c only, between the quadrature
    # nodes (the nearest is ~1e-5 away, where the speed 2e-5 is above the floor of 1e-6 x the
    # mean speed): only the bounded minimisation finds it, to its 1e-13 x (t1 - t0).
    c = 0.12345678901

    def cusp(t, order):
        u = t - c
        x = (u**3, 3 * u**2, 6 * u, 6 + 0 * u)[order]
        y = (u**2, 2 * u, 2 + 0 * u, 0 * u)[order]
        return np.stack([x, y], axis=-1)

    with pytest.raises(PathError, match=r"the speed .* vanishes at t = (\S+) ") as err:
        _Parametric(-1.0, 1.0, cusp)
    t_found = float(re.search(r"at t = (\S+) ", str(err.value)).group(1))
    assert t_found == pytest.approx(c, abs=1e-9)


# -- descriptions, defaults and the parameters that shape each curve ---------------------------

def test_each_curve_describes_itself_with_its_constructor_parameters():
    arc = Circle.arc(2.0, 1.0)
    assert arc.turn == "left" and arc.radius == 2.0
    assert arc.describe() == {"kind": "Circle", "radius": 2.0, "laps": 1.0 / (2 * math.pi),
                              "turn": "left", "length": pytest.approx(2.0, rel=1e-14)}
    assert Circle(radius=1.5, laps=2.0, turn="right").describe()["turn"] == "right"
    assert Polynomial((1.0, 2.0), (0.5, 3.0)).describe() == {
        "kind": "Polynomial", "coefficients": [1.0, 2.0], "t_range": [0.5, 3.0],
        "length": pytest.approx(2.5 * math.sqrt(5.0), rel=1e-14)}
    spline = WaypointSpline([[0, 0], [1, 1], [2, 0]])
    assert spline.describe()["points"] == [[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]]
    assert spline.describe()["closed"] is False
    comp = CompositeCurve([Circle.arc(1.0, 1.0), Polynomial((0, 0, 0.1), (0, 1))])
    assert [s["kind"] for s in comp.describe()["segments"]] == ["Circle", "Polynomial"]
    assert repr(Cycloid()) == "Cycloid(c1=1.0, c2=1.0, c3=0.7853981633974483) [length 7.39104 m]"
    assert repr(spline) == ("WaypointSpline(points=[[0.0, 0.0], [1.0, 1.0], [2.0, 0.0]], "
                            "closed=False) [length 2.91448 m]")


def test_the_cycloid_rate_c2_changes_the_parameter_speed_not_the_shape():
    # c2 scales t only: the same arch (length 8 c1 cos(c3/2), k = -1/(4 c1 sin(tau/2))) over
    # t in [0, (2 pi - 2 c3) / c2]; from_span keeps the c2 it is given.
    c1, c3 = 0.7, 0.9
    slow, fast = Cycloid(c1=c1, c2=1.0, c3=c3), Cycloid(c1=c1, c2=2.5, c3=c3)
    assert Cycloid().c2 == 1.0 and Cycloid.from_span(3.0, 1.2).c2 == 1.0
    assert Cycloid.from_span(3.0, 1.2, c2=2.5).c2 == 2.5
    assert fast.t_range == (0.0, pytest.approx((2 * math.pi - 2 * c3) / 2.5, rel=1e-15))
    assert fast.length == pytest.approx(8 * c1 * math.cos(c3 / 2), rel=1e-13)
    s = np.linspace(0.0, fast.length, 9)
    tau = 2.5 * fast._t_of_s(s) + c3
    np.testing.assert_allclose(fast.curvature(s), -1 / (4 * c1 * np.sin(tau / 2)), rtol=1e-12)
    np.testing.assert_allclose(fast.position(s), slow.position(s), atol=1e-12)
    np.testing.assert_allclose(fast.curvature_rate(s), slow.curvature_rate(s), atol=1e-10)


# -- the tables and the quadrature -------------------------------------------------------------

@pytest.mark.parametrize("make", [Cycloid, lambda: Circle(radius=5.0)], ids=["short", "long"])
def test_the_curvature_table_spans_the_curve_in_equal_steps_no_longer_than_1_mm(make):
    curve = make()  # built here, not at collection: the table is built in the test
    ds, k_tab, dk_tab = curve.curvature_table()
    n = max(Curve.TABLE_MIN_SAMPLES, math.ceil(curve.length / Curve.TABLE_MAX_SPACING) + 1)
    assert len(k_tab) == len(dk_tab) == n
    assert ds * (n - 1) == pytest.approx(curve.length, rel=1e-15) and ds <= 1e-3
    with pytest.raises(ValueError, match="read-only"):
        k_tab[0] = 0.0
    # the lookup: the table's values at its nodes, linear between, the end values beyond
    for i in (0, 1, n // 3, n - 2, n - 1):
        assert curve.curvature_at(i * ds) == pytest.approx((k_tab[i], dk_tab[i]), abs=1e-15)
    half = curve.curvature_at(0.5 * ds)
    assert half == pytest.approx((0.5 * (k_tab[0] + k_tab[1]), 0.5 * (dk_tab[0] + dk_tab[1])),
                                 rel=1e-12)
    assert curve.curvature_at(curve.length) == (k_tab[-1], dk_tab[-1])
    assert curve.curvature_at(-1.0) == (k_tab[0], dk_tab[0])
    for s in (0.0, curve.length):
        assert curve.curvature_at(s) == pytest.approx(
            (float(curve.curvature(s)), float(curve.curvature_rate(s))), abs=1e-12)


def test_a_long_curve_gets_panels_of_5_cm_of_arc_on_average():
    # 4096 panels by default; a curve longer than 4096 x 5 cm gets length / 5 cm panels
    # (equal in t: their arc varies with the speed), so that the quadrature keeps its
    # accuracy (arc length to ~1e-15 relative)
    long = Polynomial((0.0, 0.0, 0.3, -0.02), (0.0, 40.0))
    assert long.length > Curve.QUAD_PANELS * Curve.QUAD_MAX_PANEL_ARC
    assert len(long._edges) - 1 == math.ceil(long.length / Curve.QUAD_MAX_PANEL_ARC)
    np.testing.assert_allclose(np.diff(long._edges), 40.0 / (len(long._edges) - 1), rtol=1e-9)
    exact = sum(quad(lambda t: math.sqrt(1 + (0.6 * t - 0.06 * t * t) ** 2), a, a + 1.0,
                     epsabs=1e-13, epsrel=1e-13)[0] for a in range(40))
    assert long.length == pytest.approx(exact, rel=1e-13)
    assert long._s_edges[-1] == long.length


def test_the_quadrature_breaks_at_the_knots_of_splines_and_the_joints_of_composites():
    spline = WaypointSpline(WAYPOINTS)
    assert set(spline._knots[1:-1]) <= set(spline._edges)
    arc = Circle.arc(1.0, 1.0)
    comp = CompositeCurve([arc, spline])
    knots_in_comp = arc.length + spline._knots[1:-1] * spline.length / spline._knots[-1]
    assert np.all(np.min(np.abs(comp._edges[:, None] - knots_in_comp), axis=0) < 1e-12)
    assert np.min(np.abs(comp._edges - arc.length)) < 1e-15
    assert comp.length == pytest.approx(arc.length + spline.length, rel=1e-13)


def test_a_composite_moves_each_segment_rigidly_onto_the_end_of_the_last():
    # the cycloid starts off the origin with heading 3 pi/8: placed after a left arc of
    # 1 rad on R = 1 (end (sin 1, 1 - cos 1), heading 1), rotated by 1 - 3 pi/8
    cyc, arc = Cycloid(), Circle.arc(1.0, 1.0)
    comp = CompositeCurve([arc, cyc, arc])
    phi = 1.0 - 3 * math.pi / 8
    rot = np.array([[math.cos(phi), -math.sin(phi)], [math.sin(phi), math.cos(phi)]])
    start = np.array([math.sin(1.0), 1.0 - math.cos(1.0)])
    s = np.array([0.3, 2.0, 5.5])
    expected = start + (cyc.position(s) - cyc.position(0.0)) @ rot.T
    np.testing.assert_allclose(comp.position(arc.length + s), expected, atol=1e-12)
    np.testing.assert_allclose(comp.heading(arc.length + s), cyc.heading(s) + phi, atol=1e-12)
    np.testing.assert_allclose(comp.curvature_rate(arc.length + s), cyc.curvature_rate(s),
                               atol=1e-9)
    # the last arc starts where the cycloid ends, with its end heading
    joint = arc.length + cyc.length
    end, end_heading = comp.position(joint), float(comp.heading(joint))
    np.testing.assert_allclose(
        end, start + (cyc.position(cyc.length) - cyc.position(0.0)) @ rot.T, atol=1e-12)
    turn = end_heading + 0.5
    np.testing.assert_allclose(comp.position(comp.length - arc.length + 0.5),
                               end + np.array([math.sin(turn) - math.sin(end_heading),
                                               math.cos(end_heading) - math.cos(turn)]),
                               atol=1e-12)
    assert comp.heading(comp.length) == pytest.approx(end_heading + 1.0, abs=1e-12)
    assert comp.heading(joint + 0.5) == pytest.approx(-3 * math.pi / 8 + phi + 0.5, abs=1e-12)
    # a segment whose parameter does not start at 0 is mapped onto its own range
    shifted = Polynomial((0.0, 0.0, 0.2), (1.0, 3.0))
    both = CompositeCurve([arc, shifted])
    assert both.length == pytest.approx(arc.length + shifted.length, rel=1e-13)
    assert both.curvature(arc.length + 0.7) == pytest.approx(float(shifted.curvature(0.7)),
                                                            rel=1e-10)
    # the jumps: arc (k = 1) to the cycloid (k(0)) and back, and nested composites shift them
    jumps = np.array(comp.curvature_jumps())
    np.testing.assert_allclose(jumps, [[arc.length, float(cyc.curvature(0.0)) - 1.0],
                                       [arc.length + cyc.length,
                                        1.0 - float(cyc.curvature(cyc.length))]], atol=1e-9)
    nested = np.array(CompositeCurve([arc, comp]).curvature_jumps())
    np.testing.assert_allclose(nested, [[arc.length, 0.0], *(jumps + np.array([arc.length, 0.0]))],
                               atol=1e-9)


def test_nearest_keeps_the_shape_of_its_query():
    circle = Circle(radius=2.0)
    dist, s = circle.nearest(np.array([2.5, 2.0]))  # one point: scalars
    assert np.shape(dist) == np.shape(s) == ()
    assert float(dist) == pytest.approx(0.5, abs=1e-12)
    grid = np.stack(np.meshgrid([-1.0, 0.5, 3.0], [0.2, 1.0]), axis=-1)  # (2, 3, 2)
    dist, s = circle.nearest(grid)
    assert dist.shape == s.shape == (2, 3)
    np.testing.assert_allclose(dist, np.abs(np.hypot(grid[..., 0], grid[..., 1] - 2.0) - 2.0),
                               atol=1e-12)
    ints = circle.nearest(np.array([[0, 5]]))  # integer coordinates are points too
    assert ints[0] == pytest.approx([1.0], abs=1e-12)


def test_y_of_x_keeps_the_shape_of_its_query_and_clamps_to_the_graph():
    poly = Polynomial()
    assert np.shape(poly.y_of_x(2.0)) == ()
    xq = np.array([[0.5, 2.0], [7.5, 9.99]])
    np.testing.assert_allclose(poly.y_of_x(xq), 0.3 * xq**2 - 0.02 * xq**3, atol=1e-12)
    assert poly.y_of_x(-3.0) == pytest.approx(0.0, abs=1e-15)
    assert poly.y_of_x(12.0) == pytest.approx(0.3 * 100 - 0.02 * 1000, abs=1e-12)
    shifted = Polynomial((1.0, -0.5, 0.05), (2.0, 6.0))  # a graph that does not start at 0
    xq = np.array([2.0, 2.0001, 3.3, 5.9999, 6.0])
    np.testing.assert_allclose(shifted.y_of_x(xq), 1.0 - 0.5 * xq + 0.05 * xq**2, atol=1e-12)
    np.testing.assert_allclose(shifted.position(shifted.nearest(
        np.column_stack([xq, 1.0 - 0.5 * xq + 0.05 * xq**2]))[1])[:, 0], xq, atol=1e-9)
    assert Circle.arc(1.0, 1.0).graph() is not None  # x increases over the first radian
    assert Circle.arc(1.0, 2.0).graph() is None


def test_heading_and_position_clamp_to_the_ends_and_accept_integers():
    curve = Cycloid()
    assert curve.heading(-1.0) == pytest.approx(3 * math.pi / 8, abs=1e-12)
    assert curve.heading(100) == pytest.approx(-3 * math.pi / 8, abs=1e-12)
    assert curve.heading(np.array([1, 2])).shape == (2,)
    s, _ = curve.sample()
    assert np.max(np.diff(s)) <= 1e-3 and len(s) == math.ceil(curve.length / 1e-3) + 1
    s, _ = curve.sample(10.0)
    assert s.tolist() == [0.0, curve.length]
    t0, t1 = Polynomial((0.0, 1.0), (2.0, 5.0)).t_range
    line = Polynomial((0.0, 1.0), (2.0, 5.0))
    assert line._s_of_t(np.array([0.0, 9.0])) == pytest.approx([0.0, line.length], abs=1e-12)
    assert (t0, t1) == (2.0, 5.0)


def test_a_curve_that_slows_down_but_does_not_stop_is_accepted():
    # r' = ((t - c)^2, delta): the speed's minimum delta is twice the floor of 1e-6 x the mean
    # speed, between the nodes: a regular curve, accepted (a floor off by the t range would
    # refuse it)
    c = 0.12345678901
    mean = ((1 - c) ** 3 + (1 + c) ** 3) / 6  # length / (t1 - t0) for delta -> 0
    delta = 2e-6 * mean

    def slow(t, order):
        u = t - c
        x = (u**3 / 3, u**2, 2 * u, 2 + 0 * u)[order]
        y = (delta * t, delta + 0 * t, 0 * t, 0 * t)[order]
        return np.stack([x, y], axis=-1)

    curve = _Parametric(-1.0, 1.0, slow)
    assert curve.length / 2.0 == pytest.approx(mean, rel=1e-6)


def test_a_vertical_spline_is_no_graph_and_headings_between_table_samples_are_exact():
    assert WaypointSpline([[0.0, 0.0], [0.0, 1.0], [0.0, 2.0]]).graph() is None
    cycloid = Cycloid()
    s = np.array([0.12345, 1.98765, 5.4321])
    tau = 2 * (np.arccos(np.cos(math.pi / 8) - s / 4))  # s = 4 cos(pi/8) - 4 cos(tau / 2)
    np.testing.assert_allclose(cycloid.heading(s), math.pi / 2 - tau / 2, atol=1e-12)


def test_csv_lines_of_empty_cells_are_skipped_and_bad_rows_named(tmp_path):
    route = tmp_path / "route.csv"
    route.write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in WAYPOINTS) + "\n , \n\n")
    np.testing.assert_array_equal(WaypointSpline.from_csv(route).points, WAYPOINTS)
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y\n0,0\n1,one\n2,0\n")
    with pytest.raises(PathError) as err:
        WaypointSpline.from_csv(bad)
    assert str(err.value) == (f"WaypointSpline.from_csv: {str(bad)!r} data row 2 = ['1', 'one'] "
                              "is not two numbers x,y")


def test_a_curve_as_long_as_the_limit_builds_and_a_longer_one_is_refused_by_its_length(
        monkeypatch) -> None:
    # MAX_LENGTH bounds the tables' memory: a curve of exactly that length builds, one a
    # rounding longer is refused before any table, with its length, the limit and the spacing
    length = Circle(radius=2.0, laps=1.5).length
    monkeypatch.setattr(Curve, "MAX_LENGTH", length)
    assert Circle(radius=2.0, laps=1.5).length == length
    monkeypatch.setattr(Curve, "MAX_LENGTH", 18.0)
    with pytest.raises(PathError) as err:
        Circle(radius=2.0, laps=1.5)
    assert str(err.value) == (f"Circle: the curve is {length:.6g} m long: at most 18 m (its "
                              "tables sample it every 1 mm)")
