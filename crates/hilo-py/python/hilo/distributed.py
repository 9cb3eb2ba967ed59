"""Rollouts past one machine: hilo's environments as Ray actors (issue 18).

Two ways a learner uses more than one machine, both with the same results as a local run for the
same seeds:

- ``ShardedVectorEnv``: one Gymnasium ``VectorEnv`` of ``num_envs`` environments split into
  ``num_workers`` shards, each stepped by its own worker (a Ray actor, or an object in this
  process with ``backend="local"``). Shard ``k`` holds environments ``first .. first + n`` of the
  whole set, seeded and placed as they are there (``VecEnv(..., first_index=first)``), so the
  sharded set steps bit for bit as ``hilo.make_vec(task, num_envs)`` does. PPO from any
  library (rsl_rl, Stable-Baselines3) steps it like any other ``VectorEnv``.
- ``ars``: Augmented Random Search (Mania et al. 2018, V2-t: normalised observations, the top
  ``top`` directions) of a linear policy, its rollouts spread over a ``WorkerPool``, as the
  chapter-3 reference ran its evolution strategies over 32 Ray workers. Every rollout starts
  from the same reset seed and every worker holds the same environments, so which worker runs
  which rollout does not change the result.

On a cluster: ``ray.init(address="auto")`` (or ``ray://HEAD:10001``) before building either;
without an address they start a local Ray instance. Ray (``pip install ray``) is imported only
when ``backend="ray"``.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Any, Optional, Sequence

import gymnasium as gym
import numpy as np

from ._hilo import VecEnv
from .envs import _MAX_SEED, _metadata, _spaces


class ShardWorker:
    """Environments ``first_index .. first_index + num_envs`` of ``task`` (one shard), stepped
    in this process: the object a Ray actor wraps."""

    def __init__(self, task: str, num_envs: int, first_index: int = 0, sets: Sequence[str] = (), config: Optional[str] = None):
        self.core = VecEnv(task, num_envs, list(sets), config, first_index)

    def layout(self) -> dict[str, Any]:
        """What the driver needs to build its spaces (dimensions, bounds, names, time step)."""
        c = self.core
        return {"num_envs": c.num_envs, "obs_dim": c.obs_dim, "act_dim": c.act_dim, "action_low": list(c.action_low),
                "action_high": list(c.action_high), "reward_terms": list(c.reward_terms), "metrics": list(c.metrics), "policy_dt": c.policy_dt}

    def reset(self, seed: int):
        """Resets every environment of the shard from the whole set's seed: (obs, critic_obs)."""
        return self.core.reset(int(seed))

    def step(self, actions: np.ndarray):
        """One step of the shard: the arrays of ``VecEnv.step`` and the end reasons of the
        environments whose episode ended."""
        out = self.core.step(np.ascontiguousarray(actions, dtype=np.float32))
        done = out[2] | out[3]
        return out + (np.array([self.core.end_reason(i) if d else None for i, d in enumerate(done)], dtype=object),)

    def episode_return(self, theta: np.ndarray, obs_mean: np.ndarray, obs_std: np.ndarray, seed: int, steps: int):
        """Mean over the shard's environments of the reward summed over ``steps`` policy steps of
        the linear policy ``a = mid + half · tanh(θ [(o − mean)/std; 1])`` from a reset with
        ``seed`` (an environment whose episode ends stops adding); and the sum and the sum of
        squares of the observations seen (for the observation normaliser)."""
        c = self.core
        low, high = np.asarray(c.action_low, np.float32), np.asarray(c.action_high, np.float32)
        mid, half = 0.5 * (low + high), 0.5 * (high - low)
        w = theta.reshape(c.act_dim, c.obs_dim + 1).astype(np.float32)
        obs, _ = c.reset(int(seed))
        total = np.zeros(c.num_envs)
        alive = np.ones(c.num_envs, bool)
        s1, s2, n = np.zeros(c.obs_dim), np.zeros(c.obs_dim), 0
        for _ in range(steps):
            s1 += obs[alive].sum(0)
            s2 += (obs[alive].astype(np.float64) ** 2).sum(0)
            n += int(alive.sum())
            z = np.hstack([(obs - obs_mean) / obs_std, np.ones((c.num_envs, 1))]).astype(np.float32)
            a = mid + half * np.tanh(z @ w.T)
            obs, reward, terminated, truncated = c.step(np.ascontiguousarray(a, dtype=np.float32))[:4]
            total += np.where(alive, reward, 0.0)
            alive &= ~(terminated | truncated)
            if not alive.any():
                break
        return float(total.mean()), s1, s2, n


