"""Stale results fail CI: every committed results folder still holds what the code makes.

For each folder of results/ that ``ttwr-mj regenerate`` writes (the steps of
``ttwr_mj.cli.regenerate.STEPS``), a cheap slice is made again here by the same package
functions its command calls, with the settings the committed files record, and compared with
the committed numbers by the package's own comparison of results files,
:func:`ttwr_mj.studies.compare.compare_files`: every number within a relative difference
|a - b| / (max(|a|, |b|) + floor), every text equal, nothing missing. A change of the model,
the controller, a study or a preset that moves a committed number fails here until results/
is regenerated (``ttwr-mj regenerate``, or ``ttwr-mj regenerate --only STEP`` for the step
named in the failure).

The slices (made with the settings the committed files record; 35 to 60 s in all on two
cores shared with other work, two thirds of it the four Monte Carlo cases and the sweeps):

- validate/summary.json: the circle on both plants, every number of its entry;
- paper/fig3.json: the whole of Fig. 3 (the cheapest figure) on the engines of meta.json;
- friction/ and ice-patch/: three cases of one group (cycloid x1; the ice patch's only
  group), run as ``ttwr-mj sweep`` runs a group (its analytic twin and one MuJoCo batch):
  the two frictions that bracket the committed onset and the largest; their rows of
  cases.csv, the group's onset (bracket, estimate, prediction) in onset.json and the
  entries onset.json holds;
- mismatch/<name>/: Monte Carlo case 0 (row A 0) of each of the four folders and the first
  case that finished, drawn again from the seed and spreads its summary.json records: their
  rows of cases.csv;
- controllers/: both controllers on MuJoCo across the cycloid's ice patch: their runs and
  verdict in runs.json;
- trains/gears.json: two trailers on the cycloid at the fixed gears 0 and 1/2, each
  trailer's error and the tractor's;
- videos/circle-follow: the record (.json), the poster (.png, lossless) against the last
  frame drawn again, and frames 0, 150 and 300 of the .mp4 (decoded by ffmpeg) against the
  same frames drawn again, to the codec's error (mean absolute pixel difference). Needs an
  offscreen OpenGL context (``MUJOCO_GL=egl``, as CI sets it); skipped without one.

Tolerances. Made again on the versions and the machine that made them, every slice agrees
bit for bit (measured on every folder). Other machines and releases round differently: the
tolerances are a few times the largest differences measured between the two ends of CI
(MuJoCo 4.2.0 with numpy 1.26 and scipy 1.11, the lowest-versions pass, against numpy 2.4
and scipy 1.17, which made results/), and between two kinds of CPU (an Intel Xeon and an AMD
EPYC, results/versions/cpu-intel-vs-amd.json), written beside each; a change of the model or
the controller moves these numbers by millimetres or percent (1e-3 relative and more). The
runs of the friction sweep past the onset of slip are chaotic: there rounding grows to tens
of percent between releases (74 % in the cycloid x1 group from MuJoCo 4.0.1 to 4.1;
results/versions/README.md), so of those only the verdicts (status, slip-free) are
compared.

Not compared:

- results/bench.json: timings depend on the machine and its load (the benchmarks run on a
  quiet machine); a speed is no number of the model that a code change could leave stale;
- the montage video (videos/circle-follow-montage): the same drawing code as circle-follow,
  with runs past the onset (at its frictions 0.02 and 0.01 the robot slides off the circle:
  lost), where rounding decides the frames;
- results/versions/ and results/mutation/: comparisons between releases and the mutation
  report, written when a version or the mutation set changes, not by ``ttwr-mj regenerate``.

``TTWR_RESULTS=FOLDER`` points the tests at another results folder (a regenerated copy, before
it replaces results/).
"""

from __future__ import annotations

import csv
import io
import json
import os
import subprocess
from collections.abc import Mapping, Sequence
from dataclasses import replace
from pathlib import Path
from typing import Any

import imageio_ffmpeg
import numpy as np
import pytest
from PIL import Image

