"""Stories of the Gymnasium environment ttwr_mj/PathTracking-v0 (gym/env.py, the optional
extra [gym]): it passes Gymnasium's own checker on both plants, the paper's controller as the
policy reproduces the closed-loop runner's trajectory, seeded resets reproduce a rollout, and
make_vec steps several copies. Skipped where Gymnasium is not installed."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")

from gymnasium.utils.env_checker import check_env  # noqa: E402

from ttwr_mj.core.errors import ParameterError  # noqa: E402
from ttwr_mj.gym import ENV_ID  # noqa: E402
from ttwr_mj.gym.env import (  # noqa: E402
    IDEAL_TORQUE_LIMIT,
    PathTrackingEnv,
    observation_names,
)
from ttwr_mj.sim.config import preset  # noqa: E402
from ttwr_mj.sim.run import make_controller, run_scenario  # noqa: E402

ENGINES = ("analytic", "mujoco")
#: What check_env recommends and the environment does on purpose: torques in N m bounded by
#: the drives (not [-1, 1]), an observation of unbounded errors and speeds.
EXPECTED_WARNINGS = ("symmetric and normalized space", "observation space minimum value is "
                     "-infinity", "observation space maximum value is infinity")


@pytest.mark.parametrize("engine", ENGINES)
@pytest.mark.parametrize("render_mode", [None, pytest.param("rgb_array", marks=pytest.mark.render)])
def test_gymnasiums_checker_passes_on_both_plants(engine, render_mode):
    env = gym.make(ENV_ID, engine=engine, scenario="cycloid", render_mode=render_mode,
                   width=64, height=48)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    unexpected = [str(w.message) for w in caught
                  if not any(e in str(w.message) for e in EXPECTED_WARNINGS)]
    assert not unexpected
    limit = preset("cycloid").motor.torque_limit
    np.testing.assert_array_equal(env.action_space.high, [limit, limit])
    env.close()


@pytest.mark.render
@pytest.mark.parametrize("engine", ENGINES)
def test_a_seeded_random_policy_rolls_out_and_renders_as_ttwr_mj_render_draws(engine):
    """A frame is the render command's picture of the current state: not blank, and the
    same for the same seed."""
    frames = []
    for _ in range(2):
        env = gym.make(ENV_ID, engine=engine, scenario="circle", render_mode="rgb_array",
                       width=64, height=48)
        env.reset(seed=3)
        env.action_space.seed(3)
        for _ in range(100):
            _, reward, terminated, truncated, info = env.step(env.action_space.sample())
            assert np.isfinite(reward) and not truncated
            assert reward == pytest.approx(sum(info["reward_terms"].values()), rel=1e-12)
            if terminated:
                break
        frames.append(env.render())
        env.close()
    frame = frames[0]
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 10.0  # not blank
    np.testing.assert_array_equal(frames[0], frames[1])
    assert set(info["reward_terms"]) == {"lateral_p", "lateral_q", "along", "torque"}
    assert 0.0 < info["progress"] < 1.0


@pytest.mark.render
@pytest.mark.parametrize("engine", ["analytic", "tyre"])
def test_another_engine_renders_the_mujoco_model_posed_from_its_run(engine):
    """On a plant without a MuJoCo state the frame is the MuJoCo model posed from the
    plant's samples (output/pose.py): a picture, and the robot moved between two frames."""
    scenario = replace(preset("cycloid"), t_end=0.4)  # a short ghost: a test of seconds
    env = gym.make(ENV_ID, engine=engine, scenario=scenario, render_mode="rgb_array",
                   width=64, height=48)
    env.reset()
    first = env.render()
    controller = make_controller(scenario)
    controller.reset(scenario)
    info = {"observation": env.unwrapped.plant.measure()}
    for _ in range(150):  # 0.3 s
        _, _, terminated, truncated, info = env.step(np.array(controller(info["observation"])))
        assert not (terminated or truncated)
    frame = env.render()
    env.close()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 10.0  # not blank
    assert np.abs(frame.astype(float) - first).mean() > 0.1  # it moved, the traces grew


@pytest.mark.parametrize(("kwargs", "action", "match"), [
    ({}, np.array([1.0]), r"action = array\(\[1\.\]\) has shape \(1,\): must be \(2,\)"),
    ({}, [math.nan, 0.0], r"action = \[nan, 0\.0\] must be finite torques"),
    ({}, "fast", r"action = 'fast' is not two numbers"),
])
def test_a_bad_action_is_refused_naming_it(kwargs, action, match):
    env = gym.make(ENV_ID, engine="analytic", scenario="cycloid", **kwargs)
    env.reset(seed=0)
    with pytest.raises(ParameterError, match=match):
        env.step(action)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"preview": (math.nan,)}, r"PathTrackingEnv\.preview = \(nan,\): nan is out of range: "
                               r"each distance must be a finite number >= 0"),
    ({"preview": 1.0}, r"PathTrackingEnv\.preview = 1\.0 must be distances"),
    ({"torque_limit": 0.0}, r"torque_limit = 0\.0 is out of range"),
    ({"render_mode": "human"}, r"render_mode = 'human' is not one of None, 'rgb_array'"),
    ({"trailers": 0}, r"Scenario\('cycloid'\)\.trailers = 0 is out of range: must be an integer "
                      r">= 1 \(the trailers in all, 1: the robot's own\)"),
    ({"trailers": 2.0}, r"Scenario\('cycloid'\)\.trailers = 2\.0 is out of range: must be an "
                        r"integer >= 1"),
])
def test_bad_arguments_are_refused_naming_them(kwargs, match):
    with pytest.raises(ParameterError, match=match):
        PathTrackingEnv(engine="analytic", scenario="cycloid", **kwargs)


