"""Python step overhead of hilo's Gymnasium VectorEnv (issue 18): one policy step of N
environments through `HiloVectorEnv.step` (numpy in, fresh numpy arrays and the info dict out)
against the same step timed inside Rust alone, interleaved in one process so both see the same
machine load. Prints medians per step and the ratio; `--json` for a machine-readable line.

Run through tools/python_overhead.sh (builds the release wheel into a venv)."""

import argparse
import json
import platform
import statistics
import time

import numpy as np

import hilo


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--task", default="cajun")
    ap.add_argument("--num-envs", type=int, default=1024)
    ap.add_argument("--steps", type=int, default=20, help="steps per block")
    ap.add_argument("--blocks", type=int, default=6, help="interleaved blocks of each kind")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()

    envs = hilo.make_vec(a.task, num_envs=a.num_envs)
    envs.reset(seed=0)
    rng = np.random.default_rng(0)
    low, high = envs.single_action_space.low, envs.single_action_space.high
    actions = (low + (high - low) * rng.random((a.num_envs, low.size))).astype(np.float32)
    envs.step(actions)  # warm up both paths
    envs.core.time_rust_steps(actions, 2)
    rust, python = [], []
    for _ in range(a.blocks):
        rust += envs.core.time_rust_steps(actions, a.steps)
        for _ in range(a.steps):
            t = time.perf_counter()
            envs.step(actions)
            python.append(time.perf_counter() - t)
    r, p = statistics.median(rust), statistics.median(python)
    out = {
        "task": a.task,
        "num_envs": a.num_envs,
        "steps_each": len(rust),
        "rust_median_ms": r * 1e3,
        "python_median_ms": p * 1e3,
        "overhead_percent": (p / r - 1.0) * 100.0,
        "cpu": platform.processor() or platform.machine(),
    }
    if a.json:
        print(json.dumps(out))
    else:
        print(f"{a.task} x {a.num_envs}: Rust {r * 1e3:.2f} ms/step, Python VectorEnv.step {p * 1e3:.2f} ms/step "
              f"(medians of {len(rust)} steps each, interleaved): overhead {out['overhead_percent']:+.2f} %")


if __name__ == "__main__":
    main()