from ttwr_mj.cli.regenerate import LONG_STEPS, STEPS
from ttwr_mj.jobs.sweep import run_sweep
from ttwr_mj.output import gl, video
from ttwr_mj.output.tables import csv_text
from ttwr_mj.sim.config import PRESETS, preset, scenario_file
from ttwr_mj.sim.engines import names
from ttwr_mj.sim.run import make_plant, run_scenario
from ttwr_mj.studies import controllers, paper, videos
from ttwr_mj.studies.compare import compare_files
from ttwr_mj.studies.convergence import FIXED, PAST, RUNGS, _round, predicted_onsets
from ttwr_mj.studies.friction.cases import FRICTION_SWEEP, friction_configs, group_of
from ttwr_mj.studies.friction.onset import CONFIG_FIELDS, sweep_aggregate
from ttwr_mj.studies.mismatch.cases import plan_monte_carlo, sweep_of
from ttwr_mj.studies.mismatch.stats import case_rows, csv_columns
from ttwr_mj.studies.trains import gears
from ttwr_mj.studies.validation import validate_scenario

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(os.environ.get("TTWR_RESULTS", ROOT / "results"))

#: The absolute floor [unit of each number] of the relative difference: numbers below it
#: compare absolutely, to rtol x floor.
FLOOR = 1e-9
#: Rounding-level residuals, compared absolutely to these tolerances [their unit] instead:
#: ``newton_euler_residual`` [N, N m], what Newton-Euler leaves along a sweep's slip-free
#: twin, at most 3.2e-9 on the committed sweep. Its rounding follows the build and the CPU:
#: 5.3e-15 between the two ends of CI on an AMD EPYC, up to 1.9e-13 in the slip-free cases
#: between an Intel Xeon and an AMD EPYC on the same versions
#: (results/versions/cpu-intel-vs-amd.json), far below the floor's 5e-18.
RESIDUALS = {"newton_euler_residual": 1e-12}
#: Runs that roll (validate, paper, mismatch, the slip-free friction cases): the ends of CI
#: differ by at most 6.7e-10 (validate: trailer_radius_spread_m of the analytic circle).
RTOL = 5e-9
#: Fig. 3's d1 cycloid with the default drives on MuJoCo (mujoco_motor): under model 0.4.0's
#: soft normal the ends of CI differ by 7.3e-9 in one yaw-rate error sample (the run that
#: saturates its drives for seconds); 2e-8 is 2.7 times that.
PAPER_RTOL = 2e-8
#: The controllers across the ice patch, a sharp slip: 1.3e-9 between the ends of CI, 8.4e-8
#: between the two CPUs (both the baseline's tractor_rms_m).
CONTROLLERS_RTOL = 5e-7
#: The ice patch sweep, its cases that slip on the patch and recover included: 4.4e-9
#: between the ends of CI (trailer_deviation_max_m of a slip-free case), 1.4e-6 between the
#: two CPUs (tractor_off_path_max_m of a slip-free case).
ICE_RTOL = 5e-6
#: The video's poster against its last frame drawn again [mean |difference|, 0-255 levels]:
#: 0 on the same versions; 0.0092 with Pillow 10.1 (CI's second pass; 83 pixels of the text
#: and of the lines differ). The friction label alone ("friction 0.5") moves it by 0.076,
#: 1 % more tractor mass by 0.36.
POSTER_TOLERANCE = 0.03
#: The video's frames against the same frames drawn again [mean |difference|]: the H.264
#: codec's own error, 2.5 to 4.0 (CRF 30); a frame 1/30 s later reads 3.3 to 4.8, so this
#: checks that the video shows this run, the poster checks the picture to the pixel.
FRAME_TOLERANCE = 6.0
#: The frames of the video compared with the ones drawn again.
FRAMES = (0, 150, 300)
#: The friction sweep's group made again: (scenario, speed scale).
FRICTION_GROUP = ("cycloid", 1.0)
#: The controllers' runs made again: (path, plant, ground), both controllers.
CONTROLLER_CASE = ("cycloid", "mujoco", "ice")
#: The validation scenario made again.
VALIDATE_SCENARIO = "circle"


# ---------------------------------------------------------------------------- helpers
def step_of(folder: str) -> str:
    """The ``ttwr-mj regenerate`` step that writes ``folder`` (relative to results/)."""
    for name, argv in {**STEPS, **LONG_STEPS}.items():
        out = argv[argv.index("--out") + 1].format(out="")
        if out.strip("/") == folder or Path(out.strip("/")).parent.as_posix() == folder:
            return name
    raise KeyError(folder)