def test_a_train_on_an_engine_without_trains_is_refused_naming_it():
    with pytest.raises(ParameterError, match=r"the tyre engine runs one trailer \(1 more "
                                             r"given; engines with trains: analytic, mujoco\)"):
        PathTrackingEnv(engine="tyre", scenario="cycloid", trailers=2)


@pytest.mark.parametrize("engine", ENGINES)
def test_gymnasiums_checker_passes_on_a_train(engine):
    env = gym.make(ENV_ID, engine=engine, scenario="cycloid", trailers=2)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert not [str(w.message) for w in caught
                if not any(e in str(w.message) for e in EXPECTED_WARNINGS)]
    assert env.observation_space.shape == (len(observation_names(3, 2)),) == (15,)
    env.close()


@pytest.mark.parametrize("engine", ENGINES)
def test_a_trains_observation_grows_by_three_entries_per_further_trailer(engine):
    """A train of three: 9 + 3 (preview) + 3 x 2 entries, finite over a rollout; the reward's
    lateral_q term sums every trailer's squared lateral error. At a reset displaced by delta
    sideways and turned by psi, the slip-free train stands straight behind P at yaw h + psi:
    Q_k is (k + 1) a behind P along it, so its nearest point lies on the path's tangent
    extension before the start, with the lateral error delta - (k + 1) a sin(psi), the
    heading error psi and phi_k = 0 (exact on the analytic plant, to rounding; MuJoCo's
    train settles on its wheels at the reset, so there only the layout is checked)."""
    env = PathTrackingEnv(engine=engine, scenario="cycloid", trailers=3,
                          start_noise=(0.02, 0.05))
    assert env.observation_space.shape == (18,)
    names = observation_names(3, 3)
    assert names[9:] == ("curvature_0", "curvature_1", "curvature_2", "lateral_q1",
                         "heading_q1", "phi_1", "lateral_q2", "heading_q2", "phi_2")
    obs, info = env.reset(seed=4)
    assert obs.shape == (18,) and np.isfinite(obs).all()
    if engine == "analytic":
        delta, psi = obs[0], obs[1]
        a = preset("cycloid").robot.link_length
        assert abs(delta) > 1e-3 and abs(psi) > 1e-3  # the seeded start moved it
        for k, i in ((0, 2), (1, 12), (2, 15)):  # lateral_q, lateral_q1, lateral_q2
            assert obs[i] == pytest.approx(delta - (k + 1) * a * math.sin(psi), abs=1e-12)
            assert obs[i + 1] == pytest.approx(psi, abs=1e-12)
        assert obs[14] == obs[17] == 0.0
    sigma, dt = 0.1, preset("cycloid").control_period
    for _ in range(50):
        obs, reward, terminated, truncated, info = env.step(np.array([0.5, 0.5]))
        assert np.isfinite(obs).all() and np.isfinite(reward)
        assert not (terminated or truncated)
    expected = -dt / sigma**2 * (obs[2] ** 2 + obs[12] ** 2 + obs[15] ** 2)
    assert info["reward_terms"]["lateral_q"] == pytest.approx(expected, rel=1e-12)
    assert info["observation"].x2 == env.unwrapped.plant.measure().x2  # the train's own record


@pytest.mark.render
@pytest.mark.parametrize("engine", ENGINES)
def test_a_train_renders_live_or_posed(engine):
    """A frame of a train of three (MuJoCo's live chain, or the analytic run posed on it): a
    picture, and the chain moved between two frames."""
    scenario = replace(preset("cycloid"), t_end=0.4)  # a short ghost: a test of seconds
    env = gym.make(ENV_ID, engine=engine, scenario=scenario, trailers=3,
                   render_mode="rgb_array", width=64, height=48)
    env.reset()
    first = env.render()
    for _ in range(100):
        env.step(np.array([1.0, 1.0]))
    frame = env.render()
    env.close()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8
    assert frame.std() > 10.0  # not blank
    assert np.abs(frame.astype(float) - first).mean() > 0.1  # it moved, the traces grew


def test_the_action_space_is_bounded_and_an_action_outside_it_is_clipped():
    sc = replace(preset("cycloid"), actuator="ideal")
    env = gym.make(ENV_ID, engine="analytic", scenario=sc)
    np.testing.assert_array_equal(env.action_space.high, [IDEAL_TORQUE_LIMIT] * 2)
    rewards = []
    for action in ([1e6, -1e6], [IDEAL_TORQUE_LIMIT, -IDEAL_TORQUE_LIMIT]):
        env.reset(seed=0)
        _, reward, *_ = env.step(np.array(action))
        rewards.append(reward)
    assert rewards[0] == rewards[1]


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
    assert info["status"] == "lost" and "off the path" in info["message"]


@pytest.mark.slow
def test_the_ppo_example_of_the_docs_trains_a_few_thousand_steps():
    """docs/gym.md's Stable-Baselines3 example (not a dependency: skipped without it)."""
    sb3 = pytest.importorskip("stable_baselines3")
    env = gym.make(ENV_ID, engine="analytic", scenario="cycloid", start_noise=(0.02, 0.05))
    model = sb3.PPO("MlpPolicy", env, n_steps=512, batch_size=64, seed=0, verbose=0)
    model.learn(total_timesteps=2048)
    obs, _ = env.reset(seed=1)
    total = 0.0
    for _ in range(200):
        action, _ = model.predict(obs, deterministic=True)
        assert action.shape == (2,)
        obs, reward, terminated, truncated, _ = env.step(action)
        total += reward
        if terminated or truncated:
            break
    assert math.isfinite(total)
    env.close()
