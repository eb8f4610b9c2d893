"""Offscreen videos of MuJoCo runs: the robot with its target path, the traces of P and Q, a
ghost of the slip-free analytic robot, contacts coloured by slip, and a text overlay. A
train (a tractor and N trailers) is drawn with a trace of each trailer's axle midpoint Q_k in
a colour of its own (:data:`TRAILER_RGBA`), its whole chain in the ghost, the contacts of
every wheel and the angles of every hitch.

This module draws; it runs nothing. A :class:`Recording` (the MuJoCo state ``qpos`` and the
plant's columns at the frame times) has two sources: a MuJoCo run's live state
(:func:`ttwr_mj.studies.videos.record`, which runs the closed loop, or :func:`recording_of`
for a plant stepped by someone else, the Gymnasium environment) and the trajectory of any
engine, on which :class:`ttwr_mj.output.pose.Poser` poses the MuJoCo model of the same robot.
:class:`RunView` replays a recording: ``qpos`` into its own ``MjData``, ``mj_forward``,
``Renderer.update_scene``, the overlays appended to ``scene.geoms`` (``mjv_initGeom`` /
``mjv_connector``), ``render``, and the text drawn onto the pixels with Pillow (the Python
``Renderer`` has no overlay API). :func:`video_frames` tiles several views (a montage over
frictions) and :func:`ttwr_mj.output.encode.write_video` encodes H.264 through mediapy.

Replaying ``qpos`` rather than re-running the loop inside the renderer keeps the run
identical to ``ttwr-mj simulate`` (one ``run_closed_loop``, no second loop) and lets one
recording be drawn at any size, from any camera and in any quality.

A contact *slips* when the speed of the wheel's material point at the contact,
hypot(lat_slip, long_slip), exceeds :func:`slip_threshold`: the slip criterion of the statuses
(:data:`ttwr_mj.core.regime.CRITERIA`, 0.01 m/s: ten times the slip floor of a rolling wheel
at v = 1 m/s, omega = 1 rad/s, ``models/README.md`` step 13). The paper's scenarios roll at
1e-4 to 7e-4 m/s.

Ground patches are geoms of the model (:func:`ttwr_mj.plants.mujoco.mjcf.add_patches`),
tinted by their friction (:func:`~ttwr_mj.plants.mujoco.mjcf.patch_rgba`: pale ice blue at
0.01, dark brown at 1), so they are drawn with the floor; the text names their frictions.
"""

from __future__ import annotations

import copy
import itertools
import math
import os
import textwrap
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from ttwr_mj.core.curves import Curve
from ttwr_mj.core.params import RobotParams
from ttwr_mj.core.regime import CRITERIA
from ttwr_mj.core.topology import TRACTOR_POSE, Topology, hitch_names, pose_names
from ttwr_mj.core.trajectory import Status, Trajectory
from ttwr_mj.output import gl
from ttwr_mj.plants.mujoco import names
from ttwr_mj.plants.mujoco.index import ModelIndex
from ttwr_mj.plants.mujoco.plant import MujocoPlant

#: ``--camera`` choices: ``follow`` tracks the robot (:func:`follow_camera`), ``overview`` is
#: the fixed MJCF camera of the scene.
CAMERAS = ("follow", "overview")
FOLLOW_DISTANCE = (1.2, 1.5)  # follow camera distance [m] = 1.2 + 1.5 x link length a
GHOST_SCALE = 1.15  # the ghost's boxes are this much larger than the chassis, to show as a shell
#: ``fast``: no shadows, reflections, skybox or multisampling (30 frames/s at 640x480 on two
#: CPU cores with llvmpipe); ``full``: all four, multisampling as the model sets it and a
#: shadow map of :data:`SHADOW_MAP` px. Each feature's cost per frame is measured by
#: ``ttwr-mj bench --only render`` (``render_ms_per_frame_640x480_<feature>``).
QUALITIES = ("fast", "full")
#: The rendering features of ``full`` that ``fast`` leaves out: the scene flags and the
#: offscreen multisampling.
FEATURES = ("shadow", "reflection", "skybox", "multisample")
#: [px] The side of the shadow map at ``full``: MuJoCo's default 4096 costs about twice the
#: frame time of 1024 on llvmpipe (bench), and a 640x480 frame resolves no finer shadow edge.
SHADOW_MAP = 1024
LINE_TOLERANCE = 0.005  # [m] polylines drawn within this distance of the true curves