def regenerate_hint(folder: str) -> str:
    return f"regenerate it: ttwr-mj regenerate --only {step_of(folder)}"


def committed_file(name: str) -> Path:
    """``RESULTS/name``; fails naming the step that writes it when it is missing."""
    file = RESULTS / name
    if not file.is_file():
        pytest.fail(f"{file} is missing: {regenerate_hint(Path(name).parent.as_posix())}")
    return file


def read_json(name: str) -> dict[str, Any]:
    return json.loads(committed_file(name).read_text())


def read_rows(name: str) -> list[dict[str, str]]:
    with open(committed_file(name), newline="") as fh:
        return list(csv.DictReader(fh))


def recorded(record: Mapping[str, Any], name: str, *keys: str) -> Any:
    """``record[keys[0]][keys[1]]...`` of the committed file ``name``; fails naming the
    missing key (a file written by an older command, which did not record it)."""
    value: Any = record
    for depth, key in enumerate(keys):
        if not isinstance(value, Mapping) or key not in value:
            place = "/".join(keys[:depth + 1])
            pytest.fail(f"{RESULTS / name} records no {place!r}: it was written by an older "
                        f"command; {regenerate_hint(Path(name).parent.as_posix())}")
        value = value[key]
    return value


def write_rows(file: Path, rows: Sequence[Mapping[str, str]]) -> Path:
    with open(file, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(rows[0]), lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
    return file


def differences(committed: Any, fresh: Any, folder: Path, *, rows: bool = False
                ) -> dict[str, Any]:
    """:func:`compare_files` of the committed and the fresh slice: two JSON-ready objects,
    or (``rows``) two lists of CSV rows (texts, as ``csv.DictReader`` reads them)."""
    folder.mkdir(parents=True, exist_ok=True)
    if rows:
        old = write_rows(folder / "committed.csv", committed)
        new = write_rows(folder / "fresh.csv", fresh)
    else:
        old, new = folder / "committed.json", folder / "fresh.json"
        old.write_text(json.dumps(committed))
        new.write_text(json.dumps(fresh))
    return compare_files(old, new, floor=FLOOR)


def assert_current(report: Mapping[str, Any], what: str, rtol: float = RTOL) -> None:
    """Every number of the report within ``rtol``, no text differing, nothing missing;
    the message names the first place that moved and the step that writes the file
    (``what``: the file relative to the results folder, and what of it)."""
    folder = Path(what.split(" ")[0]).parent.as_posix()
    assert report["max_rel"] <= rtol and not report["texts_differing"] \
        and not report["missing_count"], (
        f"{RESULTS}/{what} is stale: largest relative difference {report['max_rel']:.3g} "
        f"(tolerance {rtol:g}) at {report['where']}; texts differing: {report['texts']}; "
        f"only on one side: {report['missing']}; {regenerate_hint(folder)}")


def residuals_current(committed: Sequence[Mapping[str, Any]],
                      fresh: Sequence[Mapping[str, Any]], what: str) -> None:
    """Each of :data:`RESIDUALS` of the committed records equal to the fresh ones' within its
    absolute tolerance (``what`` as for :func:`assert_current`)."""
    folder = Path(what.split(" ")[0]).parent.as_posix()
    for name, tolerance in RESIDUALS.items():
        for old, new in zip(committed, fresh, strict=True):
            moved = abs(float(old[name]) - float(new[name]))
            assert moved <= tolerance, (
                f"{RESULTS}/{what} is stale: {name} {old[name]} against {new[name]} made "
                f"again (tolerance {tolerance:g}); {regenerate_hint(folder)}")


def without_residuals(record: Mapping[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in record.items() if k not in RESIDUALS}


def member_zero(row: Mapping[str, Any]) -> dict[str, Any]:
    """A sweep row without what its ensemble and its stage add (member 0's own numbers)."""
    return {k: v for k, v in row.items()
            if k not in ("stage", "verdict", "ensemble_runs") and not k.startswith("p_")}


def number(text: str) -> float | str:
    try:
        return float(text)
    except ValueError:
        return text


def sweep_rows(rows: Sequence[Mapping[str, str]], group: Mapping[str, Any]
               ) -> list[dict[str, str]]:
    """The rows of the sweep ``group`` (an onset entry), sorted by the swept friction."""
    keys = ("scenario", "speed_scale", "mu", "link", "t_end", "actuator", "swept")
    mine = [dict(r) for r in rows if all(number(r[k]) == group[k] for k in keys)]
    return sorted(mine, key=lambda r: float(r[group["swept"]]))


# ---------------------------------------------------------------------------- validate
@pytest.fixture(scope="module")
def validate_slice() -> tuple[dict, dict]:
    """(committed, fresh) entry of :data:`VALIDATE_SCENARIO` in validate/summary.json."""
    name = "validate/summary.json"
    committed = recorded(read_json(name), name, VALIDATE_SCENARIO)
    scenario = replace(preset(VALIDATE_SCENARIO),
                       actuator=recorded(committed, name, "scenario", "actuator"))
    entry, _ = validate_scenario(scenario, [e for e in names() if e in committed])
    return committed, json.loads(json.dumps(entry))


def test_the_validation_of_the_circle_is_the_committed_one(validate_slice, tmp_path):
    """Both plants' metrics, their deviation, the slip and the gear residual of the circle;
    the scenario it ran (the preset with the recorded actuator) as summary.json records it.
    The ends of CI: 6.7e-10."""
    committed, fresh = validate_slice
    assert_current(differences(committed, fresh, tmp_path), "validate/summary.json")


# ---------------------------------------------------------------------------- paper
@pytest.fixture(scope="module")
def paper_slice() -> tuple[dict, dict]:
    """(committed, fresh) data of Fig. 3 on the engines meta.json records."""
    engines = recorded(read_json("paper/meta.json"), "paper/meta.json", "engines")
    return read_json("paper/fig3.json"), json.loads(json.dumps(paper.compute("fig3", engines)))


def test_the_data_of_fig3_are_the_committed_ones(paper_slice, tmp_path):
    """Every number of Fig. 3: the target curve drawn, the summaries and thinned series of the
    d1 cycloid with the dynamic and the static target on every column. The ends of CI: 7.3e-9
    (the mujoco_motor column's yaw_error, :data:`PAPER_RTOL`)."""
    committed, fresh = paper_slice
    assert_current(differences(committed, fresh, tmp_path), "paper/fig3.json", PAPER_RTOL)


# ---------------------------------------------------------------------------- friction
def sweep_slice(folder: str, scenario: str | None, speed_scale: float | None, out: Path
                ) -> tuple[dict, list[dict[str, str]], dict]:
    """The committed onset entry of the sweep group (``scenario``, ``speed_scale``) of
    ``folder`` (None: its only group), and three of its cases run again as ``ttwr-mj sweep``
    runs them (:data:`FRICTION_SWEEP`: the group's twin and one MuJoCo batch): the two
    frictions that bracket the committed onset and the largest. Returns (committed onset
    entry, fresh cases.csv rows, fresh onset entry).

    Fails if onset.json lacks the group or holds other entries than the code writes (an
    older command's), or if the group's scenario now differs from the setup
    cases.meta.json records (a preset or a default changed)."""
    name = f"{folder}/onset.json"
    groups = recorded(read_json(name), name, "onsets")
    mine = [g for g in groups if scenario is None
            or (g["scenario"], g["speed_scale"]) == (scenario, speed_scale)]
    if len(mine) != 1:
        pytest.fail(f"{RESULTS / name} holds {len(mine)} groups {scenario} x{speed_scale}, "
                    f"not one: {regenerate_hint(folder)}")
    group = mine[0]
    picked = sorted({v for v in (*group["bracket"], max(group["frictions"])) if v is not None})
    source = group["scenario"] if group["scenario"] in PRESETS \
        else str(scenario_file(group["scenario"]))
    floor = group["swept"] == "friction"
    configs = friction_configs(
        [source], picked if floor else [group["floor_friction"]], [group["speed_scale"]],
        mu=group["mu"], link=group["link"], t_end=group["t_end"], actuator=group["actuator"],
        patch_frictions=None if floor else picked)
    key = "|".join(map(str, group_of(configs[0])))
    meta = f"{folder}/cases.meta.json"
    # the sidecar keeps the setup of the group's last case: its largest friction, as here
    assert_current(differences(recorded(read_json(meta), meta, "settings", "groups", key),
                               configs[-1]["setup"], out / "setup"),
                   f"{meta} (the setup of {key})")
    result = run_sweep(FRICTION_SWEEP, configs, out, workers=1, progress=False)
    table, onset = sweep_aggregate(result.records)
    written = sorted(k for k in read_json(name) if k != "provenance")
    assert written == sorted(onset), (
        f"{RESULTS / name} holds {written}, the code writes {sorted(onset)}: "
        f"{regenerate_hint(folder)}")
    [fresh] = onset["onsets"]
    return group, list(csv.DictReader(io.StringIO(table))), fresh


def compare_sweep(folder: str, slice_: tuple[dict, list[dict[str, str]], dict],
                  tmp_path: Path, *, rtol: float, every_row: bool) -> None:
    """The cases run again against their rows of ``folder``/cases.csv: the configuration,
    status and verdict of each; every number of the slip-free ones (``every_row``: of all);
    and the group's entry of onset.json but its list of frictions and its first one (the
    slice has three of them)."""
    group, fresh_rows, fresh_group = slice_
    swept = group["swept"]
    fresh_rows = sweep_rows(fresh_rows, fresh_group)
    picked = [number(r[swept]) for r in fresh_rows]
    committed_rows = [r for r in sweep_rows(read_rows(f"{folder}/cases.csv"), group)
                      if number(r[swept]) in picked]
    # the slice runs member 0 of each case as a grid case: what the committed row says of
    # its ensemble (past the onset) and of the stage that ran it (the grid, or the onset's
    # refinement) is not made again here
    verdict = [k for k in (*CONFIG_FIELDS, "status", "slip_free") if k != "stage"]
    assert_current(differences([{k: r[k] for k in verdict} for r in committed_rows],
                               [{k: r[k] for k in verdict} for r in fresh_rows],
                               tmp_path / "verdicts", rows=True),
                   f"{folder}/cases.csv (status and slip-free)", rtol)
    compared = [i for i, r in enumerate(committed_rows)
                if every_row or r["slip_free"] == "True"]
    old_rows = [member_zero(committed_rows[i]) for i in compared]
    new_rows = [member_zero(fresh_rows[i]) for i in compared]
    assert_current(differences([without_residuals(r) for r in old_rows],
                               [without_residuals(r) for r in new_rows], tmp_path / "rows",
                               rows=True),
                   f"{folder}/cases.csv (every number)", rtol)
    residuals_current(old_rows, new_rows, f"{folder}/cases.csv (residuals)")
    # of the slice, not of the group: its frictions, and the swept friction of its first case
    # (the residuals are compared below)
    own = {"frictions", "floor_friction" if swept == "friction" else "patch_friction",
           *RESIDUALS}
    assert_current(differences({k: v for k, v in group.items() if k not in own},
                               {k: v for k, v in fresh_group.items() if k not in own},
                               tmp_path / "onset"), f"{folder}/onset.json", rtol)
    residuals_current([group], [fresh_group], f"{folder}/onset.json (residuals)")


def test_the_friction_sweep_of_the_cycloid_at_the_papers_speed_is_the_committed_one(
        tmp_path):
    """The cases of the cycloid x1 that bracket its onset (friction 0.4614: slipped, 0.6195:
    slip-free) and the largest (1.5): their statuses and verdicts; every number of the
    slip-free ones (the ends of CI: 1.0e-11, max_long_slip_trailer_right); the measured
    onset, its bracket and the Coulomb prediction (3.3e-13: the floor, the smallest slip of the
    slice's slip-free cases, is the group's to rounding). The runs past the onset are
    compared by their verdicts only: chaotic (MuJoCo 4.0.1 against 4.1: up to 74 % in the
    slipping wheels' slip)."""
    slice_ = sweep_slice("friction", *FRICTION_GROUP, tmp_path / "run")
    compare_sweep("friction", slice_, tmp_path, rtol=RTOL, every_row=False)


def test_the_ice_patch_sweep_is_the_committed_one(tmp_path):
    """The patch frictions of scenarios/ice-patch.toml that bracket the onset (on model
    0.4.1's ramped mats 0.0872: slipped on the patch, 0.0884: slip-free; on 0.4.0's box mats
    0.547 and 0.555, the edge's artefact) and the largest (1): every number of their rows
    (the slip on the patch is no breakdown: the ends of CI differ by 4.4e-9, the two CPUs
    by 1.4e-6, both in a slip-free case) and the onset (4.5e-13)."""
    slice_ = sweep_slice("ice-patch", None, None, tmp_path / "run")
    compare_sweep("ice-patch", slice_, tmp_path, rtol=ICE_RTOL, every_row=True)


# ---------------------------------------------------------------------------- convergence
def test_the_convergence_studys_ladder_and_reference_cases_are_the_committed_ones(tmp_path):
    """The convergence study's frame made again: its rungs (the settings of each) and its
    reference cases, whose frictions follow from every preset's predicted onset (its
    slip-free twin's Coulomb demand, not chaotic: rounding only, far below the 4 digits the
    frictions keep). The runs themselves are the sweeps' (checked above), at other
    frictions."""
    name = "convergence/convergence.json"
    committed = read_json(name)
    predicted = predicted_onsets()
    cases = [f"{scen} x1 friction {_round(k * onset):g}" for scen, onset in predicted.items()
             for k in PAST]
    cases += [f"{scen} x1 friction {f:g}" for scen, f in FIXED]
    cases += ["cycloid x2 friction 1", "ice-patch x1 friction 1"]
    fresh = {"rungs": {k: {"kind": v[0], "settings": v[1]} for k, v in RUNGS.items()},
             "references": sorted(cases)}
    old = {"rungs": recorded(committed, name, "rungs"),
           "references": sorted(recorded(committed, name, "references"))}
    assert_current(differences(old, json.loads(json.dumps(fresh)), tmp_path), name, RTOL)


# ---------------------------------------------------------------------------- mismatch
MISMATCH = [name.removeprefix("mismatch-") for name in STEPS if name.startswith("mismatch-")]


@pytest.mark.parametrize("name", MISMATCH)
def test_the_first_monte_carlo_cases_are_the_committed_ones(name, tmp_path):
    """Case 0 (row A 0) of each Monte Carlo and, where that one did not finish (on MuJoCo it
    leaves the path: friction drawn below the onset), the first case that did, drawn again
    from the seed, case count, spread scale and spreads its summary.json records and run as
    ``ttwr-mj monte-carlo`` runs them (one batch, the controller of the nominal robot): their
    sampled values, statuses, ends and metrics in cases.csv. The ends of CI: at most
    7.8e-12 (max_longitudinal_slip_mps)."""
    folder = f"mismatch/{name}"
    file = f"{folder}/summary.json"
    summary = read_json(file)
    settings = {k: recorded(summary, file, k) for k in (
        "source", "engine", "cases", "seed", "spread_scale", "t_end", "parameters",
        "sensitivity")}
    plan = plan_monte_carlo(settings["source"], settings["engine"], settings["cases"],
                            settings["seed"], spread_scale=settings["spread_scale"],
                            sensitivity=settings["sensitivity"] is not None,
                            t_end=settings["t_end"])
    assert_current(differences(settings["parameters"],
                               {s.name: s.describe() for s in plan.spreads}, tmp_path / "p"),
                   f"{file} (the spreads)")
    design = [r for r in read_rows(f"{folder}/cases.csv") if r["design"] == "A"]
    finished = [r for r in design if r["finished"] == "True"][:1]
    committed = [design[0], *(r for r in finished if r is not design[0])]
    rows = {int(r["row"]) for r in committed}
    configs = [c for c in plan.configs() if c["design"] == "A" and c["row"] in rows]
    result = run_sweep(sweep_of(settings["engine"]), configs, tmp_path, workers=1,
                       progress=False)
    fresh = list(csv.DictReader(io.StringIO(csv_text(csv_columns(plan),
                                                     case_rows(result.records)))))
    assert_current(differences(committed, fresh, tmp_path / "rows", rows=True),
                   f"{folder}/cases.csv")


# ---------------------------------------------------------------------------- controllers
def test_the_controllers_across_the_ice_patch_of_the_cycloid_are_the_committed_ones(
        tmp_path):
    """The paper's controller and the baseline on MuJoCo across the cycloid's ice patch,
    run as ``ttwr-mj controllers`` runs them with the settings of runs.meta.json: cross-track
    errors, torques, slip and the return to the path, and their verdict, as runs.json holds
    them. The ends of CI: 1.3e-9, the two CPUs: 8.4e-8 (the baseline's tractor_rms_m)."""
    meta, name = "controllers/runs.meta.json", "controllers/runs.json"
    paths, t_end, tolerance = (recorded(read_json(meta), meta, "settings", k)
                               for k in ("paths", "t_end", "return_tolerance_m"))
    assert tolerance == controllers.RETURN_TOLERANCE, (
        f"{RESULTS / meta}: return tolerance {tolerance} m, now "
        f"{controllers.RETURN_TOLERANCE} m; {regenerate_hint('controllers')}")
    case = {"path": CONTROLLER_CASE[0], "engine": CONTROLLER_CASE[1],
            "ground": CONTROLLER_CASE[2]}
    assert case["path"] in paths, (
        f"{RESULTS / meta}: no {case['path']} in {paths}; {regenerate_hint('controllers')}")
    rows = []
    for controller in controllers.CONTROLLERS:
        sc = controllers.case_scenario(case["path"], case["ground"], controller, t_end)
        rows.append({**case, "controller": controller,
                     **controllers.run_metrics(sc, run_scenario(sc, case["engine"]))})
    record = read_json(name)

    def here(entries: list[dict]) -> list[dict]:
        return [e for e in entries if all(e[k] == v for k, v in case.items())]

    committed = {"runs": here(recorded(record, name, "runs")),
                 "verdicts": here(recorded(record, name, "verdicts"))}
    fresh = {"runs": rows, "verdicts": controllers.verdicts(rows)}
    assert_current(differences(committed, json.loads(json.dumps(fresh)), tmp_path), name,
                   CONTROLLERS_RTOL)


# ---------------------------------------------------------------------------- trains
def test_the_trains_fixed_gears_on_the_cycloid_are_the_committed_ones(tmp_path):
    """Two trailers on the cycloid at mu = 0 and 1/2 on every hitch, run as ``ttwr-mj
    trains`` runs them (``gears.fixed_offsets``, with the settings gears.json records): each
    trailer's error and the tractor's, as the study's entry holds them. The slip-free chain
    plant and the paper's controller as validate's slice: its tolerance."""
    name = "trains/gears.json"
    record = read_json(name)
    settings = recorded(record, name, "settings")
    assert (settings["actuator"], settings["metric"]) == (gears.ACTUATOR, gears.METRIC), (
        f"{RESULTS / name}: settings {settings}; {regenerate_hint('trains')}")
    [entry] = [e for e in recorded(record, name, "gears")
               if e["scenario"] == "cycloid" and e["trailers"] == 2]
    fresh = gears.fixed_offsets("cycloid", 2)
    committed = {"at": {k: entry["at"][k] for k in gears.FIXED},
                 "tractor_at": {k: entry["tractor_at"][k] for k in gears.FIXED}}
    made = {"at": {k: fresh[k] for k in gears.FIXED},
            "tractor_at": {k: fresh["tractor"][k] for k in gears.FIXED}}
    assert_current(differences(committed, json.loads(json.dumps(made)), tmp_path), name)


# ---------------------------------------------------------------------------- videos
def decoded_frames(file: Path, count: int, height: int, width: int) -> np.ndarray:
    """The first ``count`` frames (count, H, W, 3) of an MP4, decoded by ffmpeg to RGB
    (mediapy 1.2.7's reader passes -vsync, which the ffmpeg 9 of imageio-ffmpeg 0.8 no longer
    accepts)."""
    done = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-loglevel", "error",
                           "-i", str(file), "-frames:v", str(count), "-f", "rawvideo",
                           "-pix_fmt", "rgb24", "-"], capture_output=True, check=True)
    return np.frombuffer(done.stdout, dtype=np.uint8).reshape(-1, height, width, 3)


