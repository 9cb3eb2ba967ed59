#!/usr/bin/env bash
# hilo's PPO against rsl_rl's (issue 18 item 2): builds the `hilo` wheel and the release CLI,
# installs PyTorch (from PyPI: ≈ 5.8 GB with its CUDA packages, ≈ 2 min; the CPU is used),
# rsl-rl-lib, stable-baselines3 and onnxruntime into .venv-rl, runs the rsl_rl / SB3 client
# tests (crates/hilo-py/tests/test_rl_clients.py, skipped by .ci/run, which has no PyTorch),
# then tools/ppo_compare.py with the arguments given.
# Usage: tools/ppo_compare.sh [--task cajun] [--iterations 100] [--num-envs 1024] [--seeds 1 2 3] [--json F]
set -euo pipefail
cd "$(dirname "$0")/.."
py=${PYTHON:-python3}
[[ -x .venv-rl/bin/python ]] || "$py" -m venv .venv-rl
.venv-rl/bin/python -c "import torch, rsl_rl, stable_baselines3, onnxruntime" 2>/dev/null ||
  .venv-rl/bin/pip install -q "torch>=2.4" "rsl-rl-lib>=5" "stable-baselines3>=2.3" "onnxruntime>=1.17" \
    "maturin>=1.7,<2" "gymnasium>=1.0" "numpy>=1.21" "pytest>=7"
rm -rf target/wheels/hilo-*.whl
.venv-rl/bin/maturin build --release -q -m crates/hilo-py/Cargo.toml -o target/wheels
.venv-rl/bin/pip install -q --force-reinstall --no-deps target/wheels/hilo-*.whl
cargo build --release -q -p hilo-cli
.venv-rl/bin/python -m pytest -q crates/hilo-py/tests/test_rl_clients.py
target="${CARGO_TARGET_DIR:-target}"
exec .venv-rl/bin/python tools/ppo_compare.py --hilo "$target/release/hilo" "$@"
