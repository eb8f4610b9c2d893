"""Offscreen video (``ttwr-mj bench --only render``): frames rendered and encoded per second,
as ``ttwr-mj render`` makes them."""

from __future__ import annotations

import statistics
import tempfile
from functools import partial
from pathlib import Path

from ttwr_mj.bench.report import cpu_seconds, timed
from ttwr_mj.core.trajectory import Trajectory
from ttwr_mj.output.encode import write_video
from ttwr_mj.output.video import (
    FEATURES,
    Recording,
    RunView,
    open_renderer,
    video_frames,
)
from ttwr_mj.plants.mujoco.plant import MujocoPlant
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import make_plant, run_scenario
from ttwr_mj.sim.scenario import Scenario
from ttwr_mj.studies.videos import record

#: Frames drawn for each set of features (the first of the recording): the cost of a frame
#: hardly varies along the circle, and the seven sets at up to 0.5 s a frame add up.
FEATURE_FRAMES = 30


def measure(quick: bool) -> dict[str, float]:
    """Frames rendered (follow camera, every overlay) and encoded per second at 640x480.

    ``render_fps_640x480`` in the default quality (fast) and ``render_fps_640x480_full``
    (shadows, reflections, skybox, multisampling): N frames at 30 frames/s of the circle
    (N = 30 quick, else 150; median of 3 repeats), the simulation not timed. Next to each,
    ``render_cpu_ms_per_frame_640x480[_full]``: CPU time [ms] per frame of this process (with
    the renderer's llvmpipe threads) and of ffmpeg, a figure that other load on a shared
    machine changes less than the frame rate.
    """
    n, fps = (30, 30.0) if quick else (150, 30.0)
    scenario = preset("circle")
    t_end = (n - 1) / fps
    plant = make_plant(scenario, "mujoco")
    recording = record(plant, scenario, fps, t_end)
    ghost = run_scenario(scenario, "analytic", t_end=t_end)
    repeat = 1 if quick else 3
    out = {}
    for quality, suffix in (("fast", ""), ("full", "_full")):
        with (open_renderer(plant.model, 640, 480, quality) as renderer,
              tempfile.TemporaryDirectory() as tmp):
            view = RunView(renderer, recording, scenario.path, ghost, "follow")
            cpu = cpu_seconds()
            seconds, _ = timed(partial(_encode, view, Path(tmp) / "bench.mp4", fps), repeat)
            cpu = cpu_seconds() - cpu
        out[f"render_fps_640x480{suffix}"] = len(view) / seconds
        out[f"render_cpu_ms_per_frame_640x480{suffix}"] = 1e3 * cpu / (repeat * len(view))
    out |= _features(plant, recording, scenario, ghost, repeat)
    return out


def _features(plant: MujocoPlant, recording: Recording, scenario: Scenario, ghost: Trajectory,
              repeat: int) -> dict[str, float]:
    """Where the time of ``full`` goes: the drawing time [ms] per frame (no encoding) with no
    feature (``render_ms_per_frame_640x480_none``), with each of
    :data:`~ttwr_mj.output.video.FEATURES` alone and with all (``_all``), the sets timed in
    turn within each repeat so that the machine's load falls on all alike (median)."""
    sets = {"none": (), **{f: (f,) for f in FEATURES}, "all": FEATURES}
    renderers = {name: open_renderer(plant.model, 640, 480, features=fs)
                 for name, fs in sets.items()}
    try:
        views = {name: RunView(r, recording, scenario.path, ghost, "follow")
                 for name, r in renderers.items()}
        times: dict[str, list[float]] = {name: [] for name in sets}
        for _ in range(repeat):
            for name, view in views.items():
                seconds, _ = timed(partial(_draw, view), 1)
                times[name].append(1e3 * seconds / min(len(view), FEATURE_FRAMES))
    finally:
        for r in renderers.values():
            r.close()
    return {f"render_ms_per_frame_640x480_{name}": statistics.median(t)
            for name, t in times.items()}


def _draw(view: RunView) -> None:
    for k in range(min(len(view), FEATURE_FRAMES)):
        view.frame(k)


def _encode(view: RunView, path: Path, fps: float) -> None:
    write_video(path, video_frames([view]), fps)