@pytest.fixture(scope="module")
def video_slice() -> tuple[dict, dict, dict[int, np.ndarray], np.ndarray]:
    """(committed record, fresh record, fresh frames ``FRAMES`` by index, fresh last frame)
    of videos/circle-follow, drawn as ``ttwr-mj render`` draws it
    (:func:`ttwr_mj.studies.videos.render_runs`: one recording, the analytic ghost, a
    :class:`~ttwr_mj.output.video.RunView`) with the options its record holds."""
    name = "videos/circle-follow.json"
    record = read_json(name)
    options = {k: recorded(record, name, k) for k in (
        "camera", "fps", "frame_size", "quality", "duration_s", "runs", "scenario")}
    scenario = replace(preset(options["scenario"]["name"]),
                       actuator=recorded(record, name, "scenario", "actuator"))
    [friction] = [r["friction"] for r in options["runs"]]
    run = replace(scenario, ground=replace(scenario.ground, friction=friction))
    width, height = options["frame_size"]
    t_end = min(options["duration_s"], scenario.duration)
    plant = make_plant(run, "mujoco")
    try:
        renderer = video.open_renderer(plant.model, width, height, options["quality"])
    except video.GLUnavailableError as exc:
        if gl.probe() is None:  # a new process renders: this one must too (tests/conftest.py)
            pytest.fail(f"a new process renders offscreen but the tests' does not: {exc}")
        pytest.skip(str(exc))
    try:
        recording = videos.record(plant, run, options["fps"], t_end)
        ghost = run_scenario(scenario, "analytic", t_end=t_end)
        view = video.RunView(renderer, recording, scenario.path, ghost, options["camera"])
        frames = {k: view.frame(k) for k in FRAMES}
        last = view.frame(len(recording) - 1)
    finally:
        renderer.close()
    fresh = {"frames": len(recording), "frame_size": [last.shape[1], last.shape[0]],
             "slip_threshold_m_per_s": video.slip_threshold(),
             "runs": [{"friction": recording.friction, "frames": len(recording),
                       "status": str(recording.status), "message": recording.message}],
             "scenario": json.loads(json.dumps(scenario.describe()))}
    return {k: record.get(k) for k in fresh}, fresh, frames, last


