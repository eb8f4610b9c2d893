"""Videos of runs, a study: run the scenario on each engine at each ground friction and draw
the runs side by side (:func:`render_runs`, ``ttwr-mj render``).

Simulation and picture are separate steps. :func:`record` runs the closed loop once
(:func:`~ttwr_mj.sim.loop.run_closed_loop`, the same controller as ``ttwr-mj simulate``)
through a :class:`FrameRecorder`, a plant proxy that keeps the MuJoCo state ``qpos`` and the
plant's :meth:`~ttwr_mj.plants.mujoco.plant.MujocoPlant.sample` at the frame times
t_k = k / fps (at the control step nearest to each, within half a control period), so the
frame rate does not depend on the physics step. A run of another engine (the slip-free
plant, the tyre plant) poses the MuJoCo model from its trajectory instead
(:func:`ttwr_mj.output.pose.posed_recording`). :mod:`ttwr_mj.output.video` draws the
recordings of both sources alike (:class:`~ttwr_mj.output.video.RunView`) and encodes the
video.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from ttwr_mj.core.contract import Observation
from ttwr_mj.core.curves import Curve
from ttwr_mj.output.encode import write_video
from ttwr_mj.output.pose import posed_recording
from ttwr_mj.output.video import (
    Recording,
    RunView,
    open_renderer,
    recording_of,
    video_frames,
)
from ttwr_mj.plants.mujoco.plant import MujocoPlant
from ttwr_mj.sim.engines import ANALYTIC, MUJOCO, get
from ttwr_mj.sim.run import make_plant, run_scenario
from ttwr_mj.sim.scenario import Scenario

__all__ = ["FrameRecorder", "Run", "record", "render_runs"]


class FrameRecorder:
    """A plant proxy for :func:`~ttwr_mj.sim.loop.run_closed_loop` that snapshots the MuJoCo
    plant at the frame times t_k = k / fps.

    Every attribute and method is the wrapped plant's; :meth:`reset` and :meth:`advance` also
    keep ``(qpos, row)`` at t = 0 and after the first control step with t >= t_k - dt / 2
    (the step nearest to t_k) while the plant is valid.
    """

    def __init__(self, plant: MujocoPlant, fps: float) -> None:
        self.plant = plant
        self.frame_period = 1.0 / fps
        self.qpos: list[np.ndarray] = []
        self.samples: list[np.ndarray] = []

    def __getattr__(self, name: str) -> Any:
        return getattr(self.plant, name)

    @property
    def path(self) -> Curve | None:
        """The wrapped plant's :attr:`~ttwr_mj.plants.base.Plant.path` (the runner sets it)."""
        return self.plant.path

    @path.setter
    def path(self, path: Curve | None) -> None:
        self.plant.path = path

    def reset(self, x: float, y: float, theta: float, phi: float) -> None:
        self.plant.reset(x, y, theta, phi)
        self.qpos.clear()
        self.samples.clear()
        self._snapshot()

    def advance(self, torque_right: float, torque_left: float, record_next: bool = False
                ) -> Observation | None:
        measured = self.plant.advance(torque_right, torque_left, record_next)
        due = len(self.samples) * self.frame_period - 0.5 * self.plant.control_period
        if measured is not None and measured.t >= due:
            self._snapshot()
        return measured

    def _snapshot(self) -> None:
        self.qpos.append(self.plant.data.qpos.copy())
        self.samples.append(self.plant.sample())


def record(plant: MujocoPlant, scenario: Scenario, fps: float, t_end: float) -> Recording:
    """Run the scenario on the MuJoCo ``plant`` until ``t_end`` [s] and keep its state at the
    frame times k / fps (see :class:`FrameRecorder`)."""
    recorder = FrameRecorder(plant, fps)
    traj = run_scenario(scenario, "mujoco", plant=recorder, t_end=t_end)
    table = plant.decode(recorder.samples)
    data = {c: table[:, i].copy() for i, c in enumerate(plant.columns)}
    return recording_of(plant, np.array(recorder.qpos), data, traj.status, traj.message)


@dataclass(frozen=True)
class Run:
    """One panel of a video: the engine that ran it (a registered name) and its recording."""

    engine: str
    recording: Recording


def render_runs(scenario: Scenario, out: str | Path, *, engines: Sequence[str] = ("mujoco",),
                frictions: Sequence[float] | None = None, camera: str = "follow",
                width: int = 640, height: int = 480, fps: float = 30.0, quality: str = "fast",
                t_end: float | None = None) -> tuple[list[Run], np.ndarray]:
    """Run the scenario on each engine at each ground friction and write one video of the
    runs side by side (one run: a plain video) to ``out``.

    The panels go friction by friction (default: the scenario's friction only), engine by
    engine within each. An engine whose plant is the MuJoCo plant is recorded live
    (:func:`record`: its contact state); any other's trajectory poses the MuJoCo model of the
    same robot (:class:`~ttwr_mj.output.pose.Poser`), with the same overlays, the contacts
    only where the engine has them (:class:`~ttwr_mj.sim.engines.Capabilities`). With two
    engines or more each panel names its engine. Every renderer is opened before the first
    simulation, so a missing OpenGL backend
    (:class:`~ttwr_mj.output.video.GLUnavailableError`) fails at once. Each panel has
    ``width`` x ``height`` px and shows the analytic ghost (friction plays no part in it: one
    analytic run for all). The runs stop at ``t_end`` [s] (default: the scenario's duration)
    or at the goal (:func:`ttwr_mj.sim.loop.at_goal`).

    Raises
    ------
    ParameterError
        An engine that is not registered (:func:`ttwr_mj.sim.engines.get`) or that cannot
        run the scenario (:func:`ttwr_mj.sim.engines.check_scenario`).

    Returns
    -------
    The runs, one per panel, and the last frame of the video (for a poster).
    """
    t_end = scenario.duration if t_end is None else min(t_end, scenario.duration)
    frictions = (scenario.ground.friction,) if frictions is None else frictions
    runs = [(engine, replace(scenario, ground=replace(scenario.ground, friction=f)))
            for f in frictions for engine in engines]
    plants = [make_plant(run, engine) for engine, run in runs]
    drawn = [plant if isinstance(plant, MujocoPlant) else make_plant(run, MUJOCO.name)
             for plant, (_, run) in zip(plants, runs, strict=True)]
    renderers: list[mujoco.Renderer] = []
    try:
        for plant in drawn:
            renderers.append(open_renderer(plant.model, width, height, quality))
        done = []
        for plant, model, (engine, run) in zip(plants, drawn, runs, strict=True):
            if plant is model:
                recording = record(plant, run, fps, t_end)
            else:
                traj = run_scenario(run, engine, plant=plant, t_end=t_end)
                recording = posed_recording(model, traj, fps)
            done.append(Run(engine, recording))
        ghost = run_scenario(scenario, ANALYTIC.name, t_end=t_end)
        views = [RunView(r, run.recording, scenario.path, ghost, camera,
                         contacts=get(run.engine).capabilities.contacts,
                         label=get(run.engine).title if len(engines) > 1 else "")
                 for r, run in zip(renderers, done, strict=True)]
        last = write_video(out, video_frames(views), fps)
    finally:
        for renderer in renderers:
            renderer.close()
    return done, last
