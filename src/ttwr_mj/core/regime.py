"""The physical regime of a run: rolled, slipped, lost the path, stalled or incomplete,
judged once, with the criteria in one place (:class:`Criteria`, recorded with every run).

A run whose loop ended normally (at the end of the path or at t_end) gets its status here
(:func:`judge`, in this order):

1. ``lost``: the tractor's largest distance to the path (:func:`~ttwr_mj.core.metrics.
   cross_track`, the path extended by its end tangents) exceeds ``path_tolerance``;
2. ``stalled`` / ``incomplete``: it ended at t_end having covered less than ``completion``
   of the path (s / length), ``stalled`` when P moved less than ``stall_distance`` over the
   last ``stall_time``, else ``incomplete``;
3. ``slipped``: some loaded wheel's contact point slid faster than ``slip_speed``
   (:func:`slipping`; MuJoCo runs only: the slip-free plant has no slip);
4. ``ok`` (rolled) otherwise.

Runs that stopped on a failure keep their status (``singular``, ``diverged``, ``error``,
``timeout``); for every run :func:`summary` gives the fraction of the path covered, so that
the metrics of a run that ended early are never read as those of a whole run.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from ttwr_mj.core.curves import Curve
from ttwr_mj.core.errors import require_positive, require_range
from ttwr_mj.core.metrics import cross_track
from ttwr_mj.core.params import WHEELS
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


def slip_speeds(traj: Trajectory) -> np.ndarray | None:
    """Speed [m/s] of each wheel's contact point relative to the ground, (N, 4), 0 where the
    wheel carries no load; None for a trajectory without contact columns (slip-free)."""
    if "lat_slip_tractor_right" not in traj.columns:
        return None
    speed = np.column_stack([np.hypot(traj[f"lat_slip_{w}"], traj[f"long_slip_{w}"])
                             for w in WHEELS])
    loaded = np.column_stack([traj[f"load_{w}"] > 0.0 for w in WHEELS])
    return np.where(loaded, speed, 0.0)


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
    power = sum(traj[f"slip_power_{w}"] for w in WHEELS)
    return {"slip_time_s": float(dt[slip].sum()), "slip_arc_m": float(ds[slip].sum()),
            "slip_distance_m": float((speeds.sum(axis=1) * dt).sum()),
            "slip_energy_j": float((power * dt).sum()),
            "slip_speed_max_mps": float(speeds.max())}


def summary(path: Curve, traj: Trajectory, criteria: Criteria = CRITERIA) -> dict[str, Any]:
    """What the regime is judged on, JSON-ready: the fraction of the path covered
    (``path_covered`` = s_end / length, at most 1), whether that is the whole path
    (``complete``), the tractor's largest cross-track error and when, the distance P moved
    over the last ``stall_time``, the slip of :func:`slip_summary` and the criteria."""
    if not len(traj):
        return {"path_covered": 0.0, "complete": False, "criteria": criteria.to_dict()}
    covered = min(float(traj["s"][-1]) / path.length, 1.0)
    off = cross_track(path, traj.tractor_xy())
    k = int(np.argmax(off))
    t = traj["t"]
    recent = t >= t[-1] - criteria.stall_time
    xy = traj.tractor_xy()[recent]
    moved = float(np.hypot(*(xy[-1] - xy[0]))) if len(xy) else 0.0
    return {"path_covered": covered, "complete": covered >= criteria.completion,
            "tractor_off_path_max_m": float(off[k]), "tractor_off_path_t_s": float(t[k]),
            "moved_last_m": moved, **slip_summary(traj, criteria),
            "criteria": criteria.to_dict()}


def covered_path(traj: Trajectory) -> bool:
    """Whether a judged run (:func:`judge`) covered its whole path without failing or
    stopping at the singularity: its metrics are those of a whole run."""
    return (traj.status not in FAILURES and traj.status != Status.SINGULAR
            and bool(traj.meta.get("regime", {}).get("complete", False)))


def judge(path: Curve, traj: Trajectory, criteria: Criteria = CRITERIA) -> Trajectory:
    """``traj`` with the status of its physical regime (see the module notes) and
    ``meta["regime"]`` (:func:`summary`). A run that stopped on a failure or at the
    singularity keeps its status and message."""
    info = summary(path, traj, criteria)
    meta = {**traj.meta, "regime": info}
    status, message = traj.status, traj.message
    if status == Status.OK and len(traj):
        pct = f"{100.0 * info['path_covered']:.1f} %"
        if info["tractor_off_path_max_m"] > criteria.path_tolerance:
            status = Status.LOST
            message = (f"the tractor left the path: {info['tractor_off_path_max_m']:.3g} m off "
                       f"at t = {info['tractor_off_path_t_s']:.3g} s (tolerance "
                       f"{criteria.path_tolerance:g} m); {pct} of the path covered")
        elif not info["complete"]:
            stalled = info["moved_last_m"] < criteria.stall_distance
            status = Status.STALLED if stalled else Status.INCOMPLETE
            message = (f"{pct} of the path covered by t = {traj['t'][-1]:.3g} s; P moved "
                       f"{info['moved_last_m']:.3g} m in the last {criteria.stall_time:g} s")
        elif info["slip_speed_max_mps"] > criteria.slip_speed:
            status = Status.SLIPPED
            message = (f"wheels slipped for {info['slip_time_s']:.3g} s (up to "
                       f"{info['slip_speed_max_mps']:.3g} m/s, criterion "
                       f"{criteria.slip_speed:g} m/s)")
    return Trajectory(traj.data, meta, status, message)
