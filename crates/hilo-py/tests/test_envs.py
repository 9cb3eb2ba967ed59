"""hilo's tasks as Gymnasium environments: Gymnasium's own checker, the vector-env contract
(spaces, same-step autoreset with final observations, seeding) and the typed errors."""

import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import hilo

TASKS = hilo.tasks()


def test_every_registered_task_is_listed_and_registered_with_gymnasium():
    assert set(TASKS) >= {"velocity-tracking", "cajun", "gait-transition", "versatile-jumping"}
    for name in TASKS:
        assert f"hilo/{name}-v0" in gym.registry


@pytest.mark.parametrize("task", TASKS)
def test_gymnasium_env_checker_passes(task):
    env = gym.make(f"hilo/{task}-v0", render_mode="rgb_array", render_size=(64, 48)).unwrapped
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env)
    # the checker reports problems as warnings too; the expected ones are its advice on action
    # bounds that are not [-1, 1] (hilo's actions carry physical units) and on unbounded
    # observations (joint rates, heights: no finite bound is true)
    expected = ("symmetric and normalized", "minimum value is -infinity", "maximum value is infinity")
    problems = [str(w.message) for w in caught if not any(e in str(w.message) for e in expected)]
    assert problems == [], problems
    frame = env.render()
    assert frame.shape == (48, 64, 3) and frame.dtype == np.uint8


@pytest.mark.parametrize("task", TASKS)
def test_vector_env_spaces_hold_what_it_returns(task):
    envs = gym.make_vec(f"hilo/{task}-v0", num_envs=3, vectorization_mode="vector_entry_point")
    assert isinstance(envs.unwrapped, hilo.HiloVectorEnv)
    obs, info = envs.reset(seed=5)
    assert obs.shape == (3, envs.single_observation_space.shape[0]) and obs.dtype == np.float32
    assert envs.observation_space.contains(obs)
    assert info["critic_obs"].shape[0] == 3
    envs.action_space.seed(5)
    for _ in range(3):
        obs, rew, term, trunc, info = envs.step(envs.action_space.sample())
        assert envs.observation_space.contains(obs)
        assert rew.shape == (3,) and term.dtype == np.bool_ and trunc.dtype == np.bool_
        # the reward is the sum of the named terms
        total = sum(info["reward_terms"].values())
        np.testing.assert_allclose(rew, total, rtol=1e-5, atol=1e-6)
    envs.close()


def test_same_seed_same_trajectory_and_different_seed_differs():
    def run(seed):
        envs = hilo.make_vec("velocity-tracking", num_envs=2)
        obs, _ = envs.reset(seed=seed)
        out = [obs]
        a = np.tile(np.linspace(-0.5, 0.5, envs.single_action_space.shape[0], dtype=np.float32), (2, 1))
        for _ in range(10):
            obs, *_ = envs.step(a)
            out.append(obs)
        return np.stack(out)

    np.testing.assert_array_equal(run(3), run(3))
    assert not np.array_equal(run(3), run(4))


def test_same_step_autoreset_reports_the_final_observation():
    # 5-step episodes: at step 5 every env is truncated, its obs row is the new episode's start
    # and final_obs the old episode's last observation (what a 10-step env sees at step 5)
    def run(seconds, steps):
        envs = hilo.make_vec("velocity-tracking", num_envs=2, sets=[f"task.episode_s={seconds}"])
        envs.reset(seed=1)
        a = np.full((2, envs.single_action_space.shape[0]), 0.2, np.float32)
        for _ in range(steps):
            out = envs.step(a)
        return envs, out

    envs, (obs, _, term, trunc, info) = run(0.1, 5)
    assert envs.metadata["autoreset_mode"] == gym.vector.AutoresetMode.SAME_STEP
    assert trunc.all() and not term.any()
    assert info["_final_obs"].all() and list(info["end_reason"]) == ["truncated", "truncated"]
    _, (longer_obs, _, _, _, longer_info) = run(0.2, 5)
    np.testing.assert_array_equal(info["final_obs"], longer_obs)
    assert not np.array_equal(info["final_obs"], obs)
    # the critic observation that ended it, likewise (critic_obs is the new episode's)
    np.testing.assert_array_equal(info["final_critic_obs"], longer_info["critic_obs"])
    assert not np.array_equal(info["final_critic_obs"], info["critic_obs"])


def test_single_env_returns_the_last_observation_at_an_episode_end():
    env = hilo.make("velocity-tracking", sets=["task.episode_s=0.1"])
    env.reset(seed=2)
    a = np.zeros(env.action_space.shape, np.float32)
    for _ in range(4):
        _, _, term, trunc, _ = env.step(a)
        assert not (term or trunc)
    obs, _, term, trunc, info = env.step(a)
    assert trunc and not term and info["end_reason"] == "truncated"
    assert env.observation_space.contains(obs)


def test_outputs_are_fresh_arrays_not_views_of_the_rust_buffers():
    envs = hilo.make_vec("cajun", num_envs=2)
    first, _ = envs.reset(seed=0)
    kept = first.copy()
    envs.step(np.zeros((2, envs.single_action_space.shape[0]), np.float32))
    np.testing.assert_array_equal(first, kept)


def test_render_follows_the_robot_and_rejects_bad_sizes():
    envs = hilo.make_vec("cajun", num_envs=2, render_mode="rgb_array", render_envs=2, render_size=(80, 60))
    envs.reset(seed=0)
    frames = envs.render()
    assert len(frames) == 2 and all(f.shape == (60, 80, 3) for f in frames)
    assert frames[0].std() > 5  # a drawn scene, not a blank canvas
    with pytest.raises(hilo.ConfigError, match="render size"):
        envs.unwrapped.core.render(0, 4, 4)


def test_errors_are_typed_and_name_what_is_wrong():
    with pytest.raises(hilo.ConfigError, match="unknown task `nope`.*cajun"):
        hilo.VecEnv("nope")
    with pytest.raises(hilo.ConfigError, match="no_such_key"):
        hilo.make("cajun", sets=["task.no_such_key=1"])
    with pytest.raises(ValueError):  # ConfigError is a ValueError too
        hilo.VecEnv("cajun", 0)
    core = hilo.VecEnv("cajun", 2)
    core.reset(0)
    with pytest.raises(hilo.ConfigError, match=r"shape \[2, 3\].*\[2, 15\]"):
        core.step(np.zeros((2, 3), np.float32))
    bad = np.zeros((2, 15), np.float32)
    bad[1, 4] = np.nan
    with pytest.raises(hilo.ConfigError, match=r"actions\[1, 4\]"):
        core.step(bad)
    with pytest.raises(hilo.ConfigError, match="out of range"):
        core.q(2)
    assert issubclass(hilo.ConfigError, hilo.HiloError)


def test_task_config_layers_overrides():
    text = hilo.task_config("cajun", sets=["task.gait=bound"])
    assert 'gait = "bound"' in text
