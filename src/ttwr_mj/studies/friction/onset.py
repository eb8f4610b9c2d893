"""Where the slip-free regime of Assumption 1 ends, judged: which cases of a friction sweep
have left it, and the onset friction of each (scenario, speed scale, mu, a) group.

Breakdown criterion
-------------------
A group's cases differ only in the swept friction: the floor's, or (a patch-friction sweep)
the ground patches' (:func:`~ttwr_mj.studies.friction.cases.swept_value`). Within one group
the *floor* is the smallest largest-lateral-slip among the ``ok`` cases:
the high-friction plateau of the soft contacts' steady slip (models/README.md, step 13),
which does not depend on the friction. A case has left the slip-free regime when

1. its status is not ``ok``: a physical regime past the onset (slipped, lost the path,
   stalled, incomplete: :mod:`ttwr_mj.core.regime`) or a failure (diverged: tipped, left
   the ground, MuJoCo warning), or
2. its largest lateral wheel slip exceeds ``ONSET_SLIP_FACTOR`` x the floor, or
3. its tractor or trailer deviation from the analytic twin exceeds the group's smallest by
   more than ``DEVIATION_TOLERANCE`` (the MuJoCo plant follows a slightly different path at
   any friction, so the deviation is measured against its own high-friction value).

If even the floor is above ``ONSET_SLIP_FACTOR`` x the plant's documented floor
(:func:`ttwr_mj.plants.mujoco.mjcf.slip_floor` along the twin), no case of the group is
slip-free. The onset friction is bracketed by the largest friction that breaks down and the
next one above it (all cases above are slip-free); its estimate is their geometric mean.
The prediction is the Coulomb demand of the wheels on the ground swept (``mu_required_floor``
or ``mu_required_patches``, :func:`ttwr_mj.core.coulomb.coulomb_estimate`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from ttwr_mj.core.params import WHEELS
from ttwr_mj.core.trajectory import Status
from ttwr_mj.output.tables import csv_text
from ttwr_mj.studies.friction.cases import group_of, swept_value

ONSET_SLIP_FACTOR = 5.0  # criterion 2: lateral slip above this many floors
DEVIATION_TOLERANCE = 0.02  # [m] criterion 3

#: The configuration values copied into a case's row.
CONFIG_FIELDS = ("scenario", "speed_scale", "friction", "patch_friction", "swept", "mu", "link",
                 "t_end", "actuator")
CSV_COLUMNS = (
    *CONFIG_FIELDS, "status", "slip_free",
    "max_lateral_slip_mps", "rms_lateral_slip_mps", "max_longitudinal_slip_mps",
    "rms_longitudinal_slip_mps", "tractor_deviation_max_m", "trailer_deviation_max_m",
    "max_friction_use", "max_gear_residual_rad", "floor_mps", "floor_predicted_mps",
    "mu_required", "mu_required_lateral", "mu_required_wheel", "newton_euler_residual",
    "peak_speed_mps",
    "t_end_s", "s_end_m", "path_covered",
    "slip_time_s", "slip_arc_m", "slip_distance_m", "slip_energy_j", "slip_speed_max_mps",
    "tractor_off_path_max_m", "trailer_off_path_max_m", "speed_lag_max_mps", "arc_lag_max_m",
    "spin_max_rps", "torque_commanded_max_nm", "torque_applied_max_nm",
    "mu_required_floor", "mu_required_patches",
    *(f"max_lat_slip_{w}" for w in WHEELS), *(f"rms_lat_slip_{w}" for w in WHEELS),
    *(f"max_long_slip_{w}" for w in WHEELS), "message", "key",
)


def case_rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per case record, classified (``floor_mps``, ``slip_free``), sorted by
    scenario (in the order given), speed scale and friction."""
    order = {}
    rows = []
    for rec in records:
        cfg = rec["config"]
        order.setdefault(cfg["scenario"], len(order))
        row = {k: cfg[k] for k in CONFIG_FIELDS}
        row.update(status=rec["status"], message=rec["message"], key=rec["key"])
        row.update({k: math.nan for k in CSV_COLUMNS if k not in row})  # a failed run
        row["mu_required_wheel"] = ""
        row.update(rec["metrics"])
        rows.append(row)
    rows.sort(key=lambda r: (order[r["scenario"]], r["speed_scale"], r["mu"], r["link"],
                             r["t_end"], r["friction"], r["patch_friction"] or 0.0))
    for group in _groups(rows).values():
        floor, tractor, trailer = _baseline(group)
        for row in group:
            row["floor_mps"] = floor
            row["slip_free"] = _slip_free(row, floor, tractor, trailer)
    return rows


def _groups(rows: Sequence[dict[str, Any]]) -> dict[tuple, list[dict[str, Any]]]:
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(group_of(row), []).append(row)
    return groups


