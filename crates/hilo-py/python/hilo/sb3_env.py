"""hilo's task environments as a Stable-Baselines3 ``VecEnv`` (``pip install stable-baselines3``).

SB3 has its own vectorised interface (``reset()`` returns observations only, ``step`` returns
``dones`` and a list of ``infos``), so a Gymnasium ``VectorEnv`` cannot be passed to it directly.
``Sb3VecEnv`` steps all environments in one Rust call, resets ended episodes inside the step as
SB3 expects, and gives each ended environment's ``info`` the ``"terminal_observation"`` and
``"TimeLimit.truncated"`` SB3's PPO bootstraps time-outs from.

Importing this module imports stable_baselines3 (and torch); ``import hilo`` does not.
"""

from __future__ import annotations

from typing import Any, Optional, Sequence

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from ._hilo import VecEnv as _CoreVecEnv
from .envs import _spaces
from .episodes import EpisodeLog


class Sb3VecEnv(VecEnv):
    """``num_envs`` environments of hilo task ``task`` for Stable-Baselines3.

    ``sets`` / ``config``: run-config overrides as for ``hilo.make_vec``; ``seed``: the first
    reset's seed (``seed(s)`` before a ``reset()`` replaces it). ``episodes`` logs the finished
    episodes' returns."""

    render_mode = None

    def __init__(self, task: str, num_envs: int, sets: Sequence[str] = (), config: Optional[str] = None, seed: int = 0):
        self.core = _CoreVecEnv(task, num_envs, list(sets), config)
        obs_space, act_space = _spaces(self.core)
        super().__init__(self.core.num_envs, obs_space, act_space)
        self._next_seed = int(seed)
        self._actions: Optional[np.ndarray] = None
        self.episodes = EpisodeLog(self.num_envs)

    def seed(self, seed: Optional[int] = None) -> Sequence[Optional[int]]:
        if seed is not None:
            self._next_seed = int(seed)
        return [self._next_seed] * self.num_envs

    def reset(self) -> np.ndarray:
        obs, _critic = self.core.reset(self._next_seed)
        self._next_seed += 1
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, self.core.act_dim)

    def step_wait(self):
        if self._actions is None:
            raise RuntimeError("step_wait() without step_async()")
        obs, reward, terminated, truncated, final_obs, *_ = self.core.step(self._actions)
        self._actions = None
        done = terminated | truncated
        self.episodes.record(reward, done)
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        for i in np.flatnonzero(done):
            infos[i]["terminal_observation"] = final_obs[i]
            infos[i]["TimeLimit.truncated"] = bool(truncated[i] and not terminated[i])
        return obs, reward, done, infos

    def close(self) -> None:
        pass

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        return [getattr(self, attr_name)] * len(list(self._get_indices(indices)))

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        setattr(self, attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        raise AttributeError(f"hilo environments have no per-environment method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False] * len(list(self._get_indices(indices)))
