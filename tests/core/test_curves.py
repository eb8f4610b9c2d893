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
    assert w.position(w.length) == pytest.approx([0.0, 0.0], abs=1e-12)
    assert w.heading(w.length) - w.heading(0.0) == pytest.approx(2 * math.pi, abs=1e-9)
    assert w.curvature(0.0) == pytest.approx(w.curvature(w.length), abs=1e-9)


def test_waypoint_spline_needs_three_points():
    with pytest.raises(PathError, match=r"points has 2 point\(s\): at least 3"):
        WaypointSpline([[0, 0], [1, 1]])


def test_waypoint_spline_rejects_duplicates_and_cusps():
    with pytest.raises(PathError, match=r"points\[1\] and points\[2\] coincide"):
        WaypointSpline([[0, 0], [1, 1], [1, 1], [2, 0]])
    with pytest.raises(PathError, match=r"speed .* vanishes at t = "):
        WaypointSpline([[0, 0], [1, 0], [2, 0], [1, 0]])  # reverses along the x axis


def test_waypoint_spline_from_csv(tmp_path):
    good = tmp_path / "route.csv"
    good.write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in WAYPOINTS) + "\n")
    w = WaypointSpline.from_csv(good)
    np.testing.assert_array_equal(w.points, WAYPOINTS)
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
