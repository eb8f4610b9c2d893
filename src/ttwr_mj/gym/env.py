"""``ttwr_mj/PathTracking-v0``: the TTWR tracking a scenario's path, as a Gymnasium
environment on either plant (``docs/gym.md``).

One step is one control period of the scenario (2 ms): the action, the two wheel torques
(T_r, T_l) [N m], is held for it, as the closed-loop runner holds a controller's torques
(:func:`ttwr_mj.sim.loop.run_closed_loop`). Driving the environment with the paper's
controller as the policy (on ``info["observation"]``) gives the runner's trajectory on the
same plant (``tests/gym/test_env.py``).

Observation (float64, shape (9 + len(preview) + 3 (N - 1),), N the trailers in all: 1 for
the robot, more for a train), for P and each Q_k's nearest points on the path (extended by
its end tangents), with the path's heading h and the point r there:

====  =========================================================================
 0    lateral error of P [m]: (P - r) . n, n the path's left normal (positive left)
 1    heading error of the tractor [rad]: wrap(theta - h)
 2    lateral error of Q [m], the same for the trailer
 3    heading error of the trailer [rad]: wrap(theta0 - h(Q's nearest point))
 4    v [m/s], speed of P along the tractor heading
 5    omega [rad/s], tractor yaw rate
 6    phi [rad], hitch angle
 7    along-track lag [m]: s~(t) - s_P, the speed target's arc length minus P's nearest
 8    v~(t) [m/s], the speed target
 9..  curvature k [1/m] of the path ``preview`` metres ahead of P's nearest point
====  =========================================================================

A train (N >= 2 trailers: the scenario's :attr:`~ttwr_mj.sim.scenario.Scenario.trailers`, or
the keyword ``trailers``) appends three entries per further trailer k = 1 .. N - 1 after the
preview, at i = 9 + len(preview) + 3 (k - 1) (:func:`observation_names` names them all):

=====  ========================================================================
 i     lateral error of Q_k [m], as entry 2 for trailer 0 (``lateral_q1`` ...)
 i+1   heading error of trailer k [rad]: wrap(theta{k} - h(Q_k's nearest point))
 i+2   phi_k [rad], hitch k's angle (trailer k - 1's yaw minus trailer k's)
=====  ========================================================================

so that entries 0 .. 8 and the preview keep their places whatever N.

The action is the two torques, a ``Box`` [-T_max, T_max]^2: T_max is ``torque_limit`` [N m],
by default the drives' torque limit (2.55 N m), or :data:`IDEAL_TORQUE_LIMIT` for ideal
actuators. An action outside the box is clipped into it; one that is not two finite numbers
is refused (:class:`~ttwr_mj.core.errors.ParameterError` naming it).

Reward per step, an integral over the control period dt (so that returns do not depend on
the control period), with the path tolerance sigma = 0.1 m of the regimes
(:data:`~ttwr_mj.core.regime.CRITERIA`):

    r = -dt [ (e_P^2 + w_trailer sum_k e_Qk^2 + w_along lag^2) / sigma^2
              + w_torque (T_r^2 + T_l^2) / (2 T_max^2) ]

(the sum over every trailer k = 0 .. N - 1: e_Q0 = e_Q of the one-trailer robot).

``info["reward_terms"]`` holds its four terms (``lateral_p``, ``lateral_q``, ``along``,
``torque``, each with its sign and dt: they sum to the reward).

An episode terminates when the plant fails (MuJoCo warning, tipping, flight, singularity) or
the path is lost (|e_P| > sigma), and is truncated at the goal (``ttwr_mj.sim.loop.at_goal``:
P's odometry past the path's length and P within sigma of the path's end) or at the
scenario's duration. ``info`` holds the contract's
:class:`~ttwr_mj.core.contract.Observation` (``"observation"``), the status (``"status"``:
the plant's failure, ``"lost"``, or ``""`` while the episode runs) and its ``"message"``,
the progress along the path (``"progress"``, :meth:`PathTrackingEnv.progress`), the reward
terms and why the episode ended (``"ended"``).

``reset(seed=...)`` seeds the start: with ``start_noise = (d_lateral, d_heading)`` the robot
starts displaced sideways and turned by uniform draws from [-d, d] (default no noise: every
reset is the scenario's start).

``render_mode="rgb_array"``: :meth:`~PathTrackingEnv.render` returns the current state as
``ttwr-mj render`` draws it (:class:`ttwr_mj.output.video.RunView`: the MuJoCo scene
offscreen, the path, the traces of P and each Q_k, the slip-free ghost, the contacts coloured by
slip where the engine has contacts, the text), ``width`` x ``height`` px. The environment
keeps the plant's sample of every step (:meth:`~ttwr_mj.plants.base.Plant.sample`, which
changes no state); on MuJoCo the frame is the plant's live state, on any other engine (the
analytic, the tyre plant) the MuJoCo model of the same robot posed from those samples'
columns (:class:`ttwr_mj.output.pose.Poser`: its pose, hitch, gear and wheel spins).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ttwr_mj.core.angles import nearest_branch
from ttwr_mj.core.contract import Observation
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.metrics import Progress
from ttwr_mj.core.regime import CRITERIA
from ttwr_mj.core.topology import hitch_names, pose_names
from ttwr_mj.core.trajectory import Status
from ttwr_mj.output import video
from ttwr_mj.output.pose import Poser
from ttwr_mj.plants.mujoco.plant import MujocoPlant
from ttwr_mj.sim.config import named_scenario
from ttwr_mj.sim.engines import ANALYTIC, MUJOCO, get
from ttwr_mj.sim.loop import at_goal
from ttwr_mj.sim.run import make_plant, run_scenario
from ttwr_mj.sim.scenario import Scenario

#: Default preview distances [m] of the curvature ahead of P's nearest point.
PREVIEW = (0.25, 0.5, 1.0)
#: Names of the observation vector's entries before the curvature preview.
OBSERVATION_NAMES = ("lateral_p", "heading_p", "lateral_q", "heading_q", "v", "omega", "phi",
                     "along_lag", "v_target")
#: Names of the entries of each further trailer k of a train, after the preview (k appended).
TRAILER_NAMES = ("lateral_q", "heading_q", "phi_")
#: The action bound T_max [N m] for ideal actuators (unlimited torque sources): four times
#: the default drives' 2.55 N m, above what the paper's controller asks at speed scale 1
#: (at most 2.08 N m in the rolling cases of results/friction/cases.csv).
IDEAL_TORQUE_LIMIT = 10.0
#: The terms of the reward, as ``info["reward_terms"]`` names them.
REWARD_TERMS = ("lateral_p", "lateral_q", "along", "torque")


class PathTrackingEnv(gym.Env):
    """The path-tracking environment (see the module notes).

    Parameters
    ----------
    engine:
        a registered engine (:func:`ttwr_mj.sim.engines.names`), e.g. ``"analytic"`` (the
        slip-free plant) or ``"mujoco"``.
    scenario:
        A paper scenario's name (``cycloid``, ``polynomial``, ``circle``), a scenario file
        (``*.toml``) or a :class:`~ttwr_mj.sim.scenario.Scenario`.
    preview:
        Distances [m] ahead of P's nearest point where the observation gives the curvature.
    w_trailer, w_along, w_torque:
        Reward weights of the trailer's lateral error, the along-track lag and the torques.
    start_noise:
        Half-widths (lateral [m], heading [rad]) of the seeded random start.
    torque_limit:
        T_max [N m], the bound of the action box; None: the drives' torque limit, or
        :data:`IDEAL_TORQUE_LIMIT` for ideal actuators.
    trailers:
        The trailers in all, N >= 1 (:meth:`~ttwr_mj.sim.scenario.Scenario.with_trailer_count`:
        the scenario's further trailers cut to N - 1, or extended by copies of the robot's
        own trailer); None: the scenario's (one, or its file's ``[[trailers]]``). The
        observation grows with N (module notes).
    render_mode:
        None or ``"rgb_array"`` (:meth:`render`).
    width, height:
        Size [px] of a rendered frame (at most the scene's offscreen buffer).

    Raises
    ------
    ParameterError
        An unknown engine or render mode, a ``preview`` that is not finite distances >= 0, a
        negative or non-finite weight or noise, a ``torque_limit`` not finite and > 0, a
        ``trailers`` that is not an integer >= 1, a train on an engine without trains.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"]}

    def __init__(self, engine: str = "analytic", scenario: str | Scenario = "cycloid", *,
                 preview: tuple[float, ...] = PREVIEW, w_trailer: float = 1.0,
                 w_along: float = 1.0, w_torque: float = 0.01,
                 start_noise: tuple[float, float] = (0.0, 0.0),
                 torque_limit: float | None = None, trailers: int | None = None,
                 render_mode: str | None = None, width: int = 640, height: int = 480) -> None:
        get(engine)
        if render_mode not in (None, *self.metadata["render_modes"]):
            modes = ", ".join(map(repr, self.metadata["render_modes"]))
            raise ParameterError(f"is not one of None, {modes}", owner="PathTrackingEnv",
                                 field="render_mode", value=render_mode,
                                 valid=f"one of None, {modes}")
        self.render_mode = render_mode
        self.scenario = scenario if isinstance(scenario, Scenario) else named_scenario(scenario)
        if trailers is not None:
            self.scenario = self.scenario.with_trailer_count(trailers)
        self._chain = len(self.scenario.topology.trailers)
        self.engine = engine
        self.preview = _distances(preview)
        for name, value in (("w_trailer", w_trailer), ("w_along", w_along),
                            ("w_torque", w_torque), *zip(("start_noise[0]", "start_noise[1]"),
                                                         start_noise, strict=True)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError("must be >= 0", owner="PathTrackingEnv", field=name,
                                     value=value, valid="a finite number >= 0")
        self.weights = (float(w_trailer), float(w_along), float(w_torque))
        self.start_noise = (float(start_noise[0]), float(start_noise[1]))
        self.plant = make_plant(self.scenario, engine)
        self.plant.path = self.scenario.path
        drive = self.scenario.drive
        if torque_limit is None:
            limit = IDEAL_TORQUE_LIMIT if drive is None else drive.torque_limit
        elif isinstance(torque_limit, int | float) and not isinstance(torque_limit, bool) \
                and math.isfinite(torque_limit) and torque_limit > 0.0:
            limit = float(torque_limit)
        else:
            raise ParameterError("is out of range: must be a finite number > 0 [N m]",
                                 owner="PathTrackingEnv", field="torque_limit",
                                 value=torque_limit, valid="a finite number > 0")
        self._torque_scale = limit
        self.action_space = spaces.Box(-limit, limit, shape=(2,), dtype=np.float64)
        size = len(observation_names(len(self.preview), self._chain))
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        self._speed = self.scenario.speed_target
        self._steps = math.ceil(self.scenario.duration / self.plant.control_period - 1e-9)
        self._goal = self.scenario.path.position(self.scenario.path.length)
        self._obs: Observation | None = None
        self._status, self._message, self._terms = "", "", dict.fromkeys(REWARD_TERMS, 0.0)
        # render_mode "rgb_array": the renderer, the MuJoCo plant it draws (this one, or a
        # Poser of one), the slip-free ghost, made at the first render (width and height
        # checked then); the plant's samples since the reset, decoded in blocks as they come
        self.width, self.height = width, height
        self.metadata = {**self.metadata, "render_fps": 1.0 / self.plant.control_period}
        self._view: tuple[Any, Any, Any] | None = None
        self._samples: list[Any] = []
        self._rows: list[np.ndarray] = []

    # ------------------------------------------------------------------ Gymnasium API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict[str, Any]]:
        """Place the robot at the path's start (displaced by the seeded ``start_noise``)."""
        super().reset(seed=seed)
        path = self.scenario.path
        x, y, heading = path.start_pose()
        lateral, turn = (self.np_random.uniform(-d, d) if d > 0.0 else 0.0
                         for d in self.start_noise)
        self.plant.reset(x - lateral * math.sin(heading), y + lateral * math.cos(heading),
                         heading + turn, self.scenario.phi0)
        self._step = 0
        self._obs = self.plant.measure()
        self._progress = Progress(path)
        self._status, self._message, self._terms = "", "", dict.fromkeys(REWARD_TERMS, 0.0)
        self._samples.clear()
        self._rows.clear()
        self._keep_sample()
        vector, _, foot = self._vector(self._obs)
        self._progress.update((self._obs.x, self._obs.y), foot)
        return vector, self._info("")

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the torques ``action`` (clipped into the action space) for one period.

        Raises
        ------
        ParameterError
            ``action`` is not two finite numbers (T_r, T_l) [N m].
        """
        if self._obs is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        right, left = self._torques(action)
        obs = self.plant.advance(right, left)
        self._step += 1
        dt = self.plant.control_period
        w_trailer, w_along, w_torque = self.weights
        torque = -dt * w_torque * (right * right + left * left) / (2.0 * self._torque_scale ** 2)
        if obs is None:  # the plant failed: the last valid observation stays
            vector, _, _ = self._vector(self._obs)
            self._terms = {**dict.fromkeys(REWARD_TERMS, 0.0), "torque": torque}
            failure = self.plant.failure()
            self._status, self._message = ("diverged", "") if failure is None else (
                str(failure[0]), failure[1])
            return vector, torque, True, False, self._info("failed")
        self._obs = obs
        self._keep_sample()
        vector, lag, foot = self._vector(obs)
        self._progress.update((obs.x, obs.y), foot)
        scale = -dt / CRITERIA.path_tolerance ** 2
        lateral_q = [vector[2], *vector[len(OBSERVATION_NAMES) + len(self.preview)::3]]
        self._terms = {"lateral_p": scale * float(vector[0]) ** 2,
                       "lateral_q": scale * w_trailer * sum(float(e) ** 2 for e in lateral_q),
                       "along": scale * w_along * lag ** 2, "torque": torque}
        reward = sum(self._terms.values())
        lost = abs(vector[0]) > CRITERIA.path_tolerance
        if lost:
            self._status = "lost"
            self._message = (f"t = {obs.t:.4f} s: P is {abs(vector[0]):.3g} m off the path "
                             f"(more than {CRITERIA.path_tolerance:g} m)")
        path = self.scenario.path
        goal = bool(at_goal(self._goal, obs.s, obs.x, obs.y, path.length))
        truncated = not lost and (goal or self._step >= self._steps)
        ended = "lost" if lost else ("goal" if goal else "t_end" if truncated else "")
        return vector, float(reward), lost, truncated, self._info(ended)

    def render(self) -> np.ndarray | None:
        """With ``render_mode="rgb_array"``, the current state as an (height, width, 3) uint8
        frame (see the module notes); None without a render mode.

        Raises
        ------
        ttwr_mj.output.video.GLUnavailableError
            No offscreen OpenGL context (``MUJOCO_GL``, ``docs/outputs.md``).
        """
        if self.render_mode is None:
            return None
        if self._obs is None:
            raise gym.error.ResetNeeded("call reset() before render()")
        renderer, drawn, ghost = self._view or self._open_view()
        if self._samples:
            self._rows.append(self.plant.decode(self._samples))
            self._samples.clear()
        table = np.concatenate(self._rows)
        data = {c: table[:, i] for i, c in enumerate(self.plant.columns)}
        status = Status(self._status) if self._status else Status.OK
        if isinstance(drawn, Poser):  # another engine: its run on the MuJoCo model
            recording = drawn.recording(data, status, self._message)
        else:  # only the last (the current) state is drawn
            qpos = np.broadcast_to(drawn.data.qpos, (len(table), drawn.model.nq))
            recording = video.recording_of(drawn, qpos, data, status, self._message)
        view = video.RunView(renderer, recording, self.scenario.path, ghost, "follow",
                             contacts=get(self.engine).capabilities.contacts)
        return view.frame(len(recording) - 1)

    def close(self) -> None:
        if self._view is not None:
            self._view[0].close()
            self._view = None
        super().close()

    def progress(self) -> float:
        """The fraction of the path covered, in [0, 1]: P's progress along it
        (:class:`ttwr_mj.core.metrics.Progress`: the arc length of its nearest path point,
        followed lap by lap, never decreasing), not its odometry."""
        if self._obs is None:
            return 0.0
        return self._progress.s / self.scenario.path.length

    # ------------------------------------------------------------------ internals
    def _vector(self, obs: Observation) -> tuple[np.ndarray, float, float]:
        """The observation vector of ``obs``, the along-track lag [m] and the arc length [m]
        of the path point nearest P."""
        path = self.scenario.path
        poses = [(obs.x, obs.y, obs.theta), *(
            tuple(getattr(obs, c) for c in pose_names(k)) for k in range(self._chain))]
        points = np.array([pose[:2] for pose in poses])
        _, s_near = path.nearest(points)
        foot = path.position(s_near)
        heading = np.asarray(path.heading(s_near))
        offset = points - foot
        lateral = -np.sin(heading) * offset[:, 0] + np.cos(heading) * offset[:, 1]
        head_err = nearest_branch(np.array([pose[2] for pose in poses]) - heading)
        v_target, _, s_target = self._speed(obs.t)
        lag = s_target - float(s_near[0])
        ahead = np.minimum(s_near[0] + np.array(self.preview), path.length)
        curvature = np.atleast_1d(path.curvature(ahead))
        train = [(lateral[k + 1], head_err[k + 1], getattr(obs, hitch_names(k)[0]))
                 for k in range(1, self._chain)]
        vector = np.concatenate([[lateral[0], head_err[0], lateral[1], head_err[1], obs.v,
                                  obs.omega, obs.phi, lag, v_target], curvature,
                                 np.ravel(train)])
        return vector.astype(np.float64), lag, float(s_near[0])

    def _info(self, ended: str) -> dict[str, Any]:
        return {"observation": self._obs, "status": self._status, "message": self._message,
                "progress": self.progress(), "reward_terms": dict(self._terms),
                "ended": ended}

    def _torques(self, action: Any) -> tuple[float, float]:
        """(T_r, T_l) of ``action``, clipped into the action space; ParameterError unless it
        is two finite numbers."""
        try:
            torques = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ParameterError(f"PathTrackingEnv.step: action = {action!r} is not two "
                                 "numbers (T_r, T_l) [N m]") from None
        if torques.shape != (2,):
            raise ParameterError(f"PathTrackingEnv.step: action = {action!r} has shape "
                                 f"{torques.shape}: must be (2,), the torques (T_r, T_l) [N m]")
        if not np.isfinite(torques).all():
            raise ParameterError(f"PathTrackingEnv.step: action = {action!r} must be finite "
                                 "torques (T_r, T_l) [N m]")
        right, left = np.clip(torques, self.action_space.low, self.action_space.high).tolist()
        return right, left

    def _keep_sample(self) -> None:
        if self.render_mode is not None:
            self._samples.append(self.plant.sample())

    def _open_view(self) -> tuple[Any, Any, Any]:
        """The renderer, what it draws (this MuJoCo plant, or on another engine a
        :class:`~ttwr_mj.output.pose.Poser` of a MuJoCo plant of the same robot) and the
        ghost (the slip-free run of the scenario)."""
        live = isinstance(self.plant, MujocoPlant)
        plant = self.plant if live else make_plant(self.scenario, MUJOCO.name)
        max_width, max_height = video.offscreen_buffer(plant.model_file)
        for name, value, most in (("width", self.width, max_width),
                                  ("height", self.height, max_height)):
            if isinstance(value, bool) or not isinstance(value, int) \
                    or not 16 <= value <= most:
                raise ParameterError(f"is out of range: must be an integer in [16, {most}] px "
                                     "(the scene's offscreen buffer)", owner="PathTrackingEnv",
                                     field=name, value=value,
                                     valid=f"an integer in [16, {most}]")
        renderer = video.open_renderer(plant.model, self.width, self.height)
        ghost = run_scenario(self.scenario, ANALYTIC.name)
        self._view = (renderer, plant if live else Poser(plant), ghost)
        return self._view


def observation_names(preview: int, trailers: int = 1) -> tuple[str, ...]:
    """The names of the observation's entries, in order, with ``preview`` curvatures
    (``curvature_0`` ...) and ``trailers`` trailers in all: :data:`OBSERVATION_NAMES`, the
    preview, then :data:`TRAILER_NAMES` of each further trailer k (``lateral_q1``,
    ``heading_q1``, ``phi_1``, ...)."""
    return (*OBSERVATION_NAMES, *(f"curvature_{i}" for i in range(preview)),
            *(f"{name}{k}" for k in range(1, trailers) for name in TRAILER_NAMES))


def _distances(preview: Any) -> tuple[float, ...]:
    """``preview`` as a tuple of finite distances >= 0 [m], or ParameterError naming it."""
    try:
        values = tuple(float(d) for d in preview)
    except (TypeError, ValueError):
        raise ParameterError("must be distances [m] ahead of P, e.g. (0.25, 0.5, 1.0)",
                             owner="PathTrackingEnv", field="preview", value=preview,
                             valid="finite numbers >= 0") from None
    bad = [d for d in values if not (math.isfinite(d) and d >= 0.0)]
    if bad:
        raise ParameterError(f"PathTrackingEnv.preview = {preview!r}: {bad[0]!r} is out of "
                             "range: each distance must be a finite number >= 0 [m]")
    return values
