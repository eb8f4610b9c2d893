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

import json
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

from ttwr_mj.core.params import WHEELS
from ttwr_mj.core.trajectory import Status
from ttwr_mj.output.tables import csv_text
from ttwr_mj.studies.ensemble import (
    convergence_note,
    distribution,
    proportion,
    status_probabilities,
)
from ttwr_mj.studies.friction.cases import case_identity, group_of, swept_value

ONSET_SLIP_FACTOR = 5.0  # criterion 2: lateral slip above this many floors
DEVIATION_TOLERANCE = 0.02  # [m] criterion 3
#: The statuses of a run that may be slip-free: it rolled over the whole path, or t_end cut
#: it short while it rolled.
SLIP_FREE_STATUSES = frozenset({Status.OK, Status.INCOMPLETE})
#: Which of a sweep's columns and verdicts hold over the solver ladder and which are
#: qualitative (results/convergence/: the onsets' brackets overlap and the ensembles'
#: status probabilities agree over the numerical rungs; one run past the onset is chaotic).
CONVERGED = convergence_note(
    ["onsets (bracket, measured, ratio)", "slip_free", "status (slip-free cases)",
     "every column of the slip-free cases", "verdict and p_<status> (ensembles, within their "
     "intervals)", "ensembles.json"],
    ["status and every other column of member 0 of a case past the onset (one run of a "
     "chaotic regime: read its ensemble)"])
#: Most frictions a pass of the refinement adds inside one bracket, and most passes.
REFINE_POINTS, REFINE_PASSES = 15, 4
#: The refinement stops when the onset's bracket is this narrow (hi / lo - 1).
ONSET_RESOLUTION = 0.02

#: The statuses whose ensemble probabilities a row carries (``p_<status>`` and its interval).
ROW_STATUSES = (Status.OK, Status.SLIPPED, Status.LOST, Status.INCOMPLETE, Status.STALLED,
                Status.TIPPED, Status.DIVERGED)
#: The configuration values copied into a case's row.
CONFIG_FIELDS = ("scenario", "speed_scale", "friction", "patch_friction", "swept", "mu", "link",
                 "t_end", "actuator", "stage", "rung")
CSV_COLUMNS = (
    *CONFIG_FIELDS, "status", "slip_free", "verdict", "ensemble_runs",
    *(f"p_{s}{end}" for s in ROW_STATUSES for end in ("", "_lo", "_hi")),
    "goal_distance_m", "trailer_off_twin_max_m", "left_path",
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


#: The metrics whose ensemble distributions ``ensembles.json`` holds.
ENSEMBLE_METRICS = ("tractor_off_path_max_m", "trailer_off_path_max_m",
                    "trailer_off_twin_max_m", "slip_speed_max_mps", "max_lateral_slip_mps",
                    "path_covered", "goal_distance_m", "slip_time_s", "slip_energy_j")
#: A case's status is decided when the Wilson interval of its most probable status lies
#: above this probability; otherwise the case is ``mixed``.
DECIDED = 0.5


def identity_key(config: Mapping[str, Any]) -> str:
    """A case's identity (:func:`~ttwr_mj.studies.friction.cases.case_identity`) as text."""
    return json.dumps(case_identity(config), sort_keys=True)


def ensembles(records: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, Any]]:
    """Per case that has an ensemble (members >= 1 among ``records``, with its member 0):
    the probability of each status with its interval, the distribution of each of
    :data:`ENSEMBLE_METRICS`, the verdict (the most probable status, or ``mixed`` when its
    interval reaches down to :data:`DECIDED`), keyed by the case's identity."""
    by: dict[str, list[Mapping[str, Any]]] = {}
    for rec in records:
        by.setdefault(identity_key(rec["config"]), []).append(rec)
    out = {}
    for key, group in by.items():
        if len(group) < 2:
            continue
        probs = status_probabilities(r["status"] for r in group)
        top, share = next(iter(probs.items()))
        out[key] = {
            "runs": len(group), "statuses": probs,
            "verdict": top if share["ci"][0] > DECIDED else "mixed",
            "metrics": {m: distribution([r["metrics"].get(m) for r in group])
                        for m in ENSEMBLE_METRICS},
        }
    return out


