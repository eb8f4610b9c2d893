"""Videos of a run: one frame per frame time whatever the physics step, a picture that is
neither blank nor frozen, a montage with one panel per friction, bad options refused before
any work, and a clear error where no OpenGL backend is available."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import mediapy
import mujoco
import numpy as np
import pytest

from ttwr_mj.cli import main
from ttwr_mj.output import encode
from ttwr_mj.output import gl as gl_backends
from ttwr_mj.output import video as render
from ttwr_mj.sim.config import preset
from ttwr_mj.sim.run import make_plant, run_scenario
from ttwr_mj.studies.videos import record

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "scripts" / "render.py"
GL_ENV = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", gl_backends.DEFAULT)}


@pytest.fixture(scope="module")
def gl() -> None:
    """Skip unless a tiny offscreen renderer can be created (in a subprocess: the backend is
    chosen when mujoco is imported)."""
    problem = gl_backends.probe()
    if problem is not None:
        pytest.skip(f"no offscreen OpenGL with MUJOCO_GL={GL_ENV['MUJOCO_GL']!r}: {problem}")


def test_an_offscreen_frame_renders_in_the_test_process(gl: None) -> None:
    """Where a new process can render, so can the tests' own (tests/conftest.py chose the
    backend before mujoco was imported): a skip there would hide a broken test setup."""
    renderer = mujoco.Renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 16, 16)
    try:
        assert renderer.render().shape == (16, 16, 3)
    finally:
        renderer.close()


@pytest.mark.parametrize(("quality", "features", "flags", "samples", "shadow"), [
    ("fast", None, (False, False, False), 0, 4096),
    ("full", None, (True, True, True), 4, render.SHADOW_MAP),
    ("fast", ("reflection",), (False, True, False), 0, 4096),
    ("fast", ("multisample", "skybox"), (False, False, True), 4, 4096),
])
def test_a_renderer_draws_the_features_of_its_quality_or_those_named(
        gl: None, quality: str, features: tuple[str, ...] | None,
        flags: tuple[bool, bool, bool], samples: int, shadow: int) -> None:
    """Each feature the bench times alone is the one switched on, and only it (the scene's
    flags, the offscreen multisampling, the shadow map: 4096 is MuJoCo's default)."""
    model = mujoco.MjModel.from_xml_string("<mujoco/>")
    renderer = render.open_renderer(model, 16, 16, quality, features)
    try:
        got = tuple(bool(renderer.scene.flags[getattr(mujoco.mjtRndFlag, f)])
                    for f in ("mjRND_SHADOW", "mjRND_REFLECTION", "mjRND_SKYBOX"))
        assert got == flags
        view = renderer.model
        assert (view.vis.quality.offsamples, view.vis.quality.shadowsize) == (samples, shadow)
        assert model.vis.quality.offsamples == 4  # the caller's model is left as it was
    finally:
        renderer.close()


def test_an_unknown_feature_is_refused_naming_it() -> None:
    with pytest.raises(ValueError, match=r"'shadows'.*shadow, reflection"):
        render.open_renderer(mujoco.MjModel.from_xml_string("<mujoco/>"), 16, 16,
                            features=("shadows",))


def test_the_tests_choose_the_backend_as_the_command_does() -> None:
    """In a shell without MUJOCO_GL, ``ttwr-mj render`` picks EGL by itself; the tests must
    too, or the in-process video tests skip on a machine that can render."""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    done = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
         f"{__file__}::test_an_offscreen_frame_renders_in_the_test_process"],
        env=env, cwd=ROOT, capture_output=True, text=True, timeout=300)
    if gl_backends.probe() is not None:
        pytest.skip("no offscreen OpenGL here at all")
    assert "1 passed" in done.stdout, done.stdout[-2000:]


def run_script(*args: str, env: dict[str, str] = GL_ENV) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, str(SCRIPT), *args], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=300)