class WorkerPool:
    """``num_workers`` ``ShardWorker``s built with ``worker_args(k)`` (positional arguments of
    worker ``k``): Ray actors with ``backend="ray"``, objects of this process with ``"local"``."""

    def __init__(self, worker_args, num_workers: int, backend: str = "ray"):
        if backend not in ("ray", "local"):
            raise ValueError(f"backend {backend!r}: 'ray' or 'local'")
        if num_workers < 1:
            raise ValueError(f"num_workers {num_workers} must be >= 1")
        self.backend = backend
        if backend == "ray":
            import ray

            if not ray.is_initialized():
                ray.init(include_dashboard=False, log_to_driver=False)
            actor = ray.remote(num_cpus=1)(ShardWorker)
            self.workers = [actor.remote(*worker_args(k)) for k in range(num_workers)]
        else:
            self.workers = [ShardWorker(*worker_args(k)) for k in range(num_workers)]

    def call_each(self, method: str, args_per_worker: Sequence[tuple]) -> list:
        """Calls ``method`` on worker ``k`` with ``args_per_worker[k]`` (all at once on Ray);
        the results in worker order."""
        if self.backend == "ray":
            import ray

            return ray.get([getattr(w, method).remote(*a) for w, a in zip(self.workers, args_per_worker)])
        return [getattr(w, method)(*a) for w, a in zip(self.workers, args_per_worker)]

    def map(self, method: str, jobs: Sequence[tuple]) -> list:
        """Runs every job (``method`` with its arguments) on some worker, round robin; the
        results in job order."""
        if self.backend == "ray":
            import ray

            return ray.get([getattr(self.workers[j % len(self.workers)], method).remote(*a) for j, a in enumerate(jobs)])
        return [getattr(self.workers[j % len(self.workers)], method)(*a) for j, a in enumerate(jobs)]

    def close(self) -> None:
        """Stops the actors (the Ray instance stays up for the caller)."""
        if self.backend == "ray":
            import ray

            for w in self.workers:
                ray.kill(w)
        self.workers = []


def _shards(num_envs: int, num_workers: int) -> list[tuple[int, int]]:
    """(first index, count) of each shard: as even as the counts allow, none empty."""
    if num_workers < 1 or num_envs < num_workers:
        raise ValueError(f"num_envs {num_envs} cannot be split into {num_workers} non-empty shards")
    base, extra = divmod(num_envs, num_workers)
    out, first = [], 0
    for k in range(num_workers):
        n = base + (1 if k < extra else 0)
        out.append((first, n))
        first += n
    return out


class ShardedVectorEnv(gym.vector.VectorEnv):
    """``num_envs`` environments of ``task`` as one Gymnasium ``VectorEnv``, stepped in
    ``num_workers`` shards by a ``WorkerPool`` (``backend`` ``"ray"`` or ``"local"``); the same
    observations, rewards and ``infos`` as ``hilo.make_vec(task, num_envs, sets=..., config=...)``
    for the same seed (``sets`` and ``config`` as there)."""

    metadata = {"render_modes": [], "render_fps": 50}

    def __init__(self, task: str, num_envs: int, num_workers: int = 2, backend: str = "ray", sets: Sequence[str] = (), config: Optional[str] = None):
        self.shards = _shards(num_envs, num_workers)
        self.pool = WorkerPool(lambda k: (task, self.shards[k][1], self.shards[k][0], list(sets), config), num_workers, backend)
        lay = self.pool.call_each("layout", [()] * num_workers)[0]
        self.num_envs = num_envs
        self.act_dim, self.reward_terms, self.metric_names = lay["act_dim"], lay["reward_terms"], lay["metrics"]

        core = SimpleNamespace(**lay)  # the attributes _spaces and _metadata read from a VecEnv
        self.single_observation_space, self.single_action_space = _spaces(core)
        self.observation_space = gym.vector.utils.batch_space(self.single_observation_space, num_envs)
        self.action_space = gym.vector.utils.batch_space(self.single_action_space, num_envs)
        self.metadata = {**_metadata(core), "render_modes": []}

    def reset(self, *, seed: Optional[int | Sequence[int]] = None, options: Optional[dict] = None):
        if isinstance(seed, (list, tuple)):
            seed = int(seed[0]) if len(seed) else None
        super().reset(seed=seed)
        s = int(self.np_random.integers(_MAX_SEED))
        parts = self.pool.call_each("reset", [(s,)] * len(self.shards))
        return np.concatenate([p[0] for p in parts]), {"critic_obs": np.concatenate([p[1] for p in parts])}

    def step(self, actions):
        a = np.ascontiguousarray(actions, dtype=np.float32).reshape(self.num_envs, self.act_dim)
        parts = self.pool.call_each("step", [(a[f : f + n],) for f, n in self.shards])
        obs, reward, terminated, truncated, final_obs, critic, terms, metrics, final_critic, ends = (np.concatenate([p[i] for p in parts]) for i in range(10))
        infos: dict[str, Any] = {
            "critic_obs": critic,
            "reward_terms": {k: terms[:, i] for i, k in enumerate(self.reward_terms)},
            "metrics": {k: metrics[:, i] for i, k in enumerate(self.metric_names)},
        }
        done = terminated | truncated
        if done.any():
            infos.update({"final_obs": final_obs, "_final_obs": done, "final_critic_obs": final_critic, "_final_critic_obs": done, "end_reason": ends, "_end_reason": done})
        return obs, reward.astype(np.float64), terminated, truncated, infos

    def close_extras(self, **kwargs):
        self.pool.close()


