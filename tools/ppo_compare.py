"""hilo's PPO against rsl_rl's on the same task, budget and seed set (issue 18 item 2).

For each seed, trains the task with `hilo train` (the release CLI) and with rsl_rl's
`OnPolicyRunner` over `hilo.rsl_rl_env.RslRlVecEnv`, one after the other on the same machine,
with the hyper-parameters of the hilo run config (network, initial std, output-layer scale,
environments, steps per update, epochs, minibatches, learning rate and its adaptive schedule,
clipping, entropy, GAE). Then evaluates both final policies with one evaluator: the
deterministic action (the actor's mean; hilo's through its ONNX export and onnxruntime) on
`--eval-envs` environments reset from the same seed, the return of each environment's first
episode. Prints a markdown table; `--json` writes everything, learning curves included.

Usage: python tools/ppo_compare.py --hilo target/release/hilo [--task cajun] [--iterations 100]
       [--num-envs 1024] [--seeds 1 2 3] [--out runs/ppo_compare] [--json out.json]
(`tools/ppo_compare.sh` installs torch, rsl-rl-lib and onnxruntime and runs this.)
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
import tomllib

import numpy as np

from machine_info import cpu_model


def hilo_config(hilo: str, task: str, sets: list[str]) -> dict:
    """The resolved run config of `task` with `sets`, as `hilo config` prints it."""
    args = [hilo, "config", task]
    for s in sets:
        args += ["--set", s]
    return tomllib.loads(subprocess.run(args, check=True, capture_output=True, text=True).stdout)


def train_hilo(hilo: str, task: str, sets: list[str], out: str) -> tuple[float, list[dict]]:
    """`hilo train` into `out`; returns (wall-clock s, metrics.jsonl rows)."""
    args = [hilo, "train", task, "--out", out]
    for s in sets:
        args += ["--set", s]
    t0 = time.perf_counter()
    subprocess.run(args, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    with open(os.path.join(out, "metrics.jsonl")) as f:
        rows = [json.loads(line) for line in f if line.strip()]
    return wall, rows


def train_rsl_rl(task: str, sets: list[str], cfg: dict, seed: int, iterations: int, threads: int):
    """rsl_rl PPO; returns (wall-clock s, per-iteration rows, deterministic policy fn)."""
    import torch
    from hilo.rsl_rl_env import RslRlVecEnv, make_runner

    torch.manual_seed(seed)
    np.random.seed(seed)
    torch.set_num_threads(threads)
    t0 = time.perf_counter()
    env = RslRlVecEnv(task, cfg["train"]["num_envs"], sets=sets, seed=seed)
    runner = make_runner(env, cfg)
    rows: list[dict] = []
    steps_per_it = env.num_envs * cfg["train"]["ppo"]["num_steps_per_env"]
    last_t = [time.perf_counter()]

    def log(r, it, loss, stats):
        ret, length, n = env.episodes.take()
        now = time.perf_counter()
        rows.append({"iteration": it + 1, "total_steps": (it + 1) * steps_per_it, "mean_return": ret, "mean_episode_length": length,
                     "episodes": n, "sps": steps_per_it / (now - last_t[0])})
        last_t[0] = now

    runner.iteration_callbacks.append(log)
    runner.learn(iterations)
    wall = time.perf_counter() - t0
    policy = runner.get_inference_policy(device="cpu")

    def act(obs: np.ndarray) -> np.ndarray:
        from tensordict import TensorDict

        with torch.inference_mode():
            td = TensorDict({"policy": torch.from_numpy(obs)}, batch_size=[obs.shape[0]])  # the actor reads only its group
            return policy(td).numpy()

    return wall, rows, act


def onnx_policy(hilo: str, run: str, path: str):
    """hilo's deterministic policy of the run's last checkpoint through ONNX."""
    import onnxruntime as ort

    subprocess.run([hilo, "export", "onnx", "--checkpoint", run, "-o", path], check=True)
    sess = ort.InferenceSession(path, providers=["CPUExecutionProvider"])
    return lambda obs: sess.run(["actions"], {"obs": obs})[0]


def evaluate(task: str, sets: list[str], act, envs: int, seed: int) -> dict:
    """Mean return and length of each environment's first episode, deterministic actions."""
    from hilo._hilo import VecEnv

    core = VecEnv(task, envs, list(sets), None)
    obs, _ = core.reset(seed)
    ret = np.zeros(envs)
    length = np.zeros(envs, dtype=np.int64)
    alive = np.ones(envs, dtype=bool)
    falls = 0
    for _ in range(core.max_episode_steps):
        a = np.ascontiguousarray(act(obs), dtype=np.float32)
        obs, reward, terminated, truncated, *_ = core.step(a)
        ret[alive] += reward[alive]
        length[alive] += 1
        falls += int((terminated & alive).sum())
        alive &= ~(terminated | truncated)
        if not alive.any():
            break
    return {"mean_return": float(ret.mean()), "std_return": float(ret.std()), "mean_length": float(length.mean()), "terminated": falls, "envs": envs}