_RGBA = {
    "path": (0.95, 0.95, 0.95, 1.0),
    "P": (1.0, 0.55, 0.1, 1.0),
    "Q": (0.3, 0.75, 1.0, 1.0),
    "ghost": (0.85, 1.0, 0.85, 0.35),
    "rolls": (0.1, 0.9, 0.2, 1.0),
    "slips": (1.0, 0.1, 0.1, 1.0),
    "lifted": (0.5, 0.5, 0.5, 1.0),
}
#: The colours of the traces of the trailers' axle midpoints Q_0, Q_1, ... of a train, in
#: turn (a train of more trailers repeats them): Q's blue first, then violet, yellow, pink,
#: teal and white-grey, none of them a colour of the path, of P or of the contacts.
TRAILER_RGBA = (_RGBA["Q"], (0.7, 0.45, 1.0, 1.0), (1.0, 0.9, 0.2, 1.0),
                (1.0, 0.45, 0.75, 1.0), (0.2, 0.85, 0.75, 1.0), (0.75, 0.75, 0.85, 1.0))
_CONTACT_LEGEND = (("rolls", "rolls"), ("slips", "slips"), ("lifted", "no contact"))
_Z_PATH, _Z_TRACE = 0.002, 0.004  # [m] heights of the floor lines above the floor
_EYE = np.eye(3).ravel()
_ZERO = np.zeros(3)


class GLUnavailableError(RuntimeError):
    """No offscreen OpenGL context could be created (see ``MUJOCO_GL``)."""


def offscreen_buffer(scene: str | Path = names.DEFAULT_MODEL) -> tuple[int, int]:
    """(offwidth, offheight) [px] of the scene's offscreen buffer, read without compiling."""
    spec = mujoco.MjSpec.from_file(str(scene))
    return int(spec.visual.global_.offwidth), int(spec.visual.global_.offheight)


def open_renderer(model: mujoco.MjModel, width: int, height: int,
                  quality: str = "fast", features: Sequence[str] | None = None
                  ) -> mujoco.Renderer:
    """An offscreen renderer of ``width`` x ``height`` px in ``quality`` (see
    :data:`QUALITIES`), or with just ``features`` (a subset of :data:`FEATURES`, for the
    bench's cost of each); a failure to create the OpenGL context raises
    :class:`GLUnavailableError`.

    The renderer draws a copy of ``model``: the multisampling of the offscreen buffer
    (``vis.quality.offsamples``, 4 in MuJoCo's default) and the shadow map's size are read
    from the model when the context is made; ``fast`` turns multisampling off.
    """
    if quality not in QUALITIES:
        raise ValueError(f"quality = {quality!r} is not one of {', '.join(QUALITIES)}")
    if features is None:
        features = FEATURES if quality == "full" else ()
    unknown = sorted(set(features) - set(FEATURES))
    if unknown:
        raise ValueError(f"features = {unknown!r} are not among {', '.join(FEATURES)}")
    view_model = copy.copy(model)
    if "multisample" not in features:
        view_model.vis.quality.offsamples = 0
    if "shadow" in features:
        view_model.vis.quality.shadowsize = min(int(model.vis.quality.shadowsize), SHADOW_MAP)
    try:
        renderer = mujoco.Renderer(view_model, height=height, width=width)
    except Exception as exc:  # the GL backends fail in many ways (FatalError, ImportError, ...)
        backend = os.environ.get("MUJOCO_GL", "")
        raise GLUnavailableError(
            f"no offscreen OpenGL context with MUJOCO_GL={backend!r} "
            f"({type(exc).__name__}: {exc}); {gl.advice(backend)}"
        ) from exc
    for feature, flag in (("shadow", "mjRND_SHADOW"), ("reflection", "mjRND_REFLECTION"),
                          ("skybox", "mjRND_SKYBOX")):
        renderer.scene.flags[getattr(mujoco.mjtRndFlag, flag)] = feature in features
    return renderer