def _baseline(group: Sequence[Mapping[str, Any]]) -> tuple[float, float, float]:
    """(floor, smallest tractor deviation, smallest trailer deviation) over the ok cases;
    the floor is infinite (nothing slip-free) when no case is ok or the plateau is not
    reached (floor above ONSET_SLIP_FACTOR x the documented floor)."""
    ok = [r for r in group if r["status"] == Status.OK]
    if not ok:
        return math.inf, math.inf, math.inf
    floor = min(r["max_lateral_slip_mps"] for r in ok)
    if floor > ONSET_SLIP_FACTOR * max(r["floor_predicted_mps"] for r in ok):
        floor = math.inf
    return (floor, min(r["tractor_deviation_max_m"] for r in ok),
            min(r["trailer_deviation_max_m"] for r in ok))


def _slip_free(row: Mapping[str, Any], floor: float, tractor: float, trailer: float) -> bool:
    return (row["status"] == Status.OK and math.isfinite(floor)
            and row["max_lateral_slip_mps"] <= ONSET_SLIP_FACTOR * floor
            and row["tractor_deviation_max_m"] <= tractor + DEVIATION_TOLERANCE
            and row["trailer_deviation_max_m"] <= trailer + DEVIATION_TOLERANCE)


def onsets(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per group (scenario, speed scale, mu, a, actuator, what is swept): the measured onset
    friction and the prediction.

    ``bracket`` = [largest swept friction that breaks down, smallest one above which every
    case is slip-free] (None below or above the swept range); ``measured`` is their
    geometric mean when both exist, else None; ``predicted`` the Coulomb demand of the
    wheels on the swept ground (``mu_required_floor`` or ``mu_required_patches``), with the
    wheel, the time and the lateral-only demand on that ground; ``ratio`` = measured /
    predicted.
    """
    out = []
    for group in _groups(rows).values():
        broken = [swept_value(r) for r in group if not r["slip_free"]]
        lo = max(broken) if broken else None
        above = [swept_value(r) for r in group if lo is None or swept_value(r) > lo]
        hi = min(above) if above else None
        measured = math.sqrt(lo * hi) if lo is not None and hi is not None else None
        first = next((r for r in group if r["mu_required_wheel"]), group[0])
        swept = first["swept"]
        ground = "mu_required_floor" if swept == "friction" else "mu_required_patches"
        predicted = math.nan if first[ground] is None else first[ground]
        out.append({
            **{k: first[k] for k in ("scenario", "speed_scale", "mu", "link", "t_end",
                                     "actuator", "swept")},
            "floor_friction": first["friction"], "patch_friction": first["patch_friction"],
            "measured": measured, "bracket": [lo, hi], "predicted": predicted,
            # where the demand on the swept ground is reached (untouched ground: the run's)
            **{f"predicted_{name}": _either(first.get(f"{ground}_{name}"),
                                            first[f"mu_required_{name}"])
               for name in ("lateral", "wheel", "t_s")},
            "newton_euler_residual": first["newton_euler_residual"],
            "ratio": None if measured is None or not predicted > 0 else measured / predicted,
            "peak_speed_mps": first["peak_speed_mps"], "floor_mps": first["floor_mps"],
            "floor_predicted_mps": first["floor_predicted_mps"],
            "frictions": [swept_value(r) for r in group],
        })
    return out


def _either(value: Any, otherwise: Any) -> Any:
    return otherwise if value is None or value == "" else value


def criterion_text() -> str:
    return (f"a case has left the slip-free regime when its status is not ok, or its largest "
            f"lateral wheel slip exceeds {ONSET_SLIP_FACTOR:g} x the floor (the smallest "
            f"largest-lateral-slip among the ok cases of its scenario and speed scale: the "
            f"high-friction plateau of the soft contacts), or its tractor or trailer deviation "
            f"from the analytic twin exceeds the group's smallest by more than "
            f"{100 * DEVIATION_TOLERANCE:g} cm")


def sweep_aggregate(records: Sequence[Mapping[str, Any]]) -> tuple[str, dict[str, Any]]:
    """(cases.csv text, onset.json object) of a friction sweep's records."""
    rows = case_rows(records)
    versions = records[0]["versions"] if records else {}
    return csv_text(CSV_COLUMNS, rows), {
        "criterion": criterion_text(), "slip_factor": ONSET_SLIP_FACTOR,
        "deviation_tolerance_m": DEVIATION_TOLERANCE, "versions": versions,
        "onsets": onsets(rows), "statuses": status_table(rows)}


def status_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """How the cases ended, per speed scale: ``{"speed_scale", "cases", "slip_free", STATUS:
    count, ...}`` (every status of :class:`~ttwr_mj.core.trajectory.Status`, 0 when none)."""
    out = []
    for scale in sorted({r["speed_scale"] for r in rows}):
        part = [r for r in rows if r["speed_scale"] == scale]
        out.append({"speed_scale": scale, "cases": len(part),
                    "slip_free": sum(bool(r["slip_free"]) for r in part),
                    **{str(status): sum(r["status"] == status for r in part)
                       for status in Status}})
    return out