def plot(data: dict, path: str) -> None:
    """Learning curves (mean return of the episodes finished per iteration) against environment
    steps and against wall-clock seconds, every seed, both learners."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    colours = {"hilo": "tab:blue", "rsl_rl": "tab:orange"}
    for r in data["results"]:
        for who in ("hilo", "rsl_rl"):
            c = r[who]["curve"]
            steps = [x["total_steps"] / 1e6 for x in c]
            ret = [x["mean_return"] if x["mean_return"] is not None else float("nan") for x in c]
            secs = np.cumsum([c[0]["total_steps"] / x["sps"] for x in c])  # each iteration's steps / its steps/s
            label = f"{who}" if r is data["results"][0] else None
            axes[0].plot(steps, ret, color=colours[who], alpha=0.8, label=label)
            axes[1].plot(secs, ret, color=colours[who], alpha=0.8, label=label)
    axes[0].set_xlabel("environment steps (M)")
    axes[1].set_xlabel("training seconds (collection + update)")
    axes[0].set_ylabel("mean episode return")
    axes[0].legend()
    fig.suptitle(f"PPO on hilo's {data['task']}: hilo vs rsl_rl, {len(data['results'])} seeds, {data['cpu']}")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    print(f"wrote {path}")


def final_return(rows: list[dict], last: int = 10) -> float:
    vals = [r["mean_return"] for r in rows[-last:] if r["mean_return"] is not None and not math.isnan(r["mean_return"])]
    return statistics.fmean(vals) if vals else float("nan")


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--hilo", required=True, help="the hilo CLI (release build)")
    p.add_argument("--task", default="cajun")
    p.add_argument("--set", dest="sets", action="append", default=[], help="task/train config override, as hilo train --set")
    p.add_argument("--iterations", type=int, default=100)
    p.add_argument("--num-envs", type=int, default=1024)
    p.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    p.add_argument("--threads", type=int, default=2, help="torch threads (hilo uses its rayon pool: all cores)")
    p.add_argument("--eval-envs", type=int, default=256)
    p.add_argument("--eval-seed", type=int, default=12345)
    p.add_argument("--out", default="runs/ppo_compare")
    p.add_argument("--json")
    p.add_argument("--plot", help="learning-curve PNG (matplotlib)")
    p.add_argument("--plot-only", metavar="JSON", help="only redraw --plot from an earlier --json")
    a = p.parse_args()
    if a.plot_only:
        with open(a.plot_only) as f:
            plot(json.load(f), a.plot or "ppo_compare.png")
        return 0

    base = a.sets + [f"train.iterations={a.iterations}", f"train.num_envs={a.num_envs}", "train.save_interval=1000000"]
    task_sets = [s for s in a.sets if s.startswith("task.")]
    results = []
    for seed in a.seeds:
        sets = base + [f"train.seed={seed}"]
        cfg = hilo_config(a.hilo, a.task, sets)
        run = os.path.join(a.out, f"hilo_seed{seed}")
        print(f"== seed {seed}: hilo PPO ({a.iterations} iterations × {a.num_envs} envs × {cfg['train']['ppo']['num_steps_per_env']} steps)", flush=True)
        h_wall, h_rows = train_hilo(a.hilo, a.task, sets, run)
        h_eval = evaluate(a.task, task_sets, onnx_policy(a.hilo, run, os.path.join(run, "policy.onnx")), a.eval_envs, a.eval_seed)
        print(f"   hilo {h_wall:.1f} s, final training return {final_return(h_rows):.2f}, eval {h_eval['mean_return']:.2f}", flush=True)
        print(f"== seed {seed}: rsl_rl PPO", flush=True)
        r_wall, r_rows, r_act = train_rsl_rl(a.task, task_sets, cfg, seed, a.iterations, a.threads)
        r_eval = evaluate(a.task, task_sets, r_act, a.eval_envs, a.eval_seed)
        print(f"   rsl_rl {r_wall:.1f} s, final training return {final_return(r_rows):.2f}, eval {r_eval['mean_return']:.2f}", flush=True)
        results.append({"seed": seed, "hilo": {"wall_s": h_wall, "final_train_return": final_return(h_rows), "eval": h_eval,
                                               "curve": [{k: r.get(k) for k in ("iteration", "total_steps", "mean_return", "mean_episode_length", "sps")} for r in h_rows]},
                        "rsl_rl": {"wall_s": r_wall, "final_train_return": final_return(r_rows), "eval": r_eval, "curve": r_rows}})

    from importlib.metadata import version

    versions = {"torch": version("torch"), "rsl_rl": version("rsl-rl-lib"), "python": platform.python_version()}
    print(f"\n{a.task}, {a.iterations} iterations × {a.num_envs} envs, CPU {cpu_model()} ({os.cpu_count()} cores), {versions}")
    print("| seed | hilo wall s | rsl_rl wall s | rsl_rl / hilo | hilo final train return | rsl_rl final train return | hilo eval return | rsl_rl eval return |")
    print("|---|---|---|---|---|---|---|---|")
    for r in results:
        h, s = r["hilo"], r["rsl_rl"]
        print(f"| {r['seed']} | {h['wall_s']:.1f} | {s['wall_s']:.1f} | {s['wall_s'] / h['wall_s']:.2f} | {h['final_train_return']:.2f} | "
              f"{s['final_train_return']:.2f} | {h['eval']['mean_return']:.2f} | {s['eval']['mean_return']:.2f} |")
    data = {"task": a.task, "iterations": a.iterations, "num_envs": a.num_envs, "cpu": cpu_model(), "versions": versions, "results": results}
    if a.json:
        with open(a.json, "w") as f:
            json.dump(data, f, indent=1)
    if a.plot:
        plot(data, a.plot)
    return 0


if __name__ == "__main__":
    sys.exit(main())
