"""``ttwr_mj/PathTracking-v0``: the TTWR tracking a scenario's path, as a Gymnasium
environment on either plant (``docs/gym.md``).

One step is one control period of the scenario (2 ms): the action, the two wheel torques
(T_r, T_l) [N m], is held for it, as the closed-loop runner holds a controller's torques
(:func:`ttwr_mj.sim.loop.run_closed_loop`). Driving the environment with the paper's
controller as the policy (on ``info["observation"]``) gives the runner's trajectory on the
same plant (``tests/gym/test_env.py``).

Observation (float64, shape (9 + len(preview),)), for P and Q's nearest points on the path
(extended by its end tangents), with the path's heading h and the point r there:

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

Reward per step, an integral over the control period dt (so that returns do not depend on
the control period), with the path tolerance sigma = 0.1 m of the regimes
(:data:`~ttwr_mj.core.regime.CRITERIA`) and the drives' torque limit T_max (1 N m for ideal
actuators):

    r = -dt [ (e_P^2 + w_trailer e_Q^2 + w_along lag^2) / sigma^2
              + w_torque (T_r^2 + T_l^2) / (2 T_max^2) ]

An episode terminates when the plant fails (MuJoCo warning, tipping, flight, singularity) or
the path is lost (|e_P| > sigma), and is truncated at the end of the path (P's odometry s
reaches its length) or at the scenario's duration. ``info`` holds the contract's
:class:`~ttwr_mj.core.contract.Observation` (``"observation"``), the plant's failure
(``"status"``, ``"message"``) and why the episode ended (``"ended"``).

``reset(seed=...)`` seeds the start: with ``start_noise = (d_lateral, d_heading)`` the robot
starts displaced sideways and turned by uniform draws from [-d, d] (default no noise: every
reset is the scenario's start).
"""

from __future__ import annotations

import math
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ttwr_mj.core.angles import TWO_PI
from ttwr_mj.core.contract import Observation
from ttwr_mj.core.errors import ParameterError
from ttwr_mj.core.regime import CRITERIA
from ttwr_mj.sim.config import named_scenario
from ttwr_mj.sim.run import ENGINES, make_plant
from ttwr_mj.sim.scenario import Scenario

#: Default preview distances [m] of the curvature ahead of P's nearest point.
PREVIEW = (0.25, 0.5, 1.0)
#: Names of the observation vector's entries before the curvature preview.
OBSERVATION_NAMES = ("lateral_p", "heading_p", "lateral_q", "heading_q", "v", "omega", "phi",
                     "along_lag", "v_target")


class PathTrackingEnv(gym.Env):
    """The path-tracking environment (see the module notes).

    Parameters
    ----------
    engine:
        ``"analytic"`` (the slip-free plant) or ``"mujoco"``.
    scenario:
        A paper scenario's name (``cycloid``, ``polynomial``, ``circle``), a scenario file
        (``*.toml``) or a :class:`~ttwr_mj.sim.scenario.Scenario`.
    preview:
        Distances [m] ahead of P's nearest point where the observation gives the curvature.
    w_trailer, w_along, w_torque:
        Reward weights of the trailer's lateral error, the along-track lag and the torques.
    start_noise:
        Half-widths (lateral [m], heading [rad]) of the seeded random start.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, engine: str = "analytic", scenario: str | Scenario = "cycloid", *,
                 preview: tuple[float, ...] = PREVIEW, w_trailer: float = 1.0,
                 w_along: float = 1.0, w_torque: float = 0.01,
                 start_noise: tuple[float, float] = (0.0, 0.0)) -> None:
        if engine not in ENGINES:
            raise ParameterError(f"engine = {engine!r} is not one of {', '.join(ENGINES)}")
        self.scenario = scenario if isinstance(scenario, Scenario) else named_scenario(scenario)
        self.engine = engine
        self.preview = tuple(float(d) for d in preview)
        for name, value in (("w_trailer", w_trailer), ("w_along", w_along),
                            ("w_torque", w_torque), *zip(("start_noise[0]", "start_noise[1]"),
                                                         start_noise, strict=True)):
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"PathTrackingEnv.{name} = {value!r} must be >= 0")
        self.weights = (float(w_trailer), float(w_along), float(w_torque))
        self.start_noise = (float(start_noise[0]), float(start_noise[1]))
        self.plant = make_plant(self.scenario, engine)
        self.plant.path = self.scenario.path
        drive = self.scenario.drive
        limit = math.inf if drive is None else drive.torque_limit
        self._torque_scale = 1.0 if drive is None else limit
        self.action_space = spaces.Box(-limit, limit, shape=(2,), dtype=np.float64)
        size = len(OBSERVATION_NAMES) + len(self.preview)
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(size,), dtype=np.float64)
        self._speed = self.scenario.speed_target
        self._steps = math.ceil(self.scenario.duration / self.plant.control_period - 1e-9)
        self._obs: Observation | None = None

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
        vector, _ = self._vector(self._obs)
        return vector, self._info("")

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        """Hold the torques ``action`` (clipped into the action space) for one period."""
        if self._obs is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        low, high = self.action_space.low, self.action_space.high
        right = min(max(float(action[0]), low[0]), high[0])
        left = min(max(float(action[1]), low[1]), high[1])
        obs = self.plant.advance(right, left)
        self._step += 1
        dt = self.plant.control_period
        w_trailer, w_along, w_torque = self.weights
        torque = w_torque * (right * right + left * left) / (2.0 * self._torque_scale ** 2)
        if obs is None:  # the plant failed: the last valid observation stays
            vector, _ = self._vector(self._obs)
            return vector, -dt * torque, True, False, self._info("failed")
        self._obs = obs
        vector, lag = self._vector(obs)
        sigma = CRITERIA.path_tolerance
        reward = -dt * ((vector[0] ** 2 + w_trailer * vector[2] ** 2 + w_along * lag ** 2)
                        / sigma ** 2 + torque)
        lost = abs(vector[0]) > sigma
        truncated = not lost and (obs.s >= self.scenario.path.length
                                  or self._step >= self._steps)
        ended = "lost" if lost else ("end of path" if obs.s >= self.scenario.path.length
                                     else "t_end" if truncated else "")
        return vector, float(reward), lost, truncated, self._info(ended)

    # ------------------------------------------------------------------ internals
    def _vector(self, obs: Observation) -> tuple[np.ndarray, float]:
        """The observation vector of ``obs`` and the along-track lag [m]."""
        path = self.scenario.path
        points = np.array([[obs.x, obs.y], [obs.x0, obs.y0]])
        _, s_near = path.nearest(points)
        foot = path.position(s_near)
        heading = np.asarray(path.heading(s_near))
        offset = points - foot
        lateral = -np.sin(heading) * offset[:, 0] + np.cos(heading) * offset[:, 1]
        head_err = np.remainder(np.array([obs.theta, obs.theta0]) - heading + math.pi,
                                TWO_PI) - math.pi
        v_target, _, s_target = self._speed(obs.t)
        lag = s_target - float(s_near[0])
        ahead = np.minimum(s_near[0] + np.array(self.preview), path.length)
        curvature = np.atleast_1d(path.curvature(ahead))
        vector = np.concatenate([[lateral[0], head_err[0], lateral[1], head_err[1], obs.v,
                                  obs.omega, obs.phi, lag, v_target], curvature])
        return vector.astype(np.float64), lag

    def _info(self, ended: str) -> dict[str, Any]:
        failure = self.plant.failure()
        status, message = ("", "") if failure is None else (str(failure[0]), failure[1])
        return {"observation": self._obs, "status": status, "message": message,
                "ended": ended}
