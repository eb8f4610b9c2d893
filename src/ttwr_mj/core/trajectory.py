"""The trajectory record every plant returns, and its files.

A trajectory is a table of samples (one row per record time) with the columns of
:data:`BASE_COLUMNS` (SI units, angles in radians) plus any plant-specific columns (the MuJoCo
plant adds contact columns), and a metadata dict (parameters, settings, versions, status).
It is saved as ``trajectory.csv`` with a header and ``trajectory.json`` beside it.
"""

from __future__ import annotations

import csv
import enum
import io
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ttwr_mj.core.formats import FORMATS, check_format
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.topology import pose_names

__all__ = [
    "APPLIED_COLUMNS",
    "BASE_COLUMNS",
    "FAILURES",
    "REGIMES",
    "SPIN_COLUMNS",
    "Status",
    "Trajectory",
]

#: t [s]; P = (x, y) [m] and tractor yaw theta; Q = (x0, y0) and trailer yaw theta0;
#: hitch angle phi = theta - theta0 and steering angle beta; tractor speed v [m/s] and yaw rate
#: omega [rad/s]; arc length s [m] travelled by P; wheel torques T_r, T_l [N m]. Generated from
#: the one-trailer robot's topology (:meth:`ttwr_mj.core.topology.Topology.base_columns`).
BASE_COLUMNS = RobotParams().topology.base_columns()
#: Columns of every plant beside the base ones: the spin rates [rad/s] of the two driven
#: wheels about their axles (positive rolling forward), the drives' speed.
SPIN_COLUMNS = ("spin_tractor_right", "spin_tractor_left")
#: The torques the drives applied [N m] when commanded T_r, T_l at the sample's wheel speeds
#: (:mod:`ttwr_mj.core.motor`; equal to T_r, T_l with ideal actuators). ``T_r``, ``T_l`` are
#: the torques the controller commanded.
APPLIED_COLUMNS = ("T_r_applied", "T_l_applied")


class Status(enum.StrEnum):
    """How a run ended: a physical regime (a result, :data:`REGIMES`) or a failure
    (:data:`FAILURES`). The criteria of the regimes are :class:`ttwr_mj.core.regime.Criteria`.
    """

    OK = "ok"  # rolled: covered the path, on it, no wheel slipping beyond the criterion
    SLIPPED = "slipped"  # covered the path, on it, but a wheel slipped beyond the criterion
    LOST = "lost"  # the tractor left the path by more than the path tolerance
    STALLED = "stalled"  # ended at t_end short of the path's end, no longer moving
    INCOMPLETE = "incomplete"  # ended at t_end short of the path's end, still moving
    JACKKNIFED = "jackknifed"  # a hitch reached the end of its steering range, |beta_k| =
    #                            pi/2: the trailer's axle along its link, the train folded;
    #                            the message names the hitch (ttwr_mj.core.regime.HITCH_LIMIT)
    TIPPED = "tipped"  # a body tipped over, or the robot reared up or left the ground
    #                    (MuJoCo): physics the planar models do not describe, a result
    DIVERGED = "diverged"  # numerical failure: non-finite state, MuJoCo warning, a body
    #                        sunk into the floor
    ERROR = "error"  # an exception in the run
    TIMEOUT = "timeout"  # the run exceeded its wall-clock budget

    @classmethod
    def _missing_(cls, value: object) -> Status | None:
        """Version 2 of the status set (``docs/migrations.md``): its ``singular`` (|beta|
        reached pi/2 on a slip-free plant) is the hitch limit, ``jackknifed``."""
        return cls.JACKKNIFED if value == "singular" else None


#: Statuses that are results of the physics.
REGIMES = frozenset({Status.OK, Status.SLIPPED, Status.LOST, Status.STALLED,
                     Status.INCOMPLETE, Status.TIPPED, Status.JACKKNIFED})
#: Statuses of a run that failed: its numbers describe no physical regime.
FAILURES = frozenset({Status.DIVERGED, Status.ERROR, Status.TIMEOUT})


@dataclass
class Trajectory:
    """Samples of one closed-loop run.

    ``data`` maps each column name to a 1-D float array; all arrays have the same length.
    ``meta`` is JSON-serialisable (parameters, settings, versions, engine).
    """

    data: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)
    status: Status = Status.OK
    message: str = ""

    def __post_init__(self) -> None:
        missing = [c for c in BASE_COLUMNS if c not in self.data]
        if missing:
            raise ValueError(f"trajectory lacks the columns {missing}")
        lengths = {len(v) for v in self.data.values()}
        if len(lengths) > 1:
            raise ValueError(f"trajectory columns differ in length: {sorted(lengths)}")

    def __getitem__(self, column: str) -> np.ndarray:
        return self.data[column]

    def __len__(self) -> int:
        return len(self.data["t"])

    @property
    def columns(self) -> list[str]:
        return list(self.data)

    def tractor_xy(self) -> np.ndarray:
        """Positions of P, shape (N, 2) [m]."""
        return np.column_stack([self.data["x"], self.data["y"]])

    def trailer_xy(self, k: int = 0) -> np.ndarray:
        """Positions of trailer ``k``'s axle midpoint Q_k (columns ``x{k}``, ``y{k}``; Q for
        k = 0, the first trailer), shape (N, 2) [m]."""
        x, y, _ = pose_names(k)
        return np.column_stack([self.data[x], self.data[y]])

    def save(self, directory: str | Path, write: Callable[[Path, str], object]) -> None:
        """Write ``trajectory.csv`` and ``trajectory.json`` into ``directory``, each file by
        ``write(path, text)``: the command line passes
        :func:`ttwr_mj.jobs.files.atomic_write_text` (the core writes no files itself)."""
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        cols = self.columns
        writer.writerow(cols)
        table = np.column_stack([self.data[c] for c in cols]) if len(self) else []
        for row in table:
            writer.writerow([repr(float(v)) for v in row])
        write(directory / "trajectory.csv", buf.getvalue())
        meta = {**self.meta, "status": str(self.status), "message": self.message,
                "formats": {kind: FORMATS[kind] for kind in ("trajectory", "statuses")}}
        write(directory / "trajectory.json",
              json.dumps(meta, indent=2, sort_keys=True, default=str) + "\n")

    @classmethod
    def load(cls, directory: str | Path) -> Trajectory:
        """Read a trajectory written by :meth:`save`."""
        directory = Path(directory)
        with open(directory / "trajectory.csv", newline="") as fh:
            rows = list(csv.reader(fh))
        header, body = rows[0], rows[1:]
        arr = np.array(body, dtype=float).reshape(len(body), len(header))
        data = {name: arr[:, i].copy() for i, name in enumerate(header)}
        meta = json.loads((directory / "trajectory.json").read_text())
        formats = meta.pop("formats", {})
        for kind in ("trajectory", "statuses"):
            check_format(kind, formats.get(kind), str(directory / "trajectory.json"))
        status = Status(meta.pop("status"))
        message = meta.pop("message", "")
        return cls(data=data, meta=meta, status=status, message=message)