def follow_camera(model: mujoco.MjModel, link_length: float) -> mujoco.MjvCamera:
    """MuJoCo's tracking camera on the tractor: it follows the COM of the whole robot (the
    tractor's subtree) from the scene's default azimuth and elevation
    (``<visual><global azimuth elevation>``), at a distance that frames the tractor and the
    trailer ``link_length`` [m] behind it (``FOLLOW_DISTANCE``; a train: the sum of its
    link lengths).

    The MJCF camera ``track`` keeps the offset from the COM that it has in the model's
    reference pose and is framed for a = 0.2 m: at a = 1 m (the circle) the trailer is out
    of its picture.
    """
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = ModelIndex(model).body(names.TRACTOR_BODY)
    camera.distance = FOLLOW_DISTANCE[0] + FOLLOW_DISTANCE[1] * link_length
    camera.azimuth = model.vis.global_.azimuth
    camera.elevation = model.vis.global_.elevation
    return camera


def slip_threshold() -> float:
    """Slip speed [m/s] above which a contact is drawn as slipping: the statuses' slip
    criterion (:data:`ttwr_mj.core.regime.CRITERIA`)."""
    return CRITERIA.slip_speed


def simplify(points: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the vertices of ``points`` (N, 2) kept by Ramer-Douglas-Peucker: the
    polyline through them stays within ``tolerance`` [m] of every point; first and last kept.
    """
    n = len(points)
    keep = np.zeros(n, dtype=bool)
    keep[[0, n - 1]] = True
    spans = [(0, n - 1)]
    while spans:
        i, j = spans.pop()
        if j - i < 2:
            continue
        chord = points[j] - points[i]
        rel = points[i + 1:j] - points[i]
        length = math.hypot(*chord)
        if length > 0.0:
            dist = np.abs(chord[0] * rel[:, 1] - chord[1] * rel[:, 0]) / length
        else:  # a closed loop: distance to the common end point
            dist = np.hypot(rel[:, 0], rel[:, 1])
        m = int(np.argmax(dist))
        if dist[m] > tolerance:
            k = i + 1 + m
            keep[k] = True
            spans += [(i, k), (k, j)]
    return np.flatnonzero(keep)


# ---------------------------------------------------------------------------- recording
@dataclass(frozen=True)
class Recording:
    """The MuJoCo state at the frame times of one closed-loop run: a MuJoCo run's own, or
    the MuJoCo model posed from another engine's run (:class:`ttwr_mj.output.pose.Poser`).

    Attributes
    ----------
    model:
        The compiled model the run used, or the one posed (replay ``qpos`` on it).
    robot:
        Its parameters.
    topology:
        The robot drawn: the tractor and its trailers (a train's, or ``robot.topology``).
    qpos:
        (N, nq) generalised positions at the frame times.
    data:
        The run's plant's columns (``MujocoPlant.columns``: t, x, y, ..., lat_slip_*,
        long_slip_*, load_*; those of the plant of another engine) at the frame times, each
        (N,).
    friction:
        Ground friction coefficient of the run.
    patch_friction:
        The friction of each ground patch of the run (drawn tinted by it).
    status, message:
        How the run ended (:class:`~ttwr_mj.core.trajectory.Status`).
    """

    model: mujoco.MjModel
    robot: RobotParams
    topology: Topology
    qpos: np.ndarray
    data: dict[str, np.ndarray]
    friction: float
    status: Status
    message: str
    patch_friction: tuple[float, ...] = ()

    def __len__(self) -> int:
        return len(self.qpos)


def recording_of(plant: MujocoPlant, qpos: np.ndarray, data: dict[str, np.ndarray],
                 status: Status, message: str) -> Recording:
    """The :class:`Recording` of ``plant``'s run: its states ``qpos`` and columns ``data``
    at the frame times, and how it ended."""
    return Recording(model=plant.model, robot=plant.robot, topology=plant.topology,
                     qpos=qpos, data=data,
                     friction=plant.ground.friction, status=status, message=message,
                     patch_friction=tuple(p.friction for p in plant.patches))


# ---------------------------------------------------------------------------- pictures
def _rgba(key: str) -> np.ndarray:
    return np.array(_RGBA[key], dtype=np.float32)


def _yaw_matrix(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0])


class RunView:
    """Draws the frames of one recording: the robot, the overlays and the text.

    A train's trailers are drawn alike: a trace of each Q_k (:data:`TRAILER_RGBA`, labelled
    Q0, Q1, ... in the legend, which then takes two rows: the lines, then the contacts), the
    ghost of its chain, the contacts of each wheel, a line of text per further hitch.

    Parameters
    ----------
    renderer:
        From :func:`open_renderer` for ``recording.model``.
    recording:
        What to draw.
    path:
        The target path, drawn on the floor.
    ghost:
        The slip-free analytic run of the same scenario: its tractor and trailer are drawn
        as translucent boxes at its poses interpolated to the frame times.
    camera:
        One of :data:`CAMERAS`.
    contacts:
        Whether the run's engine has contacts (its
        :class:`~ttwr_mj.sim.engines.Capabilities`): their spheres, the largest slip, the
        ground's friction and their legend are drawn only then (the recording then holds the
        contact columns).
    label:
        A first line of the text (the engine's title, where views of several engines stand
        side by side); none if empty.
    """

    def __init__(self, renderer: mujoco.Renderer, recording: Recording, path: Curve,
                 ghost: Trajectory, camera: str, *, contacts: bool = True,
                 label: str = "") -> None:
        self.renderer = renderer
        self.recording = recording
        self.contacts = contacts
        self.label = label
        m = recording.model
        robot, topology = recording.robot, recording.topology
        chain = len(topology.trailers)
        self.camera = (follow_camera(m, sum(t.link_length for t in topology.trailers))
                       if camera == "follow" else names.OVERVIEW_CAMERA)
        self._data = mujoco.MjData(m)
        self.threshold = slip_threshold()
        self._patches = [float(f) for f in recording.patch_friction]
        height = renderer.height
        self._line_px = max(1.0, height / 240.0)
        self._font = ImageFont.load_default(size=max(8, round(height / 26)))

        index = ModelIndex(m)
        gid = index.geom
        self._wheel_names = topology.wheels()
        self._wheels = [index.body(names.WHEEL_BODY.format(w)) for w in self._wheel_names]
        boxes = (names.TRACTOR_CHASSIS_GEOM,
                 *(names.trailer_names(k).chassis for k in range(chain)))
        self._boxes = [(GHOST_SCALE * m.geom_size[gid(g)], m.geom_pos[gid(g)].copy())
                       for g in boxes]
        self._link_width = GHOST_SCALE * float(m.geom_size[gid(names.LINK_GEOM)][0])
        self._marker = 0.3 * robot.wheel_radius

        d = recording.data
        _, points = path.sample(ds=LINE_TOLERANCE)
        self._path = self._lift(points[simplify(points, LINE_TOLERANCE)], _Z_PATH)
        self._poses = (TRACTOR_POSE, *(pose_names(k) for k in range(chain)))
        self._hitches = [hitch_names(k) for k in range(chain)]
        traces = [(_RGBA["P"], "P"), *((TRAILER_RGBA[k % len(TRAILER_RGBA)],
                                         f"Q{k}" if chain > 1 else "Q") for k in range(chain))]
        self._traces = []
        for (xs, ys, _), (colour, _) in zip(self._poses, traces, strict=True):
            xy = np.column_stack([d[xs], d[ys]])
            self._traces.append((self._lift(xy, _Z_TRACE), simplify(xy, LINE_TOLERANCE),
                                 np.array(colour, dtype=np.float32)))
        self._ghost = {c: np.interp(d["t"], ghost["t"], ghost[c])
                       for pose in self._poses for c in pose}
        self._slip = np.max([np.hypot(d[f"lat_slip_{w}"], d[f"long_slip_{w}"])
                             for w in self._wheel_names], axis=0) if contacts else None
        lines = [(_RGBA["path"], "target path"), *traces, (_RGBA["ghost"], "slip-free")]
        marks = [(_RGBA[key], label) for key, label in _CONTACT_LEGEND] if contacts else []
        self._legend = [lines, marks] if chain > 1 and marks else [lines + marks]
        self._last: tuple[int, np.ndarray] | None = None

    @staticmethod
    def _lift(xy: np.ndarray, z: float) -> np.ndarray:
        return np.column_stack([xy, np.full(len(xy), z)])

    def __len__(self) -> int:
        return len(self.recording)

    def frame(self, k: int) -> np.ndarray:
        """Frame ``k`` (clamped to the last): an (H, W, 3) uint8 image."""
        k = min(k, len(self) - 1)
        if self._last is not None and self._last[0] == k:
            return self._last[1]
        m, d = self.recording.model, self._data
        d.qpos[:] = self.recording.qpos[k]
        mujoco.mj_forward(m, d)
        self.renderer.update_scene(d, self.camera)
        scene = self.renderer.scene
        self._polyline(scene, self._path, _rgba("path"))
        for points, kept, rgba in self._traces:
            self._polyline(scene, points[[*kept[kept < k], k]], rgba)
        self._draw_ghost(scene, k)
        if self.contacts:
            self._draw_contacts(scene, k)
        image = self._annotate(self.renderer.render(), k)
        self._last = (k, image)
        return image

    def _new_geom(self, scene: mujoco.MjvScene) -> mujoco.MjvGeom:
        if scene.ngeom >= scene.maxgeom:
            raise RuntimeError(f"the scene is full ({scene.maxgeom} geoms)")
        geom = scene.geoms[scene.ngeom]
        scene.ngeom += 1
        return geom

    def _polyline(self, scene: mujoco.MjvScene, points: np.ndarray, rgba: np.ndarray
                  ) -> None:
        line = mujoco.mjtGeom.mjGEOM_LINE
        for a, b in itertools.pairwise(points):
            geom = self._new_geom(scene)
            mujoco.mjv_initGeom(geom, line, _ZERO, _ZERO, _EYE, rgba)
            mujoco.mjv_connector(geom, line, self._line_px, a, b)
            geom.castshadow = False

    def _draw_ghost(self, scene: mujoco.MjvScene, k: int) -> None:
        g, z, rgba = self._ghost, self.recording.robot.wheel_radius, _rgba("ghost")
        ends = []
        for (size, offset), (xs, ys, ths) in zip(self._boxes, self._poses, strict=True):
            x, y, theta = g[xs][k], g[ys][k], g[ths][k]
            c, s = math.cos(theta), math.sin(theta)
            pos = np.array([x + c * offset[0] - s * offset[1],
                            y + s * offset[0] + c * offset[1], z + offset[2]])
            geom = self._new_geom(scene)
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_BOX, size, pos, _yaw_matrix(theta),
                                rgba)
            geom.castshadow = False
            ends.append(np.array([x, y, z]))
        for a, b in itertools.pairwise(ends):  # the links: P to Q_0, Q_0 to Q_1, ...
            geom = self._new_geom(scene)
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, _ZERO, _ZERO, _EYE, rgba)
            mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, self._link_width, a, b)
            geom.castshadow = False

    def _draw_contacts(self, scene: mujoco.MjvScene, k: int) -> None:
        d = self.recording.data
        size = np.full(3, self._marker)
        for w, body in zip(self._wheel_names, self._wheels, strict=True):
            slip = math.hypot(d[f"lat_slip_{w}"][k], d[f"long_slip_{w}"][k])
            key = ("lifted" if d[f"load_{w}"][k] <= 0.0
                   else "slips" if slip > self.threshold else "rolls")
            x, y, _ = self._data.xpos[body]
            geom = self._new_geom(scene)
            mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, size,
                                np.array([x, y, self._marker]), _EYE, _rgba(key))
            geom.castshadow = False

    def _annotate(self, pixels: np.ndarray, k: int) -> np.ndarray:
        rec, d = self.recording, self.recording.data
        ground = f"friction {rec.friction:g}" if self.contacts else "no contacts: slip-free"
        if self._patches and self.contacts:
            ground += "; patches " + ", ".join(f"{f:g}" for f in self._patches)
        lines = [
            *([self.label] if self.label else []),
            ground,
            f"t {d['t'][k]:6.2f} s   v {d['v'][k]:+.2f} m/s",
            *(f"{phi} {math.degrees(d[phi][k]):+6.1f} deg  {beta} "
              f"{math.degrees(d[beta][k]):+6.1f} deg" for phi, beta in self._hitches),
        ]
        if self._slip is not None:
            lines.append(f"max slip {self._slip[k]:.2g} m/s (slips > {self.threshold:.2g})")
        font = self._font
        if k == len(self) - 1 and rec.status != Status.OK:
            chars = max(10, int(pixels.shape[1] / (0.55 * font.size)))
            lines += textwrap.wrap(f"{rec.status}: {rec.message}", chars)
        pad = max(2, font.size // 4)
        step = font.size + pad
        width = max(font.getlength(line) for line in lines)
        pixels[:step * len(lines) + pad, :int(width) + 2 * pad] //= 2  # shade under the text
        pixels[-step * len(self._legend) - pad:] //= 2
        image = Image.fromarray(pixels)
        draw = ImageDraw.Draw(image)
        for i, line in enumerate(lines):
            draw.text((pad, pad + i * step), line, font=font, fill=(255, 255, 255))
        for row, entries in enumerate(self._legend):
            x, y = pad, image.height - step * (len(self._legend) - row)
            for rgba, label in entries:
                colour = tuple(round(255 * c) for c in rgba[:3])
                draw.rectangle((x, y + pad, x + font.size - 2 * pad, y + font.size - pad),
                               fill=colour)
                x += font.size
                draw.text((x, y), label, font=font, fill=(255, 255, 255))
                x += font.getlength(label) + 2 * pad
        return np.asarray(image)


def grid_columns(n: int) -> int:
    """Columns of the montage grid for n panels: ceil(sqrt(n)) (2 x 2 for four)."""
    return math.ceil(math.sqrt(n))


def video_frames(views: Sequence[RunView]) -> Iterator[np.ndarray]:
    """The frames of ``views`` side by side, in a grid of :func:`grid_columns` columns, for
    the longest recording; a view whose run has ended holds its last frame."""
    cols = grid_columns(len(views))
    rows = math.ceil(len(views) / cols)
    for k in range(max(len(v) for v in views)):
        panels = [v.frame(k) for v in views]
        if len(panels) == 1:
            yield panels[0]
            continue
        h, w, _ = panels[0].shape
        out = np.zeros((rows * h, cols * w, 3), dtype=np.uint8)
        for i, panel in enumerate(panels):
            r, c = divmod(i, cols)
            out[r * h:(r + 1) * h, c * w:(c + 1) * w] = panel
        yield out