def read_video(path: Path, folder: Path) -> tuple[np.ndarray, str]:
    """Frames (N, H, W, 3) of a video, decoded to PNGs in ``folder`` by ffmpeg, and ffmpeg's
    line about its video stream (mediapy 1.2.7's reader passes -vsync, which ffmpeg 9 no
    longer accepts; -fps_mode, its replacement, came with ffmpeg 5.1, and imageio-ffmpeg 0.5
    ships 4.2)."""
    folder.mkdir()
    exe = imageio_ffmpeg.get_ffmpeg_exe()
    banner = subprocess.run([exe, "-version"], capture_output=True, text=True, check=True)
    major, minor = map(int, re.search(r"version n?(\d+)\.(\d+)", banner.stdout).groups())
    passthrough = "-fps_mode" if (major, minor) >= (5, 1) else "-vsync"
    done = subprocess.run([exe, "-nostdin", "-i", str(path), passthrough, "passthrough",
                           str(folder / "%04d.png")], capture_output=True, text=True, check=True)
    stream = next(line for line in done.stderr.splitlines() if "Video:" in line)
    return np.stack([mediapy.read_image(f) for f in sorted(folder.glob("*.png"))]), stream


def test_frames_are_the_mujoco_state_at_k_over_fps_and_leave_the_run_unchanged() -> None:
    circle = preset("circle")
    recording = record(make_plant(circle, "mujoco"), circle, fps=30.0, t_end=0.5)
    assert len(recording) == 16  # t_k = k / 30 for k = 0..15
    k = np.arange(16)
    np.testing.assert_allclose(recording.data["t"], k / 30.0, atol=0.5 * circle.control_period)
    assert recording.qpos.shape == (16, recording.model.nq)

    plain = run_scenario(circle, "mujoco", t_end=0.5)
    assert plain["t"][-1] == recording.data["t"][-1]
    for column in ("x", "y", "theta", "phi", "v"):
        assert plain[column][-1] == recording.data[column][-1]  # bit for bit


def test_floor_lines_keep_only_the_vertices_a_curve_needs() -> None:
    line = np.column_stack([np.linspace(0.0, 5.0, 100), np.linspace(0.0, 1.0, 100)])
    assert render.simplify(line, 0.005).tolist() == [0, 99]
    angle = np.linspace(0.0, 2.0 * math.pi, 2000)
    circle = np.column_stack([np.cos(angle), np.sin(angle)])
    kept = render.simplify(circle, 0.005)
    assert 20 < len(kept) < 100
    sagitta = 1.0 - np.cos(np.diff(angle[kept]) / 2.0)  # farthest point of each arc
    assert sagitta.max() <= 0.005


@pytest.mark.render
def test_a_short_clip_of_the_circle_has_one_frame_per_tenth_of_a_second(
        gl: None, tmp_path: Path) -> None:
    out = tmp_path / "clip.mp4"
    done = run_script("--scenario", "circle", "--duration", "1.5", "--fps", "10",
                      "--width", "160", "--height", "120", "--out", str(out))
    assert done.returncode == 0, done.stderr
    video, stream = read_video(out, tmp_path / "frames")
    assert video.shape == (16, 120, 160, 3)  # t = 0, 0.1, ..., 1.5 s
    assert " 10 fps" in stream
    assert min(frame.std() for frame in video) > 10.0  # a picture, not a blank frame
    change = np.abs(video[-1].astype(float) - video[0]).mean(axis=-1)
    assert (change > 30).mean() > 0.01  # the robot moved and the traces grew

    poster = mediapy.read_image(tmp_path / "clip.png")
    assert poster.shape == (120, 160, 3)
    assert np.abs(poster.astype(float) - video[-1]).mean() < 10  # the last frame
    meta = json.loads((tmp_path / "clip.json").read_text())
    assert meta["frames"] == 16
    # 1.5 s of a 55 s run: it ended short of the path's end on purpose, still moving
    [run] = meta["runs"]
    assert (run["friction"], run["frames"], run["status"]) == (1.0, 16, "incomplete")
    assert "% of the path covered by t = 1.5 s" in run["message"]


@pytest.mark.slow
@pytest.mark.render
def test_a_montage_puts_each_friction_in_its_own_panel(gl: None, tmp_path: Path) -> None:
    out = tmp_path / "montage.mp4"
    done = run_script("--scenario", "circle", "--duration", "0.5", "--fps", "10",
                      "--width", "160", "--height", "120", "--camera", "overview",
                      "--montage-friction", "1.0,0.05", "--out", str(out))
    assert done.returncode == 0, done.stderr
    video, _ = read_video(out, tmp_path / "frames")
    assert video.shape == (6, 120, 320, 3)  # two 160 x 120 panels side by side
    left, right = video[0, :, :160].astype(float), video[0, :, 160:].astype(float)
    assert np.abs(left - right).mean() > 0.1  # the labels differ: friction 1 and 0.05
    meta = json.loads((tmp_path / "montage.json").read_text())
    assert [run["friction"] for run in meta["runs"]] == [1.0, 0.05]