@pytest.mark.render
def test_the_circle_video_shows_the_committed_run(video_slice, tmp_path):
    """Its record: the frame count and size, the run's status and message, the slip
    threshold and the scenario, as circle-follow.json holds them."""
    committed, fresh, _, _ = video_slice
    assert_current(differences(committed, fresh, tmp_path), "videos/circle-follow.json")


@pytest.mark.render
def test_the_circle_videos_poster_and_frames_are_drawn_as_committed(video_slice):
    """The poster (lossless) against the last frame drawn again, and frames of the MP4
    against the same frames drawn again, to the codec's error (module notes)."""
    _, _, frames, last = video_slice
    height, width, _ = last.shape
    poster = np.asarray(Image.open(committed_file("videos/circle-follow.png")).convert("RGB"))
    assert poster.shape == last.shape, (
        f"{RESULTS}/videos/circle-follow.png is {poster.shape}, the frames {last.shape}; "
        f"{regenerate_hint('videos')}")
    poster_error = float(np.abs(poster.astype(float) - last).mean())
    assert poster_error <= POSTER_TOLERANCE, (
        f"{RESULTS}/videos/circle-follow.png differs from the last frame drawn now by "
        f"{poster_error:.3g} levels on average (tolerance {POSTER_TOLERANCE}); "
        f"{regenerate_hint('videos')}")
    decoded = decoded_frames(committed_file("videos/circle-follow.mp4"), max(FRAMES) + 1,
                             height, width)
    errors = {k: round(float(np.abs(decoded[k].astype(float) - frames[k]).mean()), 3)
              for k in FRAMES}
    assert max(errors.values()) <= FRAME_TOLERANCE, (
        f"{RESULTS}/videos/circle-follow.mp4 differs from its frames drawn now by {errors} "
        f"levels on average (tolerance {FRAME_TOLERANCE}); {regenerate_hint('videos')}")


def test_every_results_file_names_the_commit_it_was_made_from():
    """Every JSON file of results/ (but the per-case files, whose folder's record has it)
    names in its provenance the commit of the code that made it."""
    missing = []
    for file in sorted(RESULTS.rglob("*.json")):
        if "cases" in file.relative_to(RESULTS).parts:
            continue
        record = json.loads(file.read_text())
        source = (record.get("provenance") or {}).get("source") or {}
        if not source.get("commit"):
            missing.append(str(file.relative_to(RESULTS)))
    assert missing == []