def ars(task: str, pool_or_backend="local", num_workers: int = 2, envs_per_worker: int = 4, iterations: int = 10, directions: int = 8,
        top: int = 4, step_size: float = 0.02, noise: float = 0.03, steps: int = 100, seed: int = 1, sets: Sequence[str] = ()):
    """ARS V2-t on ``task`` with a linear policy over a pool of workers (``pool_or_backend``: a
    ``WorkerPool`` whose workers each hold the same ``envs_per_worker`` environments, or
    ``"ray"`` / ``"local"`` to build one). Each iteration evaluates ``θ ± noise · δ`` for
    ``directions`` Gaussian directions (every rollout: the workers' environments reset with the
    run's rollout seed, ``steps`` policy steps), keeps the ``top`` directions by max(r+, r−) and
    steps ``θ += step_size / (top · σ_R) Σ (r+ − r−) δ``; the observation normaliser is updated
    from the rollouts' observations. Returns ``(theta, history)``, ``history`` one dict per
    iteration (mean return of the evaluated policies, of θ itself, σ_R)."""
    pool = pool_or_backend if isinstance(pool_or_backend, WorkerPool) else WorkerPool(lambda k: (task, envs_per_worker, 0, list(sets)), num_workers, pool_or_backend)
    lay = pool.call_each("layout", [()])[0]
    dim = lay["act_dim"] * (lay["obs_dim"] + 1)
    rng = np.random.default_rng(seed)
    theta = np.zeros(dim)
    mean, var, count = np.zeros(lay["obs_dim"]), np.ones(lay["obs_dim"]), 0
    rollout_seed = int(rng.integers(_MAX_SEED))
    history = []
    for it in range(iterations):
        std = np.sqrt(np.maximum(var, 1e-8))
        deltas = rng.standard_normal((directions, dim))
        jobs = [(theta + sgn * noise * d, mean, std, rollout_seed, steps) for d in deltas for sgn in (1.0, -1.0)]
        jobs.append((theta, mean, std, rollout_seed, steps))
        res = pool.map("episode_return", jobs)
        r = np.array([x[0] for x in res[:-1]]).reshape(directions, 2)
        best = np.argsort(-r.max(1), kind="stable")[:top]
        sigma = float(r[best].std()) or 1.0
        theta = theta + step_size / (top * sigma) * ((r[best, 0] - r[best, 1])[:, None] * deltas[best]).sum(0)
        # the normaliser: running mean and variance over every observation the rollouts saw
        s1 = sum(x[1] for x in res)
        s2 = sum(x[2] for x in res)
        n = sum(x[3] for x in res)
        if n:
            tot = count + n
            m_new = (mean * count + s1) / tot
            ex2 = ((var + mean**2) * count + s2) / tot
            mean, var, count = m_new, np.maximum(ex2 - m_new**2, 1e-8), tot
        history.append({"iteration": it, "mean_return": float(r.mean()), "theta_return": res[-1][0], "sigma_r": sigma})
    if not isinstance(pool_or_backend, WorkerPool):
        pool.close()
    return theta, history
