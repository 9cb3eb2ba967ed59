"""Train a hilo task with rsl_rl's PPO (rsl-rl-lib, PyTorch on CPU).

    pip install ./crates/hilo-py rsl-rl-lib          # PyTorch comes with rsl-rl-lib
    python crates/hilo-py/examples/train_rsl_rl.py cajun --iterations 300
    python crates/hilo-py/examples/train_rsl_rl.py velocity-tracking --iterations 500 --set task.terrain=rough

The PPO and network settings are the task's hilo run config (``hilo config TASK``), mapped onto
rsl_rl by ``hilo.rsl_rl_env.runner_config``; ``--set train.…`` changes them as it does for
``hilo train``. Prints the mean return of the episodes finished in each iteration (as
``hilo train`` does) and writes rsl_rl's checkpoint to ``--out``.
"""

from __future__ import annotations

import argparse
import os
import time
import tomllib

import torch

import hilo
from hilo.rsl_rl_env import RslRlVecEnv, make_runner


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("task", choices=["cajun", "velocity-tracking"])
    p.add_argument("--iterations", type=int, default=None, help="default: train.iterations of the run config")
    p.add_argument("--set", dest="sets", action="append", default=[], help="run-config override, e.g. train.num_envs=512")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--threads", type=int, default=os.cpu_count() or 1)
    p.add_argument("--out", default=None, help="default: runs/rsl_rl_<task>")
    a = p.parse_args()

    cfg = tomllib.loads(hilo.task_config(a.task, a.sets))
    iterations = a.iterations or cfg["train"]["iterations"]
    out = a.out or os.path.join("runs", f"rsl_rl_{a.task}")
    os.makedirs(out, exist_ok=True)
    torch.manual_seed(a.seed)
    torch.set_num_threads(a.threads)

    env = RslRlVecEnv(a.task, cfg["train"]["num_envs"], sets=[s for s in a.sets if s.startswith("task.")], seed=a.seed)
    runner = make_runner(env, cfg)
    t0 = time.perf_counter()

    def report(r, it, loss, stats):
        ret, length, n = env.episodes.take()
        print(f"iter {it + 1:5d}  return {ret:8.3f}  len {length:6.1f}  episodes {n:5d}  {time.perf_counter() - t0:7.1f} s", flush=True)

    runner.iteration_callbacks.append(report)
    runner.learn(iterations)
    runner.save(os.path.join(out, "model.pt"))
    # rsl_rl's TorchScript export calls torch.jit.script, which torch 2.16 no longer has;
    # runner.export_policy_to_onnx(out) is its deployment path (needs `pip install onnx`)
    print(f"wrote {out}/model.pt")


if __name__ == "__main__":
    main()
