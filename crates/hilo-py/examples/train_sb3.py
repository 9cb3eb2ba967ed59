"""Train a hilo task with Stable-Baselines3's PPO.

    pip install ./crates/hilo-py stable-baselines3
    python crates/hilo-py/examples/train_sb3.py cajun --timesteps 2000000
    python crates/hilo-py/examples/train_sb3.py velocity-tracking --timesteps 5000000

``hilo.sb3_env.Sb3VecEnv`` steps all environments in one Rust call. The network and PPO
settings follow the task's hilo run config where SB3 has the same knob (hidden sizes, ELU,
steps per update, epochs, minibatch size, learning rate, γ, λ, clipping, entropy, value
coefficient, gradient clipping, initial std); SB3 has no adaptive-KL learning rate, so its rate
is fixed (hilo's default schedule adapts it). Prints the mean return of the episodes finished
in each rollout and saves the model to ``--out``.
"""

from __future__ import annotations

import argparse
import math
import os
import time
import tomllib

import torch
from stable_baselines3 import PPO
from stable_baselines3.common.callbacks import BaseCallback

import hilo
from hilo.sb3_env import Sb3VecEnv


class Report(BaseCallback):
    """Prints the returns of the episodes that finished in each rollout."""

    def __init__(self, env: Sb3VecEnv):
        super().__init__()
        self.env, self.t0 = env, time.perf_counter()

    def _on_step(self) -> bool:
        return True

    def _on_rollout_end(self) -> None:
        ret, length, n = self.env.episodes.take()
        print(f"steps {self.num_timesteps:9d}  return {ret:8.3f}  len {length:6.1f}  episodes {n:5d}  {time.perf_counter() - self.t0:7.1f} s", flush=True)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("task", choices=["cajun", "velocity-tracking"])
    p.add_argument("--timesteps", type=int, default=2_000_000)
    p.add_argument("--set", dest="sets", action="append", default=[], help="run-config override, e.g. train.num_envs=256")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default=None, help="default: runs/sb3_<task>")
    a = p.parse_args()

    cfg = tomllib.loads(hilo.task_config(a.task, a.sets))
    ppo, pol = cfg["train"]["ppo"], cfg["train"]["policy"]
    envs = Sb3VecEnv(a.task, cfg["train"]["num_envs"], sets=[s for s in a.sets if s.startswith("task.")], seed=a.seed)
    batch = envs.num_envs * ppo["num_steps_per_env"]
    model = PPO(
        "MlpPolicy",
        envs,
        n_steps=ppo["num_steps_per_env"],
        batch_size=batch // ppo["num_mini_batches"],
        n_epochs=ppo["num_learning_epochs"],
        learning_rate=ppo["learning_rate"],
        gamma=ppo["gamma"],
        gae_lambda=ppo["lambda"],
        clip_range=ppo["clip_param"],
        ent_coef=ppo["entropy_coef"],
        vf_coef=ppo["value_loss_coef"],
        max_grad_norm=ppo["max_grad_norm"],
        policy_kwargs={
            "net_arch": {"pi": list(pol["actor_hidden"]), "vf": list(pol["critic_hidden"])},
            "activation_fn": torch.nn.ELU,
            "log_std_init": math.log(pol["init_noise_std"]),
        },
        seed=a.seed,
        device="cpu",
        verbose=0,
    )
    model.learn(a.timesteps, callback=Report(envs))
    out = a.out or os.path.join("runs", f"sb3_{a.task}")
    os.makedirs(out, exist_ok=True)
    model.save(os.path.join(out, "model"))
    print(f"wrote {out}/model.zip")


if __name__ == "__main__":
    main()
