"""Gymnasium wrappers of hilo's task environments.

``HiloVectorEnv`` is a ``gymnasium.vector.VectorEnv`` over ``hilo._hilo.VecEnv``: all
environments step in Rust in one call (in parallel, without the GIL). Episodes that end are
reset within the same step (``AutoresetMode.SAME_STEP``): the returned observation row is the
next episode's first one, and ``infos["final_obs"]`` (with mask ``infos["_final_obs"]``) holds
the observation that ended it. ``HiloEnv`` is the single-environment ``gymnasium.Env``.

Beside the observation, ``infos`` carries ``critic_obs`` (the privileged critic observation),
``reward_terms`` and ``metrics`` (dicts of per-environment arrays, named as in hilo) and, for
ended episodes, ``end_reason`` (``"truncated"``, ``"fall"``, ...) and ``final_critic_obs`` (the
critic observation that ended it; ``critic_obs`` is already the new episode's).
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._hilo import VecEnv, tasks

try:  # gymnasium >= 1.1
    from gymnasium.vector import AutoresetMode

    _SAME_STEP: Any = AutoresetMode.SAME_STEP
except ImportError:  # pragma: no cover
    _SAME_STEP = "SameStep"

_MAX_SEED = 2**63 - 1


def _spaces(core: VecEnv) -> tuple[spaces.Box, spaces.Box]:
    obs = spaces.Box(-np.inf, np.inf, shape=(core.obs_dim,), dtype=np.float32)
    act = spaces.Box(np.asarray(core.action_low, np.float32), np.asarray(core.action_high, np.float32), dtype=np.float32)
    return obs, act


def _metadata(core: VecEnv) -> dict[str, Any]:
    return {
        "render_modes": ["rgb_array"],
        "render_fps": max(1, round(1.0 / core.policy_dt)),
        "autoreset_mode": _SAME_STEP,
    }


class HiloVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` environments of hilo task ``task`` as a Gymnasium ``VectorEnv``.

    ``sets``: run-config overrides (``["task.gait=bound"]``); ``config``: a TOML run-config
    file; ``render_mode="rgb_array"``: ``render()`` returns frames (uint8 ``[H, W, 3]``) of the
    first ``render_envs`` environments.
    """

    # class-level for gym.make's checks before construction; the instance's has the task's fps
    metadata = {"render_modes": ["rgb_array"], "render_fps": 50, "autoreset_mode": _SAME_STEP}

    def __init__(
        self,
        task: str,
        num_envs: int = 1,
        sets: Sequence[str] = (),
        config: Optional[str] = None,
        render_mode: Optional[str] = None,
        render_envs: int = 1,
        render_size: tuple[int, int] = (640, 360),
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r} is not supported (use 'rgb_array' or None)")
        self.core = VecEnv(task, num_envs, list(sets), config)
        self.num_envs = self.core.num_envs
        self.single_observation_space, self.single_action_space = _spaces(self.core)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, self.num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, self.num_envs)
        self.metadata = _metadata(self.core)
        self.render_mode = render_mode
        self.render_envs = max(1, min(render_envs, self.num_envs))
        self.render_size = render_size

    def reset(self, *, seed: Optional[int | Sequence[int]] = None, options: Optional[dict] = None):
        if isinstance(seed, (list, tuple)):
            # one seed for the batch: hilo derives each environment's stream from it
            seed = int(seed[0]) if len(seed) else None
        super().reset(seed=seed)
        obs, critic = self.core.reset(int(self.np_random.integers(_MAX_SEED)))
        return obs, {"critic_obs": critic}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, self.core.act_dim)
        obs, reward, terminated, truncated, final_obs, critic, terms, metrics, final_critic = self.core.step(a)
        infos: dict[str, Any] = {
            "critic_obs": critic,
            "reward_terms": {k: terms[:, i] for i, k in enumerate(self.core.reward_terms)},
            "metrics": {k: metrics[:, i] for i, k in enumerate(self.core.metrics)},
        }
        done = terminated | truncated
        if done.any():
            infos["final_obs"] = final_obs
            infos["_final_obs"] = done
            infos["final_critic_obs"] = final_critic
            infos["_final_critic_obs"] = done
            infos["end_reason"] = np.array([self.core.end_reason(i) if d else None for i, d in enumerate(done)], dtype=object)
            infos["_end_reason"] = done
        return obs, reward.astype(np.float64), terminated, truncated, infos

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        w, h = self.render_size
        return tuple(self.core.render(i, w, h) for i in range(self.render_envs))


class HiloEnv(gym.Env):
    """One environment of hilo task ``task`` as a Gymnasium ``Env`` (arguments as
    ``HiloVectorEnv``)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 50}

    def __init__(
        self,
        task: str,
        sets: Sequence[str] = (),
        config: Optional[str] = None,
        render_mode: Optional[str] = None,
        render_size: tuple[int, int] = (640, 360),
    ):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode {render_mode!r} is not supported (use 'rgb_array' or None)")
        self.core = VecEnv(task, 1, list(sets), config)
        self.observation_space, self.action_space = _spaces(self.core)
        self.metadata = _metadata(self.core)
        self.render_mode = render_mode
        self.render_size = render_size

    def reset(self, *, seed: Optional[int] = None, options: Optional[dict] = None):
        super().reset(seed=seed)
        obs, critic = self.core.reset(int(self.np_random.integers(_MAX_SEED)))
        return obs[0], {"critic_obs": critic[0]}

    def step(self, action):
        a = np.ascontiguousarray(action, dtype=np.float32).reshape(1, self.core.act_dim)
        obs, reward, terminated, truncated, final_obs, critic, terms, metrics, final_critic = self.core.step(a)
        info: dict[str, Any] = {
            "critic_obs": critic[0],
            "reward_terms": {k: float(terms[0, i]) for i, k in enumerate(self.core.reward_terms)},
            "metrics": {k: float(metrics[0, i]) for i, k in enumerate(self.core.metrics)},
        }
        done = bool(terminated[0] or truncated[0])
        if done:
            # hilo has already started the next episode; Gymnasium's Env returns the last
            # observation and waits for reset()
            info["end_reason"] = self.core.end_reason(0)
            info["critic_obs"] = final_critic[0]
            return final_obs[0], float(reward[0]), bool(terminated[0]), bool(truncated[0]), info
        return obs[0], float(reward[0]), False, False, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode='rgb_array'")
            return None
        w, h = self.render_size
        return self.core.render(0, w, h)


def make(task: str, **kwargs) -> HiloEnv:
    """One environment of ``task`` (``hilo.tasks()`` lists them); kwargs as ``HiloEnv``."""
    return HiloEnv(task, **kwargs)


def make_vec(task: str, num_envs: int = 1, **kwargs) -> HiloVectorEnv:
    """``num_envs`` environments of ``task``; kwargs as ``HiloVectorEnv``."""
    return HiloVectorEnv(task, num_envs, **kwargs)


def register_envs() -> None:
    """Registers ``hilo/TASK-v0`` with Gymnasium for every hilo task (``gym.make`` and
    ``gym.make_vec(..., vectorization_mode="vector_entry_point")``)."""
    for name in tasks():
        env_id = f"hilo/{name}-v0"
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point="hilo.envs:HiloEnv",
            vector_entry_point="hilo.envs:HiloVectorEnv",
            kwargs={"task": name},
            disable_env_checker=True,
        )