@pytest.mark.render
def test_two_engines_render_side_by_side_each_in_its_own_panel(
        gl: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """MuJoCo live beside the tyre plant posed from its trajectory: one video, a panel per
    engine, as many frames as a MuJoCo run of the same length (t = 0, 1/30, ..., 0.2 s)."""
    monkeypatch.setenv("MUJOCO_GL", GL_ENV["MUJOCO_GL"])
    out = tmp_path / "engines.mp4"
    assert main(["render", "--scenario", "cycloid", "--engine", "mujoco", "tyre",
                 "--duration", "0.2", "--width", "64", "--height", "48", "--out",
                 str(out)]) == 0
    video, _ = read_video(out, tmp_path / "frames")
    assert video.shape == (7, 48, 128, 3)  # two 64 x 48 panels side by side
    left, right = video[:, :, :64].astype(float), video[:, :, 64:].astype(float)
    assert min(panel.std() for panel in right) > 10.0  # the posed robot: a picture
    assert np.abs(left - right).mean() > 0.1  # the labels differ: MuJoCo and tyre
    assert np.abs(right[-1] - right[0]).mean() > 0.1  # the posed robot moved
    meta = json.loads((tmp_path / "engines.json").read_text())
    assert meta["engines"] == ["mujoco", "tyre"]
    assert [run["frames"] for run in meta["runs"]] == [7, 7]


@pytest.mark.render
def test_a_train_renders_a_trace_per_trailer_live_and_posed(
        gl: None, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """--trailers 3 on MuJoCo (live) beside the slip-free plant (the model of the chain posed
    from its trajectory): as many frames as a MuJoCo run of the same length (t = 0, 1/30,
    ..., 0.2 s), the record names the two further trailers, and each panel's legend has a
    swatch of each trailer's colour (the poster is a PNG: its colours are exact)."""
    monkeypatch.setenv("MUJOCO_GL", GL_ENV["MUJOCO_GL"])
    out = tmp_path / "train.mp4"
    assert main(["render", "--scenario", "cycloid", "--trailers", "3", "--engine", "mujoco",
                 "analytic", "--duration", "0.2", "--width", "320", "--height", "240",
                 "--out", str(out)]) == 0
    video, _ = read_video(out, tmp_path / "frames")
    assert video.shape == (7, 240, 640, 3)  # two 320 x 240 panels side by side
    meta = json.loads((tmp_path / "train.json").read_text())
    assert [run["frames"] for run in meta["runs"]] == [7, 7]
    assert len(meta["scenario"]["trailers"]) == 2  # three in all: the robot's and two more
    poster = mediapy.read_image(tmp_path / "train.png")
    for panel in (poster[:, :320], poster[:, 320:]):
        legend = panel[-2 * 240 // 20:]  # the legend's rows at the bottom
        for rgba in render.TRAILER_RGBA[:3]:
            colour = [round(255 * c) for c in rgba[:3]]
            assert (legend == colour).all(axis=-1).any(), rgba


@pytest.mark.parametrize(("args", "message"), [
    (["--engine", "mujoco", "bogus"], r"argument --engine: invalid choice: 'bogus' \(choose "
                                      r"from '?analytic'?, '?mujoco'?, '?tyre'?\)"),
    (["--width", "4000"], r"argument --width: 4000 is out of range: must be an even integer "
                          r"in \[16, 1920\]"),
    (["--height", "2000"], r"argument --height: 2000 is out of range: .*\[16, 1080\]"),
    (["--width", "161"], r"argument --width: 161 is out of range: must be an even integer"),
    (["--fps", "0"], r"argument --fps: 0\.0 is out of range: must be > 0"),
    (["--fps", "-5"], r"argument --fps: -5\.0 is out of range: must be > 0"),
    (["--fps", "5000"], r"--fps 5000\.0 is out of range: must be <= 1 / control period = "
                        r"\d+ \(one frame per control step\)"),
    (["--camera", "side"], r"argument --camera: invalid choice: 'side' \(choose from "
                           r"'?follow'?, '?overview'?\)"),
    (["--duration", "0"], r"argument --duration: 0\.0 is out of range: must be > 0"),
    (["--montage-friction", "1.0,-0.3"], r"argument --montage-friction: '1\.0,-0\.3': -0\.3 "
                                         r"is out of range: each friction must be >= 1e-05 "
                                         r"\(MuJoCo's smallest\)"),
    (["--montage-friction", "1.0,1e-6"], r"1e-06 is out of range: each friction must be >= "
                                         r"1e-05"),
    (["--montage-friction", "1,0.1", "--friction", "0.5"],
     r"--friction and --montage-friction exclude each other"),
    (["--trailers", "0"], r"argument --trailers: 0 is out of range: must be an integer >= 1"),
    (["--trailers", "two"], r"argument --trailers: 'two' is not an integer"),
    (["--trailers", "2", "--engine", "tyre"], r"the tyre engine runs one trailer \(1 more "
                                              r"given; engines with trains: analytic, mujoco\)"),
])
def test_bad_options_exit_with_status_2_naming_option_value_and_range(
        args: list[str], message: str, capsys: pytest.CaptureFixture,
        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MUJOCO_GL", GL_ENV["MUJOCO_GL"])
    with pytest.raises(SystemExit) as exit_:
        main(["render", "--scenario", "circle", *args])
    assert exit_.value.code == 2
    assert re.search(message, capsys.readouterr().err)


def test_an_unusable_gl_backend_is_named_without_a_traceback(tmp_path: Path) -> None:
    done = run_script("--scenario", "circle", "--out", str(tmp_path / "x.mp4"),
                      env={**os.environ, "MUJOCO_GL": "nonsense"})
    assert done.returncode == 1
    assert "MUJOCO_GL='nonsense'" in done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "x.mp4").exists()


@pytest.mark.parametrize(("backend", "other"), [("egl", "osmesa"), ("osmesa", "egl")])
def test_a_failing_gl_context_becomes_a_clear_error_that_suggests_another_backend(
        monkeypatch: pytest.MonkeyPatch, backend: str, other: str) -> None:
    def no_context(*args: object, **kwargs: object) -> None:
        raise mujoco.FatalError("gladLoadGL error")

    monkeypatch.setattr(mujoco, "Renderer", no_context)
    monkeypatch.setenv("MUJOCO_GL", backend)
    model = make_plant(preset("circle"), "mujoco").model
    with pytest.raises(render.GLUnavailableError) as failed:
        render.open_renderer(model, 160, 120)
    message = str(failed.value)
    assert message.startswith(f"no offscreen OpenGL context with MUJOCO_GL='{backend}' "
                              "(FatalError: gladLoadGL error); set ")
    advice = message.split("); set ", 1)[1]
    assert f"MUJOCO_GL={other}" in advice
    assert backend not in advice  # never the backend that just failed


def test_a_video_ffmpeg_cannot_write_is_an_oserror_naming_it_and_leaves_no_file(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    class FullDisk:  # what mediapy raises when ffmpeg exits on a full disk
        def __init__(self, path: Path, **kwargs: object) -> None:
            path.write_bytes(b"half a video")

        def __enter__(self) -> FullDisk:
            return self

        def __exit__(self, *exc: object) -> None:
            raise RuntimeError("Error writing 'x.mp4': av_interleaved_write_frame(): No space "
                               "left on device\n")

        def add_image(self, image: np.ndarray) -> None:
            pass

    monkeypatch.setattr(mediapy, "VideoWriter", FullDisk)
    frames = [np.zeros((16, 16, 3), dtype=np.uint8)] * 2
    with pytest.raises(OSError) as failed:
        encode.write_video(tmp_path / "clip.mp4", frames, fps=10.0)
    assert failed.value.filename == str(tmp_path / "clip.mp4")
    assert failed.value.strerror == ("ffmpeg could not write the video: Error writing "
                                     "'x.mp4': av_interleaved_write_frame(): No space left on "
                                     "device")
    assert list(tmp_path.iterdir()) == []  # neither the video nor its temporary file
