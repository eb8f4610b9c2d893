"""The physical regime of a run: rolled, slipped, lost the path, stalled or incomplete,
judged once, with the criteria in one place (:class:`Criteria`, recorded with every run).

A run whose loop ended normally (at its goal or at t_end) gets its status here
(:func:`judge`, in this order):

0. ``jackknifed``: a hitch's steering angle reached :data:`HITCH_LIMIT` at a sample
   (:func:`hitch_limit_sample`; the contact plants drive on past it, their wheels sliding)
   before any body left the path (else ``lost``: the first of the two is the regime);
1. ``lost``: the tractor's largest distance to the path (:func:`~ttwr_mj.core.metrics.
   cross_track`, the path extended by its end tangents) exceeds ``path_tolerance``, or the
   trailer's largest distance to the path its slip-free twin's trailer followed does (when
   the twin is given: the settling a start causes is then no failure), and for a train
   each further trailer's against its twin's (:func:`further_off_twin`); ``left_path``
   says which body;
2. ``stalled`` / ``incomplete``: it ended at t_end with a progress
   (:func:`~ttwr_mj.core.metrics.progress`, the arc length of the path point nearest P, not
   the distance travelled) short of ``completion`` of the path, or off the path at the end;
   ``stalled`` when the run lasted at least ``stall_time`` and P moved less than
   ``stall_distance`` over its last ``stall_time``, else ``incomplete``;
3. ``slipped``: some loaded wheel's contact point slid faster than ``slip_speed`` (every
   wheel of a train: :func:`contact_wheels`)
   (:func:`slipping`; runs of plants with contacts only, MuJoCo's and the tyre plant's,
   whose trajectories carry the slip columns: the slip-free plant has no slip);
4. ``ok`` (rolled) otherwise.

Runs that stopped on a failure keep their status (``diverged``, ``error``, ``timeout``),
and so do runs that tipped over (``tipped``, a regime the plant detects) and runs of the
slip-free plants that stopped at the hitch limit (``jackknifed``, :func:`jackknifed`: they
cannot step past it);
for every run :func:`summary` gives the fraction of the path covered, so that the metrics
of a run that ended early are never read as those of a whole run.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np
from scipy.spatial import cKDTree

from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import require_positive, require_range
from ttwr_mj.core.metrics import cross_track, progress
from ttwr_mj.core.model import BETA_LIMIT
from ttwr_mj.core.topology import hitch_names, pose_names
from ttwr_mj.core.trajectory import FAILURES, Status, Trajectory


@dataclass(frozen=True)
class Criteria:
    """The thresholds of the physical regimes (``docs/choices.md``, "Statuses").

    ``slip_speed`` [m/s]: a wheel slips when the speed of its contact point relative to the
    ground, hypot(lat_slip, long_slip), exceeds it: 10 times the soft contacts' steady slip
    at v = 1 m/s, omega = 1 rad/s (1 / b_f (1 + eps) = 9.6e-4 m/s, b_f the wheel contacts'
    friction damping, models/README.md step 13), 18 times the
    largest of the paper's scenarios at friction 1 (5.4e-4 m/s). ``path_tolerance`` [m]:
    half the track of Table 2 (d = 0.2 m): P that far off the path puts a wheel where the
    axle's centre should be. ``completion``: the fraction of the path's length that counts
    as having covered it (the cycloid's target covers 99.95 % by t_end). ``stall_time`` [s],
    ``stall_distance`` [m]: an unfinished run is stalled when P moved less than this over
    the last ``stall_time`` of the run.
    """

    slip_speed: float = 0.01
    path_tolerance: float = 0.1
    completion: float = 0.99
    stall_time: float = 1.0
    stall_distance: float = 0.01

    def __post_init__(self) -> None:
        owner = type(self).__name__
        for f in fields(self):
            require_positive(owner, f.name, getattr(self, f.name))
        require_range(owner, "completion", self.completion, 0.0, 1.0, low_open=True)

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


#: The criteria every run is judged by.
CRITERIA = Criteria()
#: The hitch limit [rad]: a run is ``jackknifed`` once |beta_k| reaches it at any hitch k
#: before a body left the path, on every engine (:func:`judge`): the end of the paper's
#: steering range beta in (-pi/2, pi/2), less 1e-3 rad (cos beta = 1e-3;
#: :data:`~ttwr_mj.core.model.BETA_LIMIT`, where the slip-free plants stop). At
#: |beta_k| = pi/2 the trailer's axle lies along its link: the hitch point can then move
#: only along the trailer's heading, so no motion of the body ahead across it rolls without
#: slip (the train has folded; ``docs/choices.md``, "The hitch limit").
HITCH_LIMIT = BETA_LIMIT
#: Spacing [m] of a twin's path when a body's distance from it is taken (:func:`off_reference`).
REFERENCE_STEP = 2e-3


def slip_speeds(traj: Trajectory) -> np.ndarray | None:
    """Speed [m/s] of each wheel's contact point relative to the ground, (N, wheels), 0 where
    the wheel carries no load (:func:`contact_wheels`: four for one trailer); None for a
    trajectory without contact columns (slip-free)."""
    wheels = contact_wheels(traj)
    if not wheels:
        return None
    speed = np.column_stack([np.hypot(traj[f"lat_slip_{w}"], traj[f"long_slip_{w}"])
                             for w in wheels])
    loaded = np.column_stack([traj[f"load_{w}"] > 0.0 for w in wheels])
    return np.where(loaded, speed, 0.0)


def contact_wheels(traj: Trajectory) -> list[str]:
    """The wheels whose contact columns ``traj`` has, in their order: the four of
    :data:`~ttwr_mj.core.params.WHEELS` for one trailer, every wheel of a train (its
    trailers' slip counts as the first's: :func:`slipping`); none for a slip-free run."""
    return [c.removeprefix("lat_slip_") for c in traj.columns if c.startswith("lat_slip_")]


def slipping(traj: Trajectory, criteria: Criteria = CRITERIA) -> np.ndarray:
    """Per sample, whether some loaded wheel slips faster than ``criteria.slip_speed``
    (boolean (N,); all false without contact columns)."""
    speeds = slip_speeds(traj)
    if speeds is None:
        return np.zeros(len(traj), dtype=bool)
    return (speeds > criteria.slip_speed).any(axis=1)


def _intervals(traj: Trajectory) -> tuple[np.ndarray, np.ndarray]:
    """Durations [s] and arc lengths [m] of the intervals after each sample (0 after the
    last): sample k stands for [t_k, t_k+1]."""
    return (np.append(np.diff(traj["t"]), 0.0), np.append(np.abs(np.diff(traj["s"])), 0.0))


def slip_summary(traj: Trajectory, criteria: Criteria = CRITERIA) -> dict[str, float]:
    """How much a run slipped, integrated over its samples (each sample stands for the
    interval up to the next): ``slip_time_s`` and ``slip_arc_m``, the time and the arc
    length of P during which some wheel slipped (:func:`slipping`); ``slip_distance_m``,
    the distance the four contact points slid (sum over wheels of the integral of their slip
    speed); ``slip_energy_j``, the energy friction dissipated (integral of the
    ``slip_power_<wheel>`` columns, sum over wheels); ``slip_speed_max_mps``. Zeros for a
    slip-free run."""
    speeds = slip_speeds(traj)
    if speeds is None or not len(traj):
        return {"slip_time_s": 0.0, "slip_arc_m": 0.0, "slip_distance_m": 0.0,
                "slip_energy_j": 0.0, "slip_speed_max_mps": 0.0}
    dt, ds = _intervals(traj)
    slip = (speeds > criteria.slip_speed).any(axis=1)
    power = sum(traj[f"slip_power_{w}"] for w in contact_wheels(traj))
    return {"slip_time_s": float(dt[slip].sum()), "slip_arc_m": float(ds[slip].sum()),
            "slip_distance_m": float((speeds.sum(axis=1) * dt).sum()),
            "slip_energy_j": float((power * dt).sum()),
            "slip_speed_max_mps": float(speeds.max())}


def jackknifed(t: float, betas: Sequence[float]) -> tuple[Status, str] | None:
    """``(jackknifed, message)`` when one of the steering angles ``betas`` (beta_k [rad] of
    each hitch, the first first) has reached :data:`HITCH_LIMIT` at time ``t`` [s], naming
    the first such hitch (``hitch 1 (beta_1)``); else None."""
    for k, beta in enumerate(betas):
        if abs(beta) >= HITCH_LIMIT:
            return Status.JACKKNIFED, (
                f"t = {t:.4f} s: hitch {k} ({hitch_names(k)[1]}) reached the hitch limit: "
                f"|beta| = {abs(beta):.4f} rad >= {HITCH_LIMIT:.4f} rad (the end of the "
                f"steering range pi/2: the trailer's axle along its link)")
    return None


def beta_columns(traj: Trajectory) -> list[str]:
    """The steering angles' columns of ``traj``, hitch by hitch (``beta``, ``beta_1``, ...)."""
    out: list[str] = []
    while hitch_names(len(out))[1] in traj.columns:
        out.append(hitch_names(len(out))[1])
    return out


def hitch_limit_sample(traj: Trajectory) -> tuple[int, int] | None:
    """(sample, hitch) of the first sample of ``traj`` where a hitch's |beta_k| reached
    :data:`HITCH_LIMIT` (the first such hitch), or None."""
    columns = beta_columns(traj)
    if not columns or not len(traj):
        return None
    over = np.column_stack([np.abs(traj[c]) >= HITCH_LIMIT for c in columns])
    hits = np.flatnonzero(over.any(axis=1))
    if not len(hits):
        return None
    return int(hits[0]), int(np.argmax(over[hits[0]]))


def jackknifed_hitch(traj: Trajectory) -> int | None:
    """The hitch whose limit a ``jackknifed`` run reached (None for any other status): the
    first to reach it (:func:`hitch_limit_sample`), or, for a slip-free plant that stopped
    in the period that would cross it, the one of the largest |beta_k| at the last sample."""
    if traj.status != Status.JACKKNIFED or not len(traj):
        return None
    reached = hitch_limit_sample(traj)
    if reached is not None:
        return reached[1]
    return int(np.argmax([abs(traj[c][-1]) for c in beta_columns(traj)]))


def off_reference(points: np.ndarray, reference: np.ndarray,
                  step: float = REFERENCE_STEP) -> np.ndarray:
    """Distance [m] of each point (N, 2) to the polyline ``reference`` (M, 2): a run's body
    against the path its slip-free twin's body followed. The polyline is resampled at
    ``step`` [m] and the distance taken to the nearest resampled point (within step / 2 of
    the distance to the polyline)."""
    ref = np.asarray(reference, dtype=float).reshape(-1, 2)
    seg = np.hypot(*np.diff(ref, axis=0).T)
    arc = np.concatenate([[0.0], np.cumsum(seg)])
    grid = np.linspace(0.0, arc[-1], max(2, math.ceil(arc[-1] / step) + 1))
    dense = np.column_stack([np.interp(grid, arc, ref[:, 0]), np.interp(grid, arc, ref[:, 1])])
    # unbalanced, uncompacted, as Curve.nearest's: half the query time for a run that left it
    tree = cKDTree(dense, leafsize=32, compact_nodes=False, balanced_tree=False)
    dist, _ = tree.query(np.asarray(points, dtype=float).reshape(-1, 2))
    return dist


def further_off_twin(traj: Trajectory, twin: Trajectory | None) -> list[np.ndarray]:
    """A train's trailers 1, 2, ...: each one's distance [m] from the path its twin's same
    trailer followed, per sample (:func:`off_reference`); empty for one trailer or without a
    twin."""
    if twin is None or not len(twin):
        return []
    out, k = [], 1
    while pose_names(k)[0] in traj.columns:
        x, y, _ = pose_names(k)
        out.append(off_reference(np.column_stack([traj[x], traj[y]]),
                                 np.column_stack([twin[x], twin[y]])))
        k += 1
    return out


def summary(path: Curve, traj: Trajectory, criteria: Criteria = CRITERIA,
            twin: Trajectory | None = None,
            near: tuple[np.ndarray, np.ndarray] | None = None) -> dict[str, Any]:
    """What the regime is judged on, JSON-ready: the tractor's :func:`~ttwr_mj.core.metrics.
    progress` along the path at the end (``progress_m``) and as a fraction of the path
    (``path_covered``), whether that is the whole path (``complete``: at least
    ``completion`` of it, the tractor on the path at the end), the distance from P to the
    path's end (``goal_distance_m``), the tractor's largest cross-track error and when, the
    trailer's largest distance from the path its slip-free ``twin``'s trailer followed
    (``trailer_off_twin_max_m``, None without a twin), which bodies left the path
    (``left_path``), the distance P moved over the last ``stall_time``, the slip of
    :func:`slip_summary` and the criteria; for a train each further trailer's largest
    distance from its twin's path (``further_trailers_off_twin_max_m``), and for a run whose
    hitch reached :data:`HITCH_LIMIT` ``hitch_limit``: the hitch, the sample and time of
    :func:`hitch_limit_sample` and when a body first left the path (None: never). ``near``
    is :meth:`~ttwr_mj.core.curves.Curve.nearest` of the tractor's points, if already
    known."""
    if not len(traj):
        return {"path_covered": 0.0, "progress_m": 0.0, "complete": False, "left_path": None,
                "criteria": criteria.to_dict()}
    xy = traj.tractor_xy()
    if near is None:
        near = path.nearest(xy)
    done = float(progress(path, xy, near)[-1])
    off = cross_track(path, xy, near)
    k = int(np.argmax(off))
    t = traj["t"]
    recent = t >= t[-1] - criteria.stall_time
    moved = float(np.hypot(*(xy[recent][-1] - xy[recent][0])))
    covered = done / path.length
    trailer_off = None if twin is None or not len(twin) else off_reference(
        traj.trailer_xy(), twin.trailer_xy())
    trailer = None if trailer_off is None else float(trailer_off.max())
    further_off = further_off_twin(traj, twin)
    further = [float(d.max()) for d in further_off]
    left = [body for body, value in (("tractor", float(off[k])), ("trailer", trailer),
                                     *((f"trailer {j}", x) for j, x in enumerate(further, 1)))
            if value is not None and value > criteria.path_tolerance]
    reached = hitch_limit_sample(traj)
    limit = {}
    if reached is not None:
        away = np.logical_or.reduce([d > criteria.path_tolerance for d in
                                     (off, *([] if trailer_off is None else [trailer_off]),
                                      *further_off)])
        first = np.flatnonzero(away)
        limit = {"hitch_limit": {"hitch": reached[1], "sample": reached[0],
                                 "t_s": float(t[reached[0]]),
                                 "left_path_t_s": float(t[first[0]]) if len(first) else None}}
    return {"path_covered": covered, "progress_m": done,
            "complete": covered >= criteria.completion and off[-1] <= criteria.path_tolerance,
            "goal_distance_m": float(np.hypot(*(xy[-1] - path.position(path.length)))),
            "tractor_off_path_max_m": float(off[k]), "tractor_off_path_t_s": float(t[k]),
            "trailer_off_twin_max_m": trailer, "left_path": " and ".join(left) or None,
            **({"further_trailers_off_twin_max_m": further} if further else {}), **limit,
            "duration_s": float(t[-1] - t[0]), "moved_last_m": moved,
            **slip_summary(traj, criteria), "criteria": criteria.to_dict()}


def covered_path(traj: Trajectory) -> bool:
    """Whether a judged run (:func:`judge`) covered its whole path without failing or
    reaching the hitch limit: its metrics are those of a whole run."""
    return (traj.status not in FAILURES and traj.status != Status.JACKKNIFED
            and bool(traj.meta.get("regime", {}).get("complete", False)))


def judge(path: Curve, traj: Trajectory, criteria: Criteria = CRITERIA,
          twin: Trajectory | None = None,
          near: tuple[np.ndarray, np.ndarray] | None = None) -> Trajectory:
    """``traj`` with the status of its physical regime (see the module notes) and
    ``meta["regime"]`` (:func:`summary`; ``twin``, the run's slip-free twin, judges the
    trailer too; ``near``, :meth:`~ttwr_mj.core.curves.Curve.nearest` of the tractor's
    points if already known). A run that stopped on a failure, at the hitch limit (a
    slip-free plant) or tipped over keeps its status and message."""
    info = summary(path, traj, criteria, twin, near)
    meta = {**traj.meta, "regime": info}
    status, message = traj.status, traj.message
    if status == Status.OK and len(traj):
        pct = f"{100.0 * info['path_covered']:.1f} %"
        limit = info.get("hitch_limit")
        if limit is not None and (limit["left_path_t_s"] is None
                                  or limit["left_path_t_s"] >= limit["t_s"]):
            i = limit["sample"]
            status, text = jackknifed(limit["t_s"], [traj[c][i] for c in beta_columns(traj)])
            message = f"{text}; {pct} of the path covered"
        elif info["left_path"] is not None:
            status = Status.LOST
            parts = []
            if info["tractor_off_path_max_m"] > criteria.path_tolerance:
                parts.append(f"the tractor left the path: {info['tractor_off_path_max_m']:.3g} "
                             f"m off at t = {info['tractor_off_path_t_s']:.3g} s")
            if info["trailer_off_twin_max_m"] is not None \
                    and info["trailer_off_twin_max_m"] > criteria.path_tolerance:
                parts.append(f"the trailer left its slip-free twin's path: "
                             f"{info['trailer_off_twin_max_m']:.3g} m off")
            for j, x in enumerate(info.get("further_trailers_off_twin_max_m", ()), 1):
                if x > criteria.path_tolerance:
                    parts.append(f"trailer {j} left its slip-free twin's path: {x:.3g} m off")
            message = (f"{'; '.join(parts)} (tolerance {criteria.path_tolerance:g} m); {pct} "
                       "of the path covered")
        elif not info["complete"]:
            stalled = (info["duration_s"] >= criteria.stall_time
                       and info["moved_last_m"] < criteria.stall_distance)
            status = Status.STALLED if stalled else Status.INCOMPLETE
            message = (f"{pct} of the path covered by t = {traj['t'][-1]:.3g} s, "
                       f"{info['goal_distance_m']:.3g} m from the goal; P moved "
                       f"{info['moved_last_m']:.3g} m in the last "
                       f"{min(criteria.stall_time, info['duration_s']):.3g} s")
        elif info["slip_speed_max_mps"] > criteria.slip_speed:
            status = Status.SLIPPED
            message = (f"wheels slipped for {info['slip_time_s']:.3g} s (up to "
                       f"{info['slip_speed_max_mps']:.3g} m/s, criterion "
                       f"{criteria.slip_speed:g} m/s)")
    return Trajectory(traj.data, meta, status, message)
