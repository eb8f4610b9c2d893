"""The base class of every reference curve: :class:`Curve` does all the numerics once from a
parametric curve r(t) and its first three derivatives (arc length by Gauss-Legendre quadrature,
t(s) by Newton's method, the uniform tables of k(s) and dk/ds, nearest-point queries).
"""

from __future__ import annotations

import abc
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.spatial import cKDTree

from ttwr_mj.core.angles import nearest_branch
from ttwr_mj.core.errors import PathError, require_finite, require_positive

_GL_X, _GL_W = np.polynomial.legendre.leggauss(8)  # 8-point Gauss-Legendre on [-1, 1]


def _finite(owner: str, name: str, value: Any) -> float:
    return require_finite(owner, name, value, PathError)


def _positive(owner: str, name: str, value: Any) -> float:
    return require_positive(owner, name, value, PathError)


def _solve_increasing(
    func: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    lo: np.ndarray, hi: np.ndarray, x: np.ndarray, tol: float, max_iter: int = 80,
) -> np.ndarray:
    """Vectorised safeguarded Newton iteration for f(x) = 0 with f increasing on [lo, hi].

    ``func(x)`` returns (f, df/dx), arrays of the shape of ``x``. The bracket shrinks with the
    sign of f; a Newton step that leaves it (or a non-positive slope) is replaced by bisection.
    Where f has no root in [lo, hi] the iterate goes to the end nearest to one (the clamped
    solution). Stops when every step is below ``tol``.
    """
    lo, hi, x = lo.copy(), hi.copy(), x.copy()
    for _ in range(max_iter):
        f, df = func(x)
        lo = np.where(f < 0.0, x, lo)
        hi = np.where(f > 0.0, x, hi)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_new = x - f / df
        bad = ~(df > 0.0) | ~(x_new >= lo) | ~(x_new <= hi)
        x_new = np.where(bad, 0.5 * (lo + hi), x_new)
        step = np.max(np.abs(x_new - x), initial=0.0)
        x = x_new
        if step <= tol:
            break
    return x


