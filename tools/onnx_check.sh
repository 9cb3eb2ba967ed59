#!/usr/bin/env bash
# Installs onnxruntime, onnx and numpy into .venv-tools, builds the release `hilo` and runs
# onnx_check.py: every pretrained checkpoint is exported with `hilo export onnx` and run in
# onnxruntime on seeded random observations against hilo's own actions (max abs error <= 1e-5).
# Usage: tools/onnx_check.sh [--samples 256] [--seed 0] [--tol 1e-5] [--keep DIR] [--json F] [CHECKPOINT ...]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv-tools/bin/python ]; then
  python3 -m venv .venv-tools
fi
.venv-tools/bin/python -c "import onnxruntime, onnx, numpy" 2>/dev/null || .venv-tools/bin/pip install -q "onnxruntime==1.31.1" "onnx==1.23.2" "numpy==2.4.6"
cargo build --release -q -p hilo-cli
target="${CARGO_TARGET_DIR:-target}"
exec .venv-tools/bin/python tools/onnx_check.py --hilo "$target/release/hilo" "$@"
