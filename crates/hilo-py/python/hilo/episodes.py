"""Per-episode returns and lengths of a vectorised environment, logged as hilo's PPO logs them
(for comparing other learners with it on the same definition)."""

from __future__ import annotations

import numpy as np


class EpisodeLog:
    """Returns and lengths of the episodes that finish, per environment step (what hilo's PPO
    logs as ``mean_return``: the mean over the episodes finished since the last ``take``)."""

    def __init__(self, num_envs: int):
        self._ret = np.zeros(num_envs)
        self._len = np.zeros(num_envs, dtype=np.int64)
        self.returns: list[float] = []
        self.lengths: list[int] = []

    def record(self, reward: np.ndarray, done: np.ndarray) -> None:
        """Adds one step's rewards; closes the episodes where ``done``."""
        self._ret += reward
        self._len += 1
        if done.any():
            self.returns.extend(self._ret[done].tolist())
            self.lengths.extend(self._len[done].tolist())
            self._ret[done] = 0.0
            self._len[done] = 0

    def take(self) -> tuple[float, float, int]:
        """(mean return, mean length, count) of the episodes finished since the last call
        (NaN, NaN, 0 if none), and forgets them."""
        n = len(self.returns)
        out = (float(np.mean(self.returns)), float(np.mean(self.lengths)), n) if n else (float("nan"), float("nan"), 0)
        self.returns.clear()
        self.lengths.clear()
        return out
