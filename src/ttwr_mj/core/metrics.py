"""Metrics of a trajectory: cross-track errors, the paper's J_r, curvature and speed errors,
the deviation between two runs, and the steady state on a circle.

Pure numpy: works on trajectories of either plant.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from ttwr_mj.core.curves import Circle, Curve
from ttwr_mj.core.errors import PathError
from ttwr_mj.core.profiles import SpeedProfile
from ttwr_mj.core.trajectory import Trajectory

__all__ = [
    "JR_STEP",
    "KE_MIN_SPEED",
    "PROGRESS_REACH",
    "PROGRESS_STEP",
    "Progress",
    "circle_steady_state",
    "contact_metrics",
    "cross_track",
    "curvature_error",
    "deviation",
    "j_r",
    "path_metrics",
    "progress",
    "speed_error",
]

#: Step of the J_r sum (Eq. 38); the paper uses h = 1e-4 m.
JR_STEP = 1e-4
#: Speeds below this [m/s] are left out of the curvature error |K_e| = |omega/v - k(s)|.
KE_MIN_SPEED = 0.05


def cross_track(path: Curve, points: np.ndarray,
                near: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Distance [m] of each point (N, 2) to the path extended by its end tangents.

    Before its start and after its end the curve continues as straight half-lines along the
    end headings, so a trailer that has not yet reached the start of the path (it starts a
    distance a behind the tractor, on the start tangent when phi(0) = 0) is measured against
    where it is meant to come from, not against the start point. See ``docs/choices.md``.
    ``near`` is :meth:`~ttwr_mj.core.curves.Curve.nearest` of the points, if already known.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    dist, s_near = path.nearest(points) if near is None else near
    dist = dist.copy()
    for s_end, sign in ((0.0, -1.0), (path.length, 1.0)):
        end = np.isclose(s_near, s_end, atol=1e-9)
        if not end.any():
            continue
        origin = path.position(s_end)
        heading = float(path.heading(s_end))
        tangent = np.array([math.cos(heading), math.sin(heading)])
        normal = np.array([-tangent[1], tangent[0]])
        rel = points[end] - origin
        beyond = sign * (rel @ tangent) > 0.0
        lateral = np.abs(rel @ normal)
        dist[np.flatnonzero(end)[beyond]] = lateral[beyond]
    return dist


#: Spacing [m] of the path polyline progress is measured on, and how far [m] beyond the
#: distance P moved since the last sample its next nearest point is looked for.
PROGRESS_STEP = 2e-3
PROGRESS_REACH = 0.25


class Progress:
    """Progress [m] along ``path``, updated point by point (:func:`progress` of a whole run,
    the Gymnasium environment's as it steps): :meth:`update` takes the next point of P and
    the foot of its nearest point on the whole curve, and returns the progress so far."""

    def __init__(self, path: Curve) -> None:
        self.path = path
        self._grid, self._xy = path.sample(PROGRESS_STEP)
        self._seg = np.diff(self._xy, axis=0)
        self._seg_len2 = np.einsum("ij,ij->i", self._seg, self._seg)
        self._ds = float(self._grid[1] - self._grid[0])
        self.s = 0.0
        self._pt = self._xy[0].tolist()

    def update(self, pt: Sequence[float], foot: float) -> float:
        """The progress after P reached ``pt`` (x, y) [m], whose nearest point on the curve
        has the arc length ``foot`` [m] (see :func:`progress`)."""
        return self._walk([[float(pt[0]), float(pt[1])]], [float(foot)])[-1]

    def extend(self, points: Sequence[Sequence[float]] | np.ndarray,
               feet: Sequence[float] | np.ndarray) -> list[float]:
        """:meth:`update` with each point (x, y) [m] and its foot [m] in turn; the progress
        after each.

        While every foot is within reach of the progress before it, the progress is the
        running maximum of the feet (capped at the path's length): computed at once, up to
        the first point whose foot may be out of reach (checked with a margin of 1e-9 of the
        reach, so that a reach rounded differently by numpy never hides one); from there one
        loop over plain floats, as :meth:`update` takes each point, so the result is that
        loop's bit for bit."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        feet = np.asarray(feet, dtype=float).reshape(-1)
        if len(pts) != len(feet):
            raise ValueError(f"Progress.extend: {len(pts)} points and {len(feet)} feet")
        if not len(feet):
            return []
        length = self.path.length
        run = np.minimum(np.maximum.accumulate(np.maximum(feet, self.s)), length)
        before = np.concatenate([[self.s], run[:-1]])
        moved = np.diff(np.vstack([self._pt, pts]), axis=0)
        reach = np.hypot(moved[:, 0], moved[:, 1]) + PROGRESS_REACH
        doubt = np.flatnonzero(np.abs(feet - before) > reach * (1.0 - 1e-9))
        k = len(feet) if not len(doubt) else int(doubt[0])
        out = run[:k].tolist()
        if k:
            self.s, self._pt = out[-1], pts[k - 1].tolist()
        if k < len(feet):
            out += self._walk(pts[k:].tolist(), feet[k:].tolist())
        return out

    def _walk(self, points: list[list[float]], feet: list[float]) -> list[float]:
        """:meth:`extend` point by point: one loop over plain floats. Once the progress is
        the path's length it stays there, min(max(length, foot), length), whatever the foot:
        the points after it are not searched (a closed path driven on past its last lap)."""
        hypot, length = math.hypot, self.path.length
        s, (x0, y0) = self.s, self._pt
        out: list[float] = []
        for (x, y), foot in zip(points, feet, strict=True):
            if s >= length:
                out += [s] * (len(points) - len(out))
                x0, y0 = (float(c) for c in points[-1])
                break
            x, y = float(x), float(y)
            reach = hypot(x - x0, y - y0) + PROGRESS_REACH
            if abs(foot - s) > reach:  # the nearest point is elsewhere: search the window
                foot = self._search(s, (x, y), reach)
            s = min(max(s, foot), length)
            x0, y0 = x, y
            out.append(s)
        self.s, self._pt = s, [x0, y0]
        return out

    def _search(self, s: float, pt: tuple[float, float], reach: float) -> float:
        """The foot [m] of ``pt``'s projection onto the polyline between ``s`` and
        ``s + reach``."""
        last, ds = len(self._seg) - 1, self._ds
        i0 = min(int(s / ds), last)
        i1 = min(int((s + reach) / ds) + 1, last) + 1
        seg = self._seg[i0:i1]
        rel = np.asarray(pt, dtype=float) - self._xy[i0:i1]
        u = np.clip(np.einsum("ij,ij->i", rel, seg) / self._seg_len2[i0:i1], 0.0, 1.0)
        off = rel - u[:, None] * seg
        j = int(np.argmin(np.einsum("ij,ij->i", off, off)))
        return float(self._grid[i0 + j] + u[j] * ds)


def progress(path: Curve, points: np.ndarray,
             near: tuple[np.ndarray, np.ndarray] | None = None) -> np.ndarray:
    """Progress [m] along the path at each point (N, 2) of a run, in order: the arc length of
    the path point nearest the point, looked for only near the previous progress
    (:class:`Progress`).

    For point k, with p_{k-1} the previous progress (0 before the first) and
    reach_k = d_k + ``PROGRESS_REACH`` (d_k the distance from point k-1, from the path's
    start for the first): the foot s of the point's nearest point on the whole curve
    (``near``, :meth:`~ttwr_mj.core.curves.Curve.nearest` of the points, computed here if not
    given) when it lies within reach_k of p_{k-1}; else (the nearest point is on another lap
    of a closed path, or the robot is far off it) the foot of its projection onto the path's
    polyline at ``PROGRESS_STEP`` between p_{k-1} and p_{k-1} + reach_k. Progress never
    decreases: p_k = max(p_{k-1}, that foot). So a closed or multi-lap path is followed lap
    by lap, never jumped across; unlike the odometry s (the integrated speed), progress does
    not count the distance a skid or a detour travels: a run has reached its goal only when
    its progress has.
    """
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    _, foot = path.nearest(points) if near is None else near
    return np.array(Progress(path).extend(points, foot))


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(x)))) if len(x) else float("nan")


