"""Rollouts past one machine (hilo.distributed): shards stepped by Ray actors reproduce the
whole set, and ARS over Ray workers gives the local run's result for the same seed."""

import numpy as np
import pytest

import hilo
from hilo.distributed import ShardedVectorEnv, WorkerPool, _shards, ars

ray = pytest.importorskip("ray")


@pytest.fixture(scope="module")
def ray_instance():
    # a local Ray instance with 2 workers' worth of CPUs, as on a real cluster's head node
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


def _run(envs, steps=40, seed=5):
    obs, info = envs.reset(seed=seed)
    rows = [(obs.copy(), info["critic_obs"].copy())]
    rng = np.random.default_rng(0)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    ends = 0
    for _ in range(steps):
        a = rng.uniform(low, high, size=(envs.num_envs, low.size)).astype(np.float32)
        obs, r, term, trunc, info = envs.step(a)
        rows.append((obs.copy(), r.copy(), term.copy(), trunc.copy(), info["metrics"]))
        ends += int((term | trunc).sum())
    return rows, ends


def _same(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        for u, v in zip(x, y):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for k in u:
                    np.testing.assert_array_equal(u[k], v[k])
            else:
                np.testing.assert_array_equal(u, v)


def test_shards_split_the_set_evenly_and_refuse_empty_ones():
    assert _shards(5, 2) == [(0, 3), (3, 2)]
    assert _shards(4, 4) == [(0, 1), (1, 1), (2, 1), (3, 1)]
    with pytest.raises(ValueError, match="non-empty"):
        _shards(1, 2)


def test_ray_shards_step_exactly_as_the_whole_vector_env(ray_instance):
    # 0.15 s episodes end within the run, so the resets inside shards are compared too
    short = ["task.episode_seconds=0.15"]
    whole, ends = _run(hilo.make_vec("cajun", 5, sets=short))
    assert ends > 0
    sharded = ShardedVectorEnv("cajun", 5, num_workers=2, backend="ray", sets=short)
    assert sharded.single_observation_space == hilo.make_vec("cajun", 5).single_observation_space
    got, _ = _run(sharded)
    sharded.close()
    _same(whole, got)
    # a shard that ignored its place in the set would repeat environments 0.. and differ
    local = ShardedVectorEnv("cajun", 5, num_workers=2, backend="local", sets=short)
    mine, _ = _run(local, steps=1)
    _same(whole[:2], mine)


def test_ars_over_ray_workers_equals_the_local_run_and_learns(ray_instance):
    kw = dict(num_workers=2, envs_per_worker=2, iterations=10, directions=8, top=4, steps=60, seed=3)
    theta_local, hist_local = ars("cajun", "local", **kw)
    pool = WorkerPool(lambda k: ("cajun", 2, 0, []), 2, "ray")
    theta_ray, hist_ray = ars("cajun", pool, **kw)
    pool.close()
    np.testing.assert_array_equal(theta_local, theta_ray)
    assert hist_local == hist_ray
    assert np.abs(theta_local).max() > 0
    # ten updates roughly double the zero policy's return (4.7 -> 9.2-10.0 for seeds 2-4)
    assert hist_local[-1]["theta_return"] > 1.5 * hist_local[0]["theta_return"], hist_local
