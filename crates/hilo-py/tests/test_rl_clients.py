"""hilo's environments under rsl_rl and Stable-Baselines3 (issue 18 item 2).

The learner tests need PyTorch, which .ci/run does not install (≈ 5.8 GB from PyPI);
``tools/ppo_compare.sh`` installs it and runs this file before its comparison. The episode-log
test runs everywhere.
"""

from __future__ import annotations

import numpy as np
import pytest

from hilo._hilo import VecEnv
from hilo.episodes import EpisodeLog


def test_episode_log_closes_episodes_where_done_and_averages_them():
    log = EpisodeLog(3)
    log.record(np.array([1.0, 2.0, 3.0]), np.array([False, False, True]))
    log.record(np.array([1.0, 2.0, 3.0]), np.array([True, False, False]))
    assert log.take() == (pytest.approx((3.0 + 2.0) / 2), pytest.approx(1.5), 2)
    log.record(np.array([0.5, 0.5, 0.5]), np.array([False, True, True]))
    # env 1 ran 3 steps (2 + 2 + 0.5), env 2 ran 2 steps since its last end (3 + 0.5)
    assert log.take() == (pytest.approx((4.5 + 3.5) / 2), pytest.approx(2.5), 2)
    ret, length, n = log.take()
    assert n == 0 and np.isnan(ret) and np.isnan(length)


# 0.3 s episodes: time-outs every 30 policy steps, so resets happen inside the tests
SHORT_CAJUN = ["task.episode_seconds=0.3"]


def test_rsl_rl_env_steps_as_hilo_and_marks_time_outs():
    torch = pytest.importorskip("torch")
    pytest.importorskip("rsl_rl")
    from hilo.rsl_rl_env import RslRlVecEnv

    sets = SHORT_CAJUN
    env = RslRlVecEnv("cajun", 4, sets=sets, seed=7)
    core = VecEnv("cajun", 4, sets, None)
    obs, critic = core.reset(7)
    td = env.get_observations()
    np.testing.assert_array_equal(td["policy"].numpy(), obs)
    np.testing.assert_array_equal(td["critic"].numpy(), critic)
    rng = np.random.default_rng(0)
    saw_time_out = False
    for _ in range(40):
        a = rng.uniform(-1, 1, size=(4, core.act_dim)).astype(np.float32)
        td, rew, done, extras = env.step(torch.from_numpy(a))
        obs, reward, terminated, truncated, final_obs, critic, *_ = core.step(a)
        np.testing.assert_array_equal(td["policy"].numpy(), obs)
        np.testing.assert_array_equal(td["critic"].numpy(), critic)
        np.testing.assert_array_equal(rew.numpy(), reward)
        np.testing.assert_array_equal(done.numpy(), terminated | truncated)
        np.testing.assert_array_equal(extras["time_outs"].numpy(), truncated & ~terminated)
        ended = (terminated | truncated)
        np.testing.assert_array_equal(extras["final_obs"]["policy"].numpy()[ended], final_obs[ended])
        saw_time_out |= bool(extras["time_outs"].any())
        assert (env.episode_length_buf[torch.from_numpy(ended)] == 0).all()
    assert saw_time_out


def test_rsl_rl_ppo_learns_cajun_in_a_few_iterations():
    torch = pytest.importorskip("torch")
    pytest.importorskip("rsl_rl")
    import tomllib

    import hilo
    from hilo.rsl_rl_env import RslRlVecEnv, make_runner

    torch.manual_seed(1)
    cfg = tomllib.loads(hilo.task_config("cajun", ["train.num_envs=128"]))
    env = RslRlVecEnv("cajun", 128, seed=1)
    runner = make_runner(env, cfg)
    returns: list[float] = []
    runner.iteration_callbacks.append(lambda r, it, loss, stats: returns.append(env.episodes.take()[0]))
    runner.learn(12)
    first, last = np.nanmean(returns[1:4]), np.nanmean(returns[-3:])
    assert np.isfinite(first) and last > 1.5 * first, returns


def test_sb3_env_steps_as_hilo_and_gives_terminal_observations():
    pytest.importorskip("stable_baselines3")
    from hilo.sb3_env import Sb3VecEnv

    sets = SHORT_CAJUN
    env = Sb3VecEnv("cajun", 3, sets=sets, seed=5)
    core = VecEnv("cajun", 3, sets, None)
    np.testing.assert_array_equal(env.reset(), core.reset(5)[0])
    rng = np.random.default_rng(1)
    ends = 0
    for _ in range(40):
        a = rng.uniform(-1, 1, size=(3, core.act_dim)).astype(np.float32)
        obs, rew, done, infos = env.step(a)
        o, reward, terminated, truncated, final_obs, *_ = core.step(a)
        np.testing.assert_array_equal(obs, o)
        np.testing.assert_array_equal(rew, reward)
        for i in range(3):
            assert ("terminal_observation" in infos[i]) == bool(done[i])
            if done[i]:
                ends += 1
                np.testing.assert_array_equal(infos[i]["terminal_observation"], final_obs[i])
                assert infos[i]["TimeLimit.truncated"] == bool(truncated[i] and not terminated[i])
    assert ends > 0


def test_sb3_ppo_learns_cajun():
    pytest.importorskip("stable_baselines3")
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback

    from hilo.sb3_env import Sb3VecEnv

    env = Sb3VecEnv("cajun", 64, seed=1)
    returns: list[float] = []

    class Log(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            returns.append(env.episodes.take()[0])

    model = PPO("MlpPolicy", env, n_steps=48, batch_size=768, n_epochs=5, learning_rate=1e-3, seed=1, device="cpu",
                policy_kwargs={"net_arch": [128, 64], "activation_fn": torch.nn.ELU, "log_std_init": np.log(0.5)})
    model.learn(64 * 48 * 14, callback=Log())
    first, last = np.nanmean(returns[1:4]), np.nanmean(returns[-3:])
    assert np.isfinite(first) and last > 1.3 * first, returns