def j_r(path: Curve, points: np.ndarray, step: float = JR_STEP) -> float:
    """The paper's J_r (Eq. 38): sum over x_k = k h of (y_r(x_k) - y^(x_k))^2 [m^2].

    y_r is the trailer's path read as a graph y(x), y^ the target's. The window is the x
    range both cover: from max(x where each starts) to min(x where each ends), so the part
    of the trailer's path before the target curve starts (a metres behind it) is left out.
    Raises PathError when the target or the trailer path is not a graph y(x).
    """
    graph = path.graph()
    if graph is None:
        raise PathError("J_r (Eq. 38) needs a target curve that is a graph y(x)")
    gx, gy = graph
    points = np.asarray(points, dtype=float)
    px, py = points[:, 0], points[:, 1]
    if len(px) < 2 or np.any(np.diff(px) <= 0.0):
        raise PathError("J_r (Eq. 38) needs a trailer path whose x increases monotonically")
    lo, hi = max(gx[0], px[0]), min(gx[-1], px[-1])
    xs = np.arange(math.ceil(lo / step), math.floor(hi / step) + 1) * step
    if not len(xs):
        raise PathError("J_r (Eq. 38): the trailer's path covers none of the target's x range")
    return float(np.sum((np.interp(xs, px, py) - np.interp(xs, gx, gy)) ** 2))


def curvature_error(path: Curve, traj: Trajectory) -> np.ndarray:
    """|K_e| = |omega / v - k(s)| [1/m] (Eq. 31) at the samples with v > KE_MIN_SPEED."""
    v, om, s = traj["v"], traj["omega"], traj["s"]
    moving = v > KE_MIN_SPEED
    return np.abs(om[moving] / v[moving] - path.curvature(s[moving]))


def speed_error(speed: SpeedProfile, traj: Trajectory) -> np.ndarray:
    """v - v~(t) [m/s] at every sample."""
    target = np.array([speed(t)[0] for t in traj["t"]])
    return traj["v"] - target


