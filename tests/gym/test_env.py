"""Stories of the Gymnasium environment ttwr_mj/PathTracking-v0 (gym/env.py, the optional
extra [gym]): it passes Gymnasium's own checker on both plants, the paper's controller as the
policy reproduces the closed-loop runner's trajectory, seeded resets reproduce a rollout, and
make_vec steps several copies. Skipped where Gymnasium is not installed."""

from __future__ import annotations

import warnings
from dataclasses import replace

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from ttwr_mj.gym import ENV_ID  # noqa: E402
from ttwr_mj.sim.config import preset  # noqa: E402
from ttwr_mj.sim.run import make_controller, run_scenario  # noqa: E402

ENGINES = ("analytic", "mujoco")
#: What check_env recommends and the environment does on purpose: torques in N m bounded by
#: the drives (not [-1, 1]), an observation of unbounded errors and speeds.
EXPECTED_WARNINGS = ("symmetric and normalized space", "observation space minimum value is "
                     "-infinity", "observation space maximum value is infinity")


@pytest.mark.parametrize("engine", ENGINES)
def test_gymnasiums_checker_passes_on_both_plants(engine):
    env = gym.make(ENV_ID, engine=engine, scenario="cycloid")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    unexpected = [str(w.message) for w in caught
                  if not any(e in str(w.message) for e in EXPECTED_WARNINGS)]
    assert not unexpected
    limit = preset("cycloid").motor.torque_limit
    np.testing.assert_array_equal(env.action_space.high, [limit, limit])
    env.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_the_paper_controller_as_the_policy_reproduces_the_runner(engine):
    sc = replace(preset("cycloid"), t_end=0.6)
    env = gym.make(ENV_ID, engine=engine, scenario=sc)
    policy = make_controller(sc)
    policy.reset(sc)
    _, info = env.reset(seed=0)
    seen = [info["observation"]]
    truncated = terminated = False
    while not (truncated or terminated):
        _, _, terminated, truncated, info = env.step(np.array(policy(info["observation"])))
        seen.append(info["observation"])
    assert truncated and not terminated and info["ended"] == "t_end"
    traj = run_scenario(sc, engine)
    times = np.array([o.t for o in seen])
    at = np.searchsorted(times, traj["t"] - 1e-9)
    np.testing.assert_allclose(times[at], traj["t"], rtol=0, atol=1e-12)
    for name in ("x", "y", "theta", "x0", "y0", "v", "omega", "phi"):  # measured: equal
        np.testing.assert_allclose([getattr(seen[i], name) for i in at], traj[name],
                                   rtol=0, atol=1e-9, err_msg=name)


def rollout(env, seed, steps=200):
    observations, rewards = [], []
    obs, _ = env.reset(seed=seed)
    observations.append(obs)
    for _ in range(steps):
        obs, reward, *_ = env.step(np.array([0.3, 0.2]))
        observations.append(obs)
        rewards.append(reward)
    return np.array(observations), np.array(rewards)


@pytest.mark.parametrize("engine", ENGINES)
def test_two_rollouts_with_the_same_seed_are_identical(engine):
    env = gym.make(ENV_ID, engine=engine, scenario="cycloid", start_noise=(0.02, 0.05))
    first, second, other = rollout(env, 7), rollout(env, 7), rollout(env, 8)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    assert not np.array_equal(first[0][0], other[0][0])  # the seed moves the start
    # the observation's lateral error at the start is the drawn offset (within 2 cm)
    assert 0.0 < abs(first[0][0, 0]) <= 0.02


def test_make_vec_steps_several_copies():
    envs = gym.make_vec(ENV_ID, num_envs=2, vectorization_mode="sync", engine="analytic",
                        scenario="cycloid", start_noise=(0.02, 0.0))
    obs, _ = envs.reset(seed=1)
    assert obs.shape == (2, envs.single_observation_space.shape[0])
    assert obs[0, 0] != obs[1, 0]  # each copy has its own seeded start
    obs, reward, terminated, truncated, _ = envs.step(np.zeros((2, 2)))
    assert obs.shape[0] == 2 and reward.shape == (2,)
    assert not terminated.any() and not truncated.any()
    envs.close()


def test_a_lost_path_terminates_the_episode():
    env = gym.make(ENV_ID, engine="analytic", scenario="cycloid")
    env.reset(seed=0)
    for _ in range(2000):  # more torque on the right wheel: the robot turns off the path
        obs, reward, terminated, truncated, info = env.step(np.array([2.0, 0.5]))
        if terminated or truncated:
            break
    assert terminated and info["ended"] == "lost" and abs(obs[0]) > 0.1 and reward < 0.0