def case_rows(records: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """One row per case (member 0 of each; its ensemble's probabilities beside it when it
    has one), classified (``floor_mps``, ``slip_free``), sorted by scenario (in the order
    given), speed scale and friction."""
    order = {}
    rows = []
    runs = ensembles(records)
    for rec in records:
        cfg = rec["config"]
        if cfg.get("member", 0) != 0:
            continue
        order.setdefault(cfg["scenario"], len(order))
        row = {k: cfg.get(k) for k in CONFIG_FIELDS}
        row["stage"] = cfg.get("stage", "grid")
        row.update(status=rec["status"], message=rec["message"], key=rec["key"])
        row.update({k: math.nan for k in CSV_COLUMNS if k not in row})  # a failed run
        row["mu_required_wheel"] = ""
        row.update(rec["metrics"])
        ens = runs.get(identity_key(cfg))
        row["ensemble_runs"] = ens["runs"] if ens else 1
        row["verdict"] = ens["verdict"] if ens else rec["status"]
        for st in ROW_STATUSES:
            share = ens["statuses"].get(str(st)) if ens else None
            row[f"p_{st}"] = (share or {"p": 0.0})["p"] if ens else math.nan
            lo, hi = share["ci"] if share else ([0.0, proportion(0, ens["runs"])["ci"][1]]
                                                if ens else [math.nan, math.nan])
            row[f"p_{st}_lo"], row[f"p_{st}_hi"] = lo, hi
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
    """(floor, smallest tractor deviation, smallest trailer deviation) over the cases that
    rolled (:data:`SLIP_FREE_STATUSES`); the floor is infinite (nothing slip-free) when none
    did or the plateau is not reached (floor above ONSET_SLIP_FACTOR x the documented
    floor)."""
    ok = [r for r in group if r["status"] in SLIP_FREE_STATUSES]
    if not ok:
        return math.inf, math.inf, math.inf
    floor = min(r["max_lateral_slip_mps"] for r in ok)
    if floor > ONSET_SLIP_FACTOR * max(r["floor_predicted_mps"] for r in ok):
        floor = math.inf
    return (floor, min(r["tractor_deviation_max_m"] for r in ok),
            min(r["trailer_deviation_max_m"] for r in ok))


def _slip_free(row: Mapping[str, Any], floor: float, tractor: float, trailer: float) -> bool:
    """Judged on what was run: a run that rolled, or that t_end cut short while it rolled
    (``incomplete``), with the slip and the deviations within their bounds."""
    return (row["status"] in SLIP_FREE_STATUSES and math.isfinite(floor)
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
    predicted; for a train ``predicted_axles``, the estimate of each axle (:func:`_axles`).
    """
    out = []
    for group in _groups(rows).values():
        lo, hi = _bracket(group)
        measured = math.sqrt(lo * hi) if lo is not None and hi is not None else None
        twin_rolled = all(r.get("twin_status") in SLIP_FREE_STATUSES for r in group)
        first = next((r for r in group if r["mu_required_wheel"]), group[0])
        swept = first["swept"]
        ground = "mu_required_floor" if swept == "friction" else "mu_required_patches"
        predicted = math.nan if first[ground] is None else first[ground]
        out.append({
            **{k: first[k] for k in ("scenario", "speed_scale", "mu", "link", "t_end",
                                     "actuator", "swept")},
            "floor_friction": first["friction"], "patch_friction": first["patch_friction"],
            "measured": measured, "bracket": [lo, hi], "predicted": predicted,
            "resolution": None if measured is None else hi / lo - 1.0,
            # the slip-free twin with the same drives does not roll either (lost, stalled: not
            # cut short by t_end): the motors set the limit
            "limit": "friction" if twin_rolled else "motors",
            # where the demand on the swept ground is reached (untouched ground: the run's)
            **{f"predicted_{name}": _either(first.get(f"{ground}_{name}"),
                                            first[f"mu_required_{name}"])
               for name in ("lateral", "wheel", "t_s")},
            "newton_euler_residual": first["newton_euler_residual"],
            "ratio": None if measured is None or not predicted > 0 else measured / predicted,
            "peak_speed_mps": first["peak_speed_mps"], "floor_mps": first["floor_mps"],
            "floor_predicted_mps": first["floor_predicted_mps"],
            "frictions": [swept_value(r) for r in group],
            **_axles(first),
        })
    return out


def _axles(row: Mapping[str, Any]) -> dict[str, Any]:
    """A train's Coulomb estimate per axle, ``{"predicted_axles": {body: mu}}``
    (:func:`ttwr_mj.core.coulomb.chain_estimate`: ``mu_required_tractor``,
    ``mu_required_trailer``, ``mu_required_trailer_1``, ...); empty for one trailer."""
    axles = {k.removeprefix("mu_required_"): v for k, v in row.items()
             if re.fullmatch(r"mu_required_(tractor|trailer(_\d+)?)", k)}
    return {"predicted_axles": axles} if axles else {}


def _bracket(group: Sequence[Mapping[str, Any]]) -> tuple[float | None, float | None]:
    """[largest swept friction that breaks down, smallest one above it] of a group's rows
    (None below or above the swept range)."""
    broken = [swept_value(r) for r in group if not r["slip_free"]]
    lo = max(broken) if broken else None
    above = [swept_value(r) for r in group if lo is None or swept_value(r) > lo]
    return lo, (min(above) if above else None)


def refinement(rows: Sequence[Mapping[str, Any]], resolution: float = ONSET_RESOLUTION,
               most: int = REFINE_POINTS) -> list[tuple[Mapping[str, Any], list[float]]]:
    """The frictions of one pass that narrow each group's onset bracket [lo, hi] towards
    ``resolution`` (hi / lo - 1): n values log-spaced strictly inside it, n the fewest with
    (hi / lo)^(1 / (n + 1)) <= 1 + resolution but at most ``most`` (a wide bracket takes
    more passes: each narrows it to its (n + 1)-th root); as (a row of the group,
    frictions), for the groups whose slip-free twin rolls (a friction limit) and whose
    bracket is wider."""
    out = []
    for group in _groups(rows).values():
        lo, hi = _bracket(group)
        if lo is None or hi is None or hi / lo - 1.0 <= resolution * (1 + 1e-9):
            continue
        if not all(r.get("twin_status") in SLIP_FREE_STATUSES for r in group):
            continue
        n = min(math.ceil(math.log(hi / lo) / math.log1p(resolution)) - 1, most)
        values = [float(f"{v:.6g}") for v in
                  (lo * (hi / lo) ** (k / (n + 1)) for k in range(1, n + 1))]
        out.append((group[0], values))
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
    runs = ensembles(records)
    return csv_text(CSV_COLUMNS, rows), {
        "criterion": criterion_text(), "slip_factor": ONSET_SLIP_FACTOR,
        "deviation_tolerance_m": DEVIATION_TOLERANCE, "onset_resolution": ONSET_RESOLUTION,
        "versions": versions, "onsets": onsets(rows), "statuses": status_table(rows),
        "ensembles": {"cases": len(runs), "decided_above": DECIDED,
                      "members": max((e["runs"] for e in runs.values()), default=1)},
        "convergence": CONVERGED}


def status_table(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """How the grid's cases ended, per speed scale: ``{"speed_scale", "cases", "slip_free",
    "ensembles", "mixed", STATUS: count, ...}``. A case counts under its verdict: its one
    run's status, or for a case with an ensemble the status whose probability's interval
    lies above :data:`DECIDED` (``mixed`` when none does); every status of
    :class:`~ttwr_mj.core.trajectory.Status` is listed, 0 when none."""
    out = []
    grid = [r for r in rows if r.get("stage", "grid") == "grid"]
    for scale in sorted({r["speed_scale"] for r in grid}):
        part = [r for r in grid if r["speed_scale"] == scale]
        out.append({"speed_scale": scale, "cases": len(part),
                    "slip_free": sum(bool(r["slip_free"]) for r in part),
                    "ensembles": sum(r["ensemble_runs"] > 1 for r in part),
                    "mixed": sum(r["verdict"] == "mixed" for r in part),
                    **{str(status): sum(r["verdict"] == status for r in part)
                       for status in Status}})
    return out
