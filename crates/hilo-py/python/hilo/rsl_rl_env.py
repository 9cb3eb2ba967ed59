"""hilo's task environments as an rsl_rl ``VecEnv`` (``pip install rsl-rl-lib``, PyTorch on CPU).

``RslRlVecEnv`` wraps ``hilo._hilo.VecEnv`` for rsl_rl's ``OnPolicyRunner`` (rsl-rl-lib ≥ 5, tested
with 6.1.0, whose environments return a ``TensorDict`` of observation groups): group ``"policy"`` is the
task's policy observation and ``"critic"`` its privileged critic observation, so an
asymmetric actor–critic is configured with ``obs_groups={"actor": ["policy"], "critic":
["critic"]}``. Episodes that end are reset inside ``step`` (hilo's same-step autoreset);
``extras["time_outs"]`` marks truncations for rsl_rl's bootstrapping and
``extras["final_obs"]`` carries the observation that ended each episode.

Importing this module imports torch, tensordict and rsl_rl; ``import hilo`` does not.
"""

from __future__ import annotations

from typing import Optional, Sequence

import numpy as np
import torch
from rsl_rl.env import VecEnv
from tensordict import TensorDict

from ._hilo import VecEnv as _CoreVecEnv
from .episodes import EpisodeLog


class RslRlVecEnv(VecEnv):
    """``num_envs`` environments of hilo task ``task`` for rsl_rl (CPU tensors).

    ``sets`` / ``config``: run-config overrides as for ``hilo.make_vec``; ``seed``: the reset
    seed (environment ``i`` draws from stream ``i`` of it, as in hilo's own trainer).
    ``episodes`` logs the finished episodes' returns for comparisons with hilo's PPO.
    """

    def __init__(self, task: str, num_envs: int, sets: Sequence[str] = (), config: Optional[str] = None, seed: int = 0):
        self.core = _CoreVecEnv(task, num_envs, list(sets), config)
        self.num_envs = self.core.num_envs
        self.num_actions = self.core.act_dim
        self.max_episode_length = self.core.max_episode_steps
        self.device = "cpu"
        self.cfg = {"task": task, "num_envs": num_envs, "sets": list(sets), "config": config, "seed": seed}
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
        self.episodes = EpisodeLog(self.num_envs)
        obs, critic = self.core.reset(int(seed))
        self._obs = self._td(obs, critic)

    def _td(self, obs: np.ndarray, critic: np.ndarray) -> TensorDict:
        return TensorDict({"policy": torch.from_numpy(obs), "critic": torch.from_numpy(critic)}, batch_size=[self.num_envs])

    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        a = np.ascontiguousarray(actions.detach().cpu().numpy(), dtype=np.float32)
        obs, reward, terminated, truncated, final_obs, critic, _terms, _metrics, final_critic = self.core.step(a)
        done = terminated | truncated
        self.episodes.record(reward, done)
        self.episode_length_buf += 1
        self.episode_length_buf[torch.from_numpy(done)] = 0
        # hilo's outputs are fresh arrays each step, so the TensorDicts share them without copies
        self._obs = self._td(obs, critic)
        extras = {
            "time_outs": torch.from_numpy(truncated & ~terminated),
            "final_obs": self._td(final_obs, final_critic),
        }
        return self._obs, torch.from_numpy(reward), torch.from_numpy(done), extras


def runner_config(run_config: dict) -> dict:
    """rsl_rl's ``OnPolicyRunner`` train config carrying a hilo run config's PPO and policy
    settings (``tomllib.loads(hilo.task_config(task, sets))``): network, activation, initial
    std, steps per update, epochs, minibatches, learning rate and its adaptive schedule,
    clipping, entropy, GAE, advantage normalisation over the whole batch. hilo's PPO does not
    normalise observations, so neither does this."""
    ppo, pol = run_config["train"]["ppo"], run_config["train"]["policy"]
    if pol["activation"] != "elu":
        raise ValueError(f"train.policy.activation = {pol['activation']!r}: only 'elu' is mapped onto rsl_rl")
    if not ppo.get("normalize_advantage", True):
        raise ValueError("train.ppo.normalize_advantage = false: rsl_rl's PPO always normalises advantages")
    if run_config["train"].get("algo", "ppo") != "ppo":
        raise ValueError(f"train.algo = {run_config['train']['algo']!r}: rsl_rl's OnPolicyRunner runs PPO only")
    return {
        "num_steps_per_env": ppo["num_steps_per_env"],
        "save_interval": 10**9,
        "check_for_nan": True,
        "obs_groups": {"actor": ["policy"], "critic": ["critic"]},
        "algorithm": {
            "class_name": "PPO",
            "num_learning_epochs": ppo["num_learning_epochs"],
            "num_mini_batches": ppo["num_mini_batches"],
            "clip_param": ppo["clip_param"],
            "gamma": ppo["gamma"],
            "lam": ppo["lambda"],
            "value_loss_coef": ppo["value_loss_coef"],
            "entropy_coef": ppo["entropy_coef"],
            "learning_rate": ppo["learning_rate"],
            "max_grad_norm": ppo["max_grad_norm"],
            "use_clipped_value_loss": ppo["use_clipped_value_loss"],
            "schedule": ppo["schedule"],
            "desired_kl": ppo["desired_kl"],
            "normalize_advantage_per_mini_batch": False,
        },
        "actor": {
            "class_name": "MLPModel",
            "hidden_dims": list(pol["actor_hidden"]),
            "activation": "elu",
            "obs_normalization": False,
            "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": pol["init_noise_std"], "std_type": "scalar"},
        },
        "critic": {"class_name": "MLPModel", "hidden_dims": list(pol["critic_hidden"]), "activation": "elu", "obs_normalization": False},
    }


def make_runner(env: RslRlVecEnv, run_config: dict, log_dir: Optional[str] = None):
    """An rsl_rl ``OnPolicyRunner`` on ``env`` with ``runner_config(run_config)``, its actor's
    output layer scaled by ``train.policy.actor_output_scale`` as hilo initialises it."""
    from rsl_rl.runners import OnPolicyRunner

    runner = OnPolicyRunner(env, runner_config(run_config), log_dir=log_dir, device="cpu")
    scale = run_config["train"]["policy"].get("actor_output_scale", 1.0)
    if scale != 1.0:
        last = [m for m in runner.alg.actor.mlp.modules() if isinstance(m, torch.nn.Linear)][-1]
        with torch.no_grad():
            last.weight.mul_(scale)
            last.bias.mul_(scale)
    return runner