class Curve(abc.ABC):
    """A regular planar curve r(t), t in [t0, t1], re-parametrised by arc length s.

    Subclasses call ``super().__init__(t0, t1)`` once their parameters are set and implement
    :meth:`_derivative` (r and its first three derivatives with respect to t, analytic,
    vectorised: t of shape (...) -> array of shape (..., 2)) and :meth:`_params` (the
    constructor parameters, for :meth:`describe`).

    At construction the base class

    * integrates the speed |r'(t)| with 8-point Gauss-Legendre on panels (at least
      ``QUAD_PANELS``, at most ``QUAD_MAX_PANEL_ARC`` m of arc each, breaking at the
      :meth:`_breakpoints` where the curve is only piecewise smooth): s(t) to ~1e-15 relative;
    * rejects a curve whose speed falls below ``MIN_SPEED_RATIO`` times its mean speed
      anywhere on [t0, t1] (a cusp or a stop), naming the t where it happens, and one longer
      than ``MAX_LENGTH`` m (its tables would not fit in memory);
    * builds a uniform table in s (``TABLE_MIN_SAMPLES`` samples or more, spacing at most
      ``TABLE_MAX_SPACING`` m) of t, position, unwrapped heading, curvature
      k = (x'y'' - x''y') / |r'|^3 (Section 4) and dk/ds = (dk/dt) / |r'| with
      dk/dt = ((x'y''' - x'''y') |r'|^2 - 3 (x'y'' - x''y') (r'.r'')) / |r'|^5.

    Position, heading, curvature and curvature rate at arbitrary s are evaluated exactly at
    t(s), found by Newton's method on s(t) (to ~1e-13 relative), not interpolated.
    """

    TABLE_MIN_SAMPLES = 20001
    TABLE_MAX_SPACING = 1e-3  # [m]
    QUAD_PANELS = 4096
    QUAD_MAX_PANEL_ARC = 0.05  # [m]
    MIN_SPEED_RATIO = 1e-6
    #: Longest curve [m]: its table has a sample every TABLE_MAX_SPACING, so memory and the
    #: time to build it grow with the length (1 km: 0.6 GB and 4 s; 10 km: 5.6 GB, 45 s).
    MAX_LENGTH = 1000.0

    # -- what a concrete curve provides ------------------------------------------------------

    @abc.abstractmethod
    def _derivative(self, t: np.ndarray, order: int) -> np.ndarray:
        """d^order r / dt^order for order 0..3 ([m] for order 0), shape t.shape + (2,)."""

    def _r(self, t: np.ndarray) -> np.ndarray:
        return self._derivative(t, 0)

    def _dr(self, t: np.ndarray) -> np.ndarray:
        return self._derivative(t, 1)

    def _ddr(self, t: np.ndarray) -> np.ndarray:
        return self._derivative(t, 2)

    def _dddr(self, t: np.ndarray) -> np.ndarray:
        return self._derivative(t, 3)

    @abc.abstractmethod
    def _params(self) -> dict[str, Any]:
        """The constructor parameters as JSON-serialisable values."""

    def _breakpoints(self) -> np.ndarray:
        """Parameters in (t0, t1) where r is only piecewise smooth (quadrature panel edges)."""
        return np.empty(0)

    # -- construction -----------------------------------------------------------------------

    def __init__(self, t0: float, t1: float) -> None:
        name = type(self).__name__
        if not (math.isfinite(t0) and math.isfinite(t1) and t0 < t1):
            raise PathError(f"{name}: parameter range [{t0!r}, {t1!r}] must be finite, t0 < t1")
        self._t0, self._t1 = float(t0), float(t1)
        self._build_quadrature()
        self._check_regular()
        self._build_table()
        self._tree: cKDTree | None = None
        self._samples: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        self._is_graph: bool | None = None

    def _panel_speeds(self, edges: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Gauss-Legendre nodes (P, 8) of the panels between ``edges`` and the speed there."""
        a, h = edges[:-1, None], np.diff(edges)[:, None]
        nodes = a + 0.5 * h * (_GL_X + 1.0)
        with np.errstate(over="ignore", invalid="ignore"):  # huge parameters: checked after
            return nodes, np.linalg.norm(self._dr(nodes), axis=-1)

    def _build_quadrature(self) -> None:
        t0, t1 = self._t0, self._t1
        bp = np.asarray(self._breakpoints(), dtype=float).ravel()
        bp = bp[(bp > t0) & (bp < t1)]
        n_panels = self.QUAD_PANELS
        for _ in range(2):  # a second pass only for long curves
            edges = np.unique(np.concatenate([np.linspace(t0, t1, n_panels + 1), bp]))
            nodes, speed = self._panel_speeds(edges)
            if not np.all(np.isfinite(speed)):
                bad = nodes[~np.isfinite(speed)][0]
                raise PathError(f"{type(self).__name__}: r'(t) is not finite at t = {bad:.9g}")
            arc = 0.5 * np.diff(edges) * (speed @ _GL_W)
            length = math.fsum(arc)
            if not length <= self.MAX_LENGTH:  # before the tables that grow with it
                raise PathError(f"{type(self).__name__}: the curve is {length:.6g} m long: "
                                f"at most {self.MAX_LENGTH:g} m (its tables sample it every "
                                f"{self.TABLE_MAX_SPACING * 1e3:g} mm)")
            wanted = math.ceil(length / self.QUAD_MAX_PANEL_ARC)
            if wanted <= n_panels:
                break
            n_panels = wanted
        self._edges = edges
        self._s_edges = np.concatenate([[0.0], np.cumsum(arc)])
        self._length = length
        self._s_edges[-1] = length
        self._check_nodes = np.concatenate([edges, nodes.ravel()])
        self._check_speed = np.concatenate(
            [np.linalg.norm(self._dr(edges), axis=-1), speed.ravel()])

    def _check_regular(self) -> None:
        """Raise :class:`PathError` where |r'(t)| gets (near) zero on [t0, t1]."""
        name = type(self).__name__
        order = np.argsort(self._check_nodes, kind="stable")
        t, v = self._check_nodes[order], self._check_speed[order]
        mean = self._length / (self._t1 - self._t0)
        if not mean > 0.0:
            raise PathError(f"{name}: the curve has zero length")
        floor = self.MIN_SPEED_RATIO * mean
        # local minima of the sampled speed that come near zero, refined by bounded Brent
        vp = np.concatenate([[np.inf], v, [np.inf]])
        is_min = (v <= vp[:-2]) & (v <= vp[2:]) & (v < 0.05 * mean)
        candidates = np.flatnonzero(is_min)
        candidates = candidates[np.argsort(v[candidates])][:64]

        def speed2(x: float) -> float:
            d = self._dr(np.asarray(x, dtype=float))
            return float(d @ d)

        for i in candidates:
            t_min, v_min = t[i], v[i]
            a, b = t[max(i - 1, 0)], t[min(i + 1, len(t) - 1)]
            if b > a:
                res = minimize_scalar(speed2, bounds=(a, b), method="bounded",
                                      options={"xatol": 1e-13 * (self._t1 - self._t0)})
                if math.sqrt(res.fun) < v_min:
                    t_min, v_min = float(res.x), math.sqrt(res.fun)
            if v_min <= floor:
                raise PathError(
                    f"{name}: the speed |r'(t)| = {v_min:.3g} vanishes at t = {t_min:.9g} "
                    f"(cusp or zero speed; must stay > {self.MIN_SPEED_RATIO:g} x mean speed "
                    f"{mean:.6g} on [{self._t0:.9g}, {self._t1:.9g}])"
                )

    def _build_table(self) -> None:
        n = max(self.TABLE_MIN_SAMPLES, math.ceil(self._length / self.TABLE_MAX_SPACING) + 1)
        s = np.linspace(0.0, self._length, n)
        t = self._t_of_s(s)
        t[0], t[-1] = self._t0, self._t1
        k, dk = self._curvature_t(t)
        d1 = self._dr(t)
        self._ds = self._length / (n - 1)
        self._s_tab, self._t_tab = s, t
        self._xy_tab = self._r(t)
        self._heading_tab = np.unwrap(np.arctan2(d1[:, 1], d1[:, 0]))
        self._k_tab, self._dk_tab = k, dk
        for a in (s, t, self._xy_tab, self._heading_tab, k, dk):
            a.setflags(write=False)
        # pure-Python copies for curvature_at (one call per control step)
        self._k_list, self._dk_list = k.tolist(), dk.tolist()
        self._inv_ds = 1.0 / self._ds
        self._x_last = float(n - 1)
        self._start_kd = (self._k_list[0], self._dk_list[0])
        self._end_kd = (self._k_list[-1], self._dk_list[-1])

    # -- arc length <-> parameter -----------------------------------------------------------

    def _panel_of(self, t: np.ndarray) -> np.ndarray:
        return np.clip(np.searchsorted(self._edges, t, side="right") - 1, 0, len(self._edges) - 2)

    def _arc_in_panel(self, i: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """s(t) for t in panel i (Gauss-Legendre from the panel start) and the speed at t."""
        a = self._edges[i]
        h = (t - a)[..., None]
        nodes = a[..., None] + 0.5 * h * (_GL_X + 1.0)
        speed = np.linalg.norm(self._dr(nodes), axis=-1)
        s = self._s_edges[i] + 0.5 * h[..., 0] * (speed @ _GL_W)
        return s, np.linalg.norm(self._dr(t), axis=-1)

    def _s_of_t(self, t: np.ndarray) -> np.ndarray:
        """Arc length s(t) [m] for parameters t (any shape), clamped to [t0, t1]."""
        t = np.clip(np.asarray(t, dtype=float), self._t0, self._t1)
        return self._arc_in_panel(self._panel_of(t), t)[0]

    def _t_of_s(self, s: np.ndarray) -> np.ndarray:
        """Parameter t(s) for arc lengths s (any shape), clamped to [0, length]."""
        s = np.asarray(s, dtype=float)
        if not np.all(np.isfinite(s)):
            raise PathError(f"{type(self).__name__}: arc length s must be finite, got {s!r}")
        flat = np.clip(s.ravel(), 0.0, self._length)
        i = np.clip(np.searchsorted(self._s_edges, flat, side="right") - 1,
                    0, len(self._edges) - 2)
        lo, hi = self._edges[i], self._edges[i + 1]
        s_lo, s_hi = self._s_edges[i], self._s_edges[i + 1]
        guess = lo + (hi - lo) * np.clip((flat - s_lo) / (s_hi - s_lo), 0.0, 1.0)

        def residual(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            st, speed = self._arc_in_panel(i, t)
            return st - flat, speed

        tol = 1e-14 * max(self._t1 - self._t0, abs(self._t0), abs(self._t1))
        return _solve_increasing(residual, lo, hi, guess, tol).reshape(s.shape)

    def _curvature_t(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Curvature k [1/m] and dk/ds [1/m^2] at parameters t (Section 4)."""
        d1, d2, d3 = self._dr(t), self._ddr(t), self._dddr(t)
        v2 = np.sum(d1 * d1, axis=-1)
        v = np.sqrt(v2)
        cross = d1[..., 0] * d2[..., 1] - d2[..., 0] * d1[..., 1]
        dcross = d1[..., 0] * d3[..., 1] - d3[..., 0] * d1[..., 1]
        dot = np.sum(d1 * d2, axis=-1)
        k = cross / (v2 * v)
        dk_dt = (dcross * v2 - 3.0 * cross * dot) / (v2 * v2 * v)
        return k, dk_dt / v

    # -- public API -------------------------------------------------------------------------

    @property
    def length(self) -> float:
        """Total arc length [m]."""
        return self._length

    @property
    def t_range(self) -> tuple[float, float]:
        """The parameter interval [t0, t1] of the underlying parametric curve."""
        return self._t0, self._t1

    def position(self, s: np.ndarray | float) -> np.ndarray:
        """Point r(s) [m], shape s.shape + (2,); s is clamped to [0, length]."""
        return self._r(self._t_of_s(s))

    def heading(self, s: np.ndarray | float) -> np.ndarray:
        """Tangent direction theta(s) [rad], continuous (unwrapped from theta(0) in (-pi, pi]).

        Shape of ``s``; s is clamped to [0, length].
        """
        s = np.clip(np.asarray(s, dtype=float), 0.0, self._length)
        d1 = self._dr(self._t_of_s(s))
        approx = np.interp(s, self._s_tab, self._heading_tab)
        exact = np.arctan2(d1[..., 1], d1[..., 0])
        out = nearest_branch(exact, approx)
        return out[()]

    def curvature(self, s: np.ndarray | float) -> np.ndarray:
        """Signed curvature k(s) [1/m] (positive turning left), evaluated exactly at t(s)."""
        return self._curvature_t(self._t_of_s(s))[0][()]

    def curvature_rate(self, s: np.ndarray | float) -> np.ndarray:
        """dk/ds [1/m^2], analytic (from r'''), evaluated exactly at t(s)."""
        return self._curvature_t(self._t_of_s(s))[1][()]

    def curvature_at(self, s: float) -> tuple[float, float]:
        """(k, dk/ds) at arc length s [m] as Python floats, linear in the uniform table.

        Pure Python (about a microsecond): meant for one call per control step. s is clamped
        to [0, length]; a NaN raises :class:`PathError`. The interpolation error is about
        ds^2 / 8 |k''| with the table spacing ds (see :meth:`curvature_table`).
        """
        x = float(s) * self._inv_ds
        if 0.0 < x < self._x_last:
            i = int(x)
            f = x - i
            k, dk = self._k_list, self._dk_list
            k0, dk0 = k[i], dk[i]
            return k0 + f * (k[i + 1] - k0), dk0 + f * (dk[i + 1] - dk0)
        if x >= self._x_last:
            return self._end_kd
        if x <= 0.0:
            return self._start_kd
        raise PathError(f"{type(self).__name__}.curvature_at: s = {s!r} must be a finite number")

    def curvature_table(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(ds, k_table, dk_table): k and dk/ds at s = i ds, i = 0..N-1 (read-only, (N,)).

        For vectorised controllers: ``np.interp(s, ds * np.arange(N), k_table)``.
        """
        return self._ds, self._k_tab, self._dk_tab

    def start_pose(self) -> tuple[float, float, float]:
        """(x [m], y [m], heading [rad]) at s = 0."""
        x, y = self._xy_tab[0]
        return float(x), float(y), float(self._heading_tab[0])

    def sample(self, ds: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
        """Uniform s grid (N,) with spacing at most ``ds`` [m], both ends included, and the
        points (N, 2) there (copies of the samples the curve keeps for each ``ds``)."""
        ds = _positive(f"{type(self).__name__}.sample", "ds", ds)
        if ds not in self._samples:
            s = np.linspace(0.0, self._length, max(2, math.ceil(self._length / ds) + 1))
            self._samples[ds] = (s, self.position(s))
        s, xy = self._samples[ds]
        return s.copy(), xy.copy()

    def nearest(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Distance [m] from each point to the curve and the arc length s [m] of the foot.

        ``points`` has shape (N, 2) (or (..., 2)); both results have shape (N,) (or (...)).
        The table point nearest to each query (k-d tree) seeds a projection on the adjacent
        chords, refined by Newton's method on (r(t) - p).r'(t) = 0 within the two adjacent
        table intervals: accurate to ~1e-10 m. This is the cross-track error metric.
        """
        p = np.asarray(points, dtype=float)
        if p.ndim == 0 or p.shape[-1] != 2 or not np.all(np.isfinite(p)):
            raise PathError(
                f"{type(self).__name__}.nearest: points must be finite with shape (N, 2), "
                f"got shape {p.shape}"
            )
        flat = p.reshape(-1, 2)
        if self._tree is None:  # unbalanced, uncompacted: a table along a curve is queried
            self._tree = cKDTree(self._xy_tab, leafsize=32, compact_nodes=False,  # ~4x faster
                                 balanced_tree=False)
        _, idx = self._tree.query(flat)
        xy, tt, n = self._xy_tab, self._t_tab, len(self._t_tab)
        best_t, best_d = np.empty(len(flat)), np.full(len(flat), np.inf)
        for a in (np.clip(idx - 1, 0, n - 2), np.clip(idx, 0, n - 2)):
            seg = xy[a + 1] - xy[a]
            u = np.clip(np.sum((flat - xy[a]) * seg, axis=1) / np.sum(seg * seg, axis=1), 0, 1)
            d = np.linalg.norm(flat - (xy[a] + u[:, None] * seg), axis=1)
            better = d < best_d
            best_t = np.where(better, tt[a] + u * (tt[a + 1] - tt[a]), best_t)
            best_d = np.where(better, d, best_d)
        lo, hi = tt[np.maximum(idx - 1, 0)], tt[np.minimum(idx + 1, n - 1)]

        def gradient(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            e, d1, d2 = self._r(t) - flat, self._dr(t), self._ddr(t)
            return np.sum(e * d1, axis=1), np.sum(d1 * d1, axis=1) + np.sum(e * d2, axis=1)

        tol = 1e-14 * max(self._t1 - self._t0, abs(self._t0), abs(self._t1))
        t_ref = _solve_increasing(gradient, lo, hi, best_t, tol)
        d_ref = np.linalg.norm(self._r(t_ref) - flat, axis=1)
        d_seed = np.linalg.norm(self._r(best_t) - flat, axis=1)
        t = np.where(d_ref <= d_seed, t_ref, best_t)
        dist = np.minimum(d_ref, d_seed)
        return dist.reshape(p.shape[:-1]), self._s_of_t(t).reshape(p.shape[:-1])

    def graph(self) -> tuple[np.ndarray, np.ndarray] | None:
        """Dense samples (x, y), each (N,), if x(s) is strictly increasing along the whole
        curve (usable as y(x) by ``np.interp``); None otherwise."""
        if self._is_graph is None:
            self._is_graph = bool(np.all(np.diff(self._xy_tab[:, 0]) > 0.0))
        if not self._is_graph:
            return None
        return self._xy_tab[:, 0].copy(), self._xy_tab[:, 1].copy()

    def y_of_x(self, x: np.ndarray | float) -> np.ndarray:
        """y [m] of the curve at abscissae x [m] (x clamped to the curve's x range).

        Exact (Newton on x(t) = x within a table interval). Raises :class:`PathError` if the
        curve is not a graph y(x) (see :meth:`graph`).
        """
        if self._is_graph is None:
            self.graph()
        if not self._is_graph:
            raise PathError(
                f"{type(self).__name__}.y_of_x: the curve is not a graph y(x) "
                "(x(s) is not strictly increasing)"
            )
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise PathError(f"{type(self).__name__}.y_of_x: x must be finite, got {x!r}")
        xs, tt = self._xy_tab[:, 0], self._t_tab
        flat = np.clip(x.ravel(), xs[0], xs[-1])
        i = np.clip(np.searchsorted(xs, flat), 1, len(xs) - 1)
        lo, hi = tt[i - 1], tt[i]
        guess = lo + (hi - lo) * (flat - xs[i - 1]) / (xs[i] - xs[i - 1])

        def residual(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            return self._r(t)[:, 0] - flat, self._dr(t)[:, 0]

        tol = 1e-14 * max(self._t1 - self._t0, abs(self._t0), abs(self._t1))
        t = _solve_increasing(residual, lo, hi, guess, tol)
        return self._r(t)[:, 1].reshape(x.shape)[()]

    def curvature_jumps(self) -> list[tuple[float, float]]:
        """(s [m], k_after - k_before [1/m]) at each joint; empty for a smooth curve."""
        return []

    def describe(self) -> dict[str, Any]:
        """JSON-serialisable description: kind, constructor parameters and length [m]."""
        return {"kind": type(self).__name__, **self._params(), "length": self._length}

    def __repr__(self) -> str:
        args = ", ".join(f"{k}={v!r}" for k, v in self._params().items())
        return f"{type(self).__name__}({args}) [length {self._length:.6g} m]"