def path_metrics(path: Curve, traj: Trajectory, speed: SpeedProfile | None = None,
                 near: tuple[np.ndarray, np.ndarray] | None = None) -> dict:
    """The metrics every run reports (keys of ``results/*/summary.json``); ``path_covered``
    is the tractor's :func:`progress` at the end over the path's length: the metrics of a
    run that ended early describe that part only. ``near`` is
    :meth:`~ttwr_mj.core.curves.Curve.nearest` of the tractor's points, if already known."""
    xy = traj.tractor_xy()
    if near is None:
        near = path.nearest(xy)  # once, for the cross-track error and the progress
    tractor = cross_track(path, xy, near)
    trailer = cross_track(path, traj.trailer_xy())
    out: dict[str, Any] = {
        "status": str(traj.status),
        "t_end_s": float(traj["t"][-1]),
        "s_end_m": float(traj["s"][-1]),
        "path_length_m": path.length,
        "path_covered": float(progress(path, xy, near)[-1]) / path.length,
        "tractor": {"cross_track_rms_m": _rms(tractor), "cross_track_max_m": float(tractor.max())},
        "trailer": {"cross_track_rms_m": _rms(trailer), "cross_track_max_m": float(trailer.max())},
    }
    try:
        out["trailer"]["J_r"] = j_r(path, traj.trailer_xy())
    except PathError:
        out["trailer"]["J_r"] = None
    ke = curvature_error(path, traj)
    out["curvature_error_max_per_m"] = float(ke.max()) if len(ke) else None
    if speed is not None:
        dv = speed_error(speed, traj)
        out["speed_error_rms_mps"] = _rms(dv)
        out["speed_error_max_mps"] = float(np.abs(dv).max())
    if isinstance(path, Circle):
        out["circle"] = circle_steady_state(path, traj)
    return out


def circle_steady_state(path: Circle, traj: Trajectory) -> dict[str, float]:
    """Mean radii [m] of P and Q about the circle's centre over the last lap of the run."""
    cx, cy = path.center
    lap = 2.0 * math.pi * path.radius
    last = traj["s"] >= traj["s"][-1] - lap
    r_p = np.hypot(traj["x"][last] - cx, traj["y"][last] - cy)
    r_q = np.hypot(traj["x0"][last] - cx, traj["y0"][last] - cy)
    return {
        "tractor_radius_m": float(r_p.mean()),
        "trailer_radius_m": float(r_q.mean()),
        "trailer_radius_spread_m": float(r_q.max() - r_q.min()),
        "hitch_angle_rad": float(np.mean(traj["phi"][last])),
    }


def deviation(a: Trajectory, b: Trajectory) -> dict[str, float]:
    """Largest distance [m] between two runs' tractor and trailer paths at equal tractor arc
    length s, over the arc-length range both runs cover.

    Each path is linear in s between its samples, so between two consecutive samples of
    either run the difference of the two is affine in s and its length convex: the largest
    distance is at a sample of one run, and it is taken there exactly.
    """
    sa, sb = a["s"], b["s"]
    if np.any(np.diff(sa) < 0) or np.any(np.diff(sb) < 0):
        raise ValueError("deviation needs runs whose arc length s never decreases")
    hi = min(sa[-1], sb[-1])
    grid = np.union1d(sa[sa <= hi], sb[sb <= hi])
    out = {}
    for label, cx, cy in (("tractor", "x", "y"), ("trailer", "x0", "y0")):
        dx = np.interp(grid, sa, a[cx]) - np.interp(grid, sb, b[cx])
        dy = np.interp(grid, sa, a[cy]) - np.interp(grid, sb, b[cy])
        out[f"{label}_max_m"] = float(np.hypot(dx, dy).max())
    return out


def _columns(traj: Trajectory, prefix: str) -> list[str]:
    return [c for c in traj.columns if c.startswith(prefix)]


def contact_metrics(traj: Trajectory) -> dict[str, float]:
    """Slip, friction use and gear residual of a run with contacts (MuJoCo; the tyre plant has
    no gear residual: its gear is exact), empty for the analytic plant.

    ``max_lateral_slip_mps`` is the largest |lateral slip speed| over all wheels and samples,
    ``rms_lateral_slip_mps`` the RMS over wheels and samples, and so on.
    """
    out: dict[str, float] = {}
    for key, prefix in (("lateral_slip_mps", "lat_slip_"), ("longitudinal_slip_mps", "long_slip_")):
        cols = _columns(traj, prefix)
        if cols:
            values = np.abs(np.column_stack([traj[c] for c in cols]))
            out[f"max_{key}"] = float(values.max())
            out[f"rms_{key}"] = _rms(values.ravel())
            for c in cols:
                out[f"max_{c}"] = float(np.abs(traj[c]).max())
    cols = _columns(traj, "friction_use_")
    if cols:
        out["max_friction_use"] = float(max(traj[c].max() for c in cols))
    if "gear_residual" in traj.columns:
        out["max_gear_residual_rad"] = float(np.abs(traj["gear_residual"]).max())
    return out
