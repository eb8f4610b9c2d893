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

The slices (about 30 s in all on two busy cores):

- validate/summary.json: the circle on both plants, every metric of its entry;
- paper/fig3.json: the whole of Fig. 3 (the cheapest figure) on the engines of meta.json;
- friction/: the group cycloid x1 (its 18 frictions, one MuJoCo batch as in the sweep):
  its rows of cases.csv and its entry of onset.json;
- ice-patch/: the whole sweep (one group of 8 patch frictions);
- mismatch/<name>/: the nominal run and Monte Carlo case 0 (row A 0) of each of the four
  folders, drawn from the seed and spreads its summary.json records: their rows of cases.csv;
- controllers/: the cycloid's six runs (both plants, both grounds, both controllers) and
  verdicts of runs.json;
- videos/circle-follow: the run's record (.json), its poster (.png, lossless) against the
  last frame drawn again, and frames 0, 150 and 300 of the .mp4 (decoded by ffmpeg) against
  the same frames drawn again, to the codec's error (mean absolute pixel difference). Needs
  an offscreen OpenGL context (``MUJOCO_GL=egl``); skipped without one.

Tolerances. Rerun on the same versions and machine every slice agrees bit for bit; between
MuJoCo 4.0.1 (numpy 1.26, scipy 1.11: the lowest-versions CI pass) and 4.1 the slip-free
numbers differ by at most the values written beside each tolerance below, and a real change of
the model or the controller moves them by millimetres or percent (1e-3 relative and more).
Runs past the onset of slip (the friction sweep's cases that are not slip-free) are chaotic:
rounding grows there to tens of percent between releases (results/versions/README.md), so of
those rows only the verdicts (status, slip-free) are compared.

Not compared:

- results/bench.json: timings depend on the machine and its load (the benchmarks run on a
  quiet machine); a speed is no number of the model that a code change could leave stale;
- the montage video (videos/circle-follow-montage): the same drawing code as circle-follow,
  of runs past the onset (its frictions 0.02 and 0.01 slide off the circle), where rounding
  decides the frames;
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

from ttwr_mj.cli.regenerate import STEPS
from ttwr_mj.output import video
from ttwr_mj.output.tables import csv_text
from ttwr_mj.sim.config import PRESETS, preset, scenario_file
from ttwr_mj.sim.run import ENGINES, make_plant, run_scenario
from ttwr_mj.sim.sweep import run_sweep
from ttwr_mj.studies import controllers, paper
from ttwr_mj.studies.compare import compare_files
from ttwr_mj.studies.friction.cases import FRICTION_SWEEP, friction_configs, group_of
from ttwr_mj.studies.friction.onset import CONFIG_FIELDS, sweep_aggregate
from ttwr_mj.studies.mismatch.cases import plan_monte_carlo, sweep_of
from ttwr_mj.studies.mismatch.stats import case_rows, csv_columns
from ttwr_mj.studies.validation import validate_scenario

ROOT = Path(__file__).resolve().parents[1]
RESULTS = Path(os.environ.get("TTWR_RESULTS", ROOT / "results"))

#: The absolute floor [unit of each number] of the relative difference: numbers below it
#: (rounding-level residuals, 1e-10 N) compare absolutely, to rtol x floor.
FLOOR = 1e-9
#: Closed-loop metrics of runs that roll (validate, paper, mismatch, controllers, the
#: slip-free friction cases): 4.0.1 against 4.1 differ by at most MEASURED; a model or
#: controller change moves them by 1e-3 and more.
RTOL = 1e-6
#: The video's poster against its last frame drawn again [mean |difference|, 0-255 levels]:
#: 0 on the same versions; MEASURED with mujoco 4.0.1 and Pillow 10.1 (83 pixels of the text
#: and of the lines differ). Changing the friction label alone moves it by 0.076.
POSTER_TOLERANCE = 0.03
#: The video's frames against the same frames drawn again [mean |difference|]: the H.264
#: codec's own error, 2.5 to 4.0 (CRF 30); a frame 1/30 s later reads 3.3 to 4.8, so this
#: checks that the video shows this run, the poster checks the picture to the pixel.
FRAME_TOLERANCE = 6.0
#: The frames of the video compared with the ones drawn again.
FRAMES = (0, 150, 300)
#: The friction sweep's group made again: (scenario, speed scale).
FRICTION_GROUP = ("cycloid", 1.0)
#: The controllers' path made again.
CONTROLLER_PATH = "cycloid"
#: The validation scenario made again.
VALIDATE_SCENARIO = "circle"


# ---------------------------------------------------------------------------- helpers
def step_of(folder: str) -> str:
    """The ``ttwr-mj regenerate`` step that writes ``folder`` (relative to results/)."""
    for name, argv in STEPS.items():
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
    the message names the first place that moved and the step that writes the file."""
    where = report["where"]
    folder = Path(what.split(" ")[0]).parent.as_posix()
    assert report["max_rel"] <= rtol and not report["texts_differing"] \
        and not report["missing_count"], (
        f"results/{what} is stale: largest relative difference {report['max_rel']:.3g} "
        f"(tolerance {rtol:g}) at {where}; texts differing: {report['texts']}; only on one "
        f"side: {report['missing']}; {regenerate_hint(folder)}")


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
    entry, _ = validate_scenario(scenario, [e for e in ENGINES if e in committed])
    return committed, json.loads(json.dumps(entry))


def test_the_validation_of_the_circle_is_the_committed_one(validate_slice, tmp_path):
    """Both plants' metrics, their deviation, the slip and the gear residual of the circle;
    the scenario it ran (the preset with the recorded actuator) as summary.json records it.
    4.0.1 against 4.1: MEASURED."""
    committed, fresh = validate_slice
    assert_current(differences(committed, fresh, tmp_path), "validate/summary.json")


# ---------------------------------------------------------------------------- paper
@pytest.fixture(scope="module")
def paper_slice() -> tuple[dict, dict]:
    """(committed, fresh) data of Fig. 3 on the engines meta.json records."""
    engines = recorded(read_json("paper/meta.json"), "paper/meta.json", "engines")
    committed, fresh = read_json("paper/fig3.json"), paper.compute("fig3", engines)
    # The target curve drawn ("path": measures.target_xy) is left out: its number of points,
    # ceil(L / (L / 399)) + 1, is 400 or 401 by the last bit of the path length L, which
    # numpy 1.26 and 2.4 round differently (7.391036260090293 and ...294 m).
    return ({k: v for k, v in committed.items() if k != "path"},
            {k: v for k, v in json.loads(json.dumps(fresh)).items() if k != "path"})


def test_the_data_of_fig3_are_the_committed_ones(paper_slice, tmp_path):
    """Every number of Fig. 3: the summaries and thinned series of the d1 cycloid with the
    dynamic and the static target on every column. 4.0.1 against 4.1: MEASURED."""
    committed, fresh = paper_slice
    assert_current(differences(committed, fresh, tmp_path), "paper/fig3.json")


# ---------------------------------------------------------------------------- friction
def sweep_group(folder: str, group: Mapping[str, Any], out: Path
                ) -> tuple[list[dict[str, str]], dict[str, Any]]:
    """Run the sweep ``group`` (an onset entry of ``folder``) again, as ``ttwr-mj sweep``
    does (one call: the group's cases as one MuJoCo batch); (its cases.csv rows, its onset
    entry). Fails if the group's scenario differs from the setup cases.meta.json records."""
    meta = f"{folder}/cases.meta.json"
    setups = recorded(read_json(meta), meta, "settings", "groups")
    name = group["scenario"]
    source = name if name in PRESETS else str(scenario_file(name))
    swept = group["swept"] == "friction"
    configs = friction_configs(
        [source], group["frictions"] if swept else [group["floor_friction"]],
        [group["speed_scale"]], mu=group["mu"], link=group["link"], t_end=group["t_end"],
        actuator=group["actuator"], patch_frictions=None if swept else group["frictions"])
    key = "|".join(map(str, group_of(configs[0])))
    # the sidecar keeps the setup of the group's last case (its largest friction)
    assert_current(differences(recorded(setups, meta, key), configs[-1]["setup"],
                               out / "setup"), f"{meta} (the setup of {key})")
    result = run_sweep(FRICTION_SWEEP, configs, out, workers=1, progress=False)
    table, onset = sweep_aggregate(result.records)
    [fresh_group] = onset["onsets"]
    return list(csv.DictReader(io.StringIO(table))), fresh_group


def find_group(folder: str, scenario: str | None, speed_scale: float | None) -> dict:
    """The onset entry of the group (``scenario``, ``speed_scale``) of ``folder``/onset.json
    (None: its only group)."""
    name = f"{folder}/onset.json"
    groups = recorded(read_json(name), name, "onsets")
    mine = [g for g in groups if scenario is None
            or (g["scenario"], g["speed_scale"]) == (scenario, speed_scale)]
    if len(mine) != 1:
        pytest.fail(f"{RESULTS / name} has {len(mine)} groups {scenario} x{speed_scale}, "
                    f"not one: {regenerate_hint(folder)}")
    return mine[0]


def compare_sweep(folder: str, committed_group: dict, fresh_rows: list[dict[str, str]],
                  fresh_group: dict, tmp_path: Path) -> None:
    committed_rows = sweep_rows(read_rows(f"{folder}/cases.csv"), committed_group)
    fresh_rows = sweep_rows(fresh_rows, fresh_group)
    verdict = [*CONFIG_FIELDS, "status", "slip_free"]
    assert_current(differences([{k: r[k] for k in verdict} for r in committed_rows],
                               [{k: r[k] for k in verdict} for r in fresh_rows],
                               tmp_path / "verdicts", rows=True),
                   f"{folder}/cases.csv (status and slip-free)")
    rolling = [i for i, r in enumerate(committed_rows) if r["slip_free"] == "True"]
    assert_current(differences([committed_rows[i] for i in rolling],
                               [fresh_rows[i] for i in rolling], tmp_path / "rows", rows=True),
                   f"{folder}/cases.csv (the slip-free cases)")
    assert_current(differences(committed_group, fresh_group, tmp_path / "onset"),
                   f"{folder}/onset.json")


@pytest.fixture(scope="module")
def friction_slice(tmp_path_factory) -> tuple[dict, list[dict[str, str]], dict]:
    group = find_group("friction", *FRICTION_GROUP)
    rows, fresh = sweep_group("friction", group, tmp_path_factory.mktemp("friction"))
    return group, rows, fresh


def test_the_friction_sweep_of_the_cycloid_at_the_papers_speed_is_the_committed_one(
        friction_slice, tmp_path):
    """Every friction of the group: the same status and verdict; the slip-free cases to the
    last number (4.0.1 against 4.1: MEASURED); the measured onset, its bracket and the
    Coulomb prediction of onset.json."""
    group, rows, fresh = friction_slice
    compare_sweep("friction", group, rows, fresh, tmp_path)


@pytest.fixture(scope="module")
def ice_patch_slice(tmp_path_factory) -> tuple[dict, list[dict[str, str]], dict]:
    group = find_group("ice-patch", None, None)
    rows, fresh = sweep_group("ice-patch", group, tmp_path_factory.mktemp("ice-patch"))
    return group, rows, fresh


def test_the_ice_patch_sweep_is_the_committed_one(ice_patch_slice, tmp_path):
    """All eight patch frictions of scenarios/ice-patch.toml: statuses, verdicts, the
    slip-free cases and the onset. 4.0.1 against 4.1: MEASURED."""
    group, rows, fresh = ice_patch_slice
    compare_sweep("ice-patch", group, rows, fresh, tmp_path)


# ---------------------------------------------------------------------------- mismatch
MISMATCH = [name.removeprefix("mismatch-") for name in STEPS if name.startswith("mismatch-")]


@pytest.mark.parametrize("name", MISMATCH)
def test_the_first_monte_carlo_cases_are_the_committed_ones(name, tmp_path):
    """The nominal robot and case 0 (row A 0) of each Monte Carlo, drawn again from the
    seed, case count, spread scale and spreads summary.json records: their sampled values,
    statuses and metrics in cases.csv. 4.0.1 against 4.1: MEASURED."""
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
    configs = [c for c in plan.configs() if (c["design"], c["row"]) in (("nominal", 0),
                                                                         ("A", 0))]
    result = run_sweep(sweep_of(settings["engine"]), configs, tmp_path, workers=1,
                       progress=False)
    table = csv_text(csv_columns(plan), case_rows(result.records))
    fresh = list(csv.DictReader(io.StringIO(table)))
    committed = [r for r in read_rows(f"{folder}/cases.csv")
                 if (r["design"], r["row"]) in (("nominal", "0"), ("A", "0"))]
    assert_current(differences(committed, fresh, tmp_path / "rows", rows=True),
                   f"{folder}/cases.csv")


# ---------------------------------------------------------------------------- controllers
@pytest.fixture(scope="module")
def controllers_slice() -> tuple[dict, dict]:
    """(committed, fresh) runs and verdicts of :data:`CONTROLLER_PATH` in runs.json."""
    meta = "controllers/runs.meta.json"
    paths, t_end, tolerance = (recorded(read_json(meta), meta, "settings", k)
                               for k in ("paths", "t_end", "return_tolerance_m"))
    assert CONTROLLER_PATH in paths, f"{RESULTS / meta}: no {CONTROLLER_PATH} in {paths}"
    assert tolerance == controllers.RETURN_TOLERANCE, (
        f"{RESULTS / meta}: return tolerance {tolerance} m, now "
        f"{controllers.RETURN_TOLERANCE} m; {regenerate_hint('controllers')}")
    rows, _ = controllers.compare_controllers([CONTROLLER_PATH], t_end=t_end)
    name = "controllers/runs.json"
    runs, verdicts = (recorded(read_json(name), name, k) for k in ("runs", "verdicts"))
    return ({"runs": [r for r in runs if r["path"] == CONTROLLER_PATH],
             "verdicts": [v for v in verdicts if v["path"] == CONTROLLER_PATH]},
            {"runs": rows, "verdicts": controllers.verdicts(rows)})


def test_the_controllers_on_the_cycloid_are_the_committed_ones(controllers_slice, tmp_path):
    """The paper's controller and the baseline on the cycloid on both plants, the MuJoCo
    floor and the ice patch: cross-track errors, torques, slip and recovery, and the
    verdicts. 4.0.1 against 4.1: MEASURED."""
    committed, fresh = controllers_slice
    assert_current(differences(committed, fresh, tmp_path), "controllers/runs.json")


# ---------------------------------------------------------------------------- videos
def decoded_frames(file: Path, count: int, height: int, width: int) -> np.ndarray:
    """The first ``count`` frames (count, H, W, 3) of an MP4, decoded by ffmpeg to RGB
    (mediapy's reader passes -vsync, which the ffmpeg of imageio-ffmpeg 0.6 and later no
    longer accepts)."""
    done = subprocess.run([imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-loglevel", "error",
                           "-i", str(file), "-frames:v", str(count), "-f", "rawvideo",
                           "-pix_fmt", "rgb24", "-"], capture_output=True, check=True)
    return np.frombuffer(done.stdout, dtype=np.uint8).reshape(-1, height, width, 3)


@pytest.fixture(scope="module")
def video_slice() -> tuple[dict, dict, dict[int, np.ndarray], np.ndarray]:
    """(committed record, fresh record, fresh frames ``FRAMES`` by index, fresh last frame)
    of videos/circle-follow, drawn as ``ttwr-mj render`` draws it
    (:func:`ttwr_mj.output.video.render_frictions`: one recording, the analytic ghost, a
    :class:`~ttwr_mj.output.video.RunView`) with the options its record holds."""
    name = "videos/circle-follow.json"
    record = read_json(name)
    options = {k: recorded(record, name, k) for k in (
        "camera", "fps", "frame_size", "quality", "duration_s", "runs", "scenario")}
    scenario = replace(preset(options["scenario"]["name"]),
                       actuator=recorded(record, name, "scenario", "actuator"))
    [friction] = [r["friction"] for r in options["runs"]]
    run = replace(scenario, mujoco=replace(scenario.mujoco, friction=friction))
    width, height = options["frame_size"]
    t_end = min(options["duration_s"], scenario.duration)
    plant = make_plant(run, "mujoco")
    try:
        renderer = video.open_renderer(plant.model, width, height, options["quality"])
    except video.GLUnavailableError as exc:
        pytest.skip(str(exc))
    try:
        recording = video.record(plant, run, options["fps"], t_end)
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
    assert poster.shape == last.shape, f"results/videos/circle-follow.png: {poster.shape}"
    poster_error = float(np.abs(poster.astype(float) - last).mean())
    assert poster_error <= POSTER_TOLERANCE, (
        f"results/videos/circle-follow.png differs from the last frame drawn now by "
        f"{poster_error:.3g} levels on average (tolerance {POSTER_TOLERANCE}); "
        f"{regenerate_hint('videos')}")
    decoded = decoded_frames(committed_file("videos/circle-follow.mp4"), max(FRAMES) + 1,
                             height, width)
    errors = {k: round(float(np.abs(decoded[k].astype(float) - frames[k]).mean()), 3)
              for k in FRAMES}
    assert max(errors.values()) <= FRAME_TOLERANCE, (
        f"results/videos/circle-follow.mp4 differs from its frames drawn now by {errors} "
        f"levels on average (tolerance {FRAME_TOLERANCE}); {regenerate_hint('videos')}")
