#!/usr/bin/env bash
# Installs MuJoCo (pip package `mujoco`) into .venv-tools, builds the hilo binaries it needs
# (hilo CLI for `export mjcf`, hilo-sim examples) and runs mujoco_compare.py.
# Usage: tools/mujoco_compare.sh [--dt 0.002] [--steps 20000] [--json out.json] [--scenarios ...] [--repeats N] [--baseline BIN]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv-tools/bin/python ]; then
  python3 -m venv .venv-tools
fi
.venv-tools/bin/python -c "import mujoco" 2>/dev/null || .venv-tools/bin/pip install -q "mujoco==4.0.1"
cargo build --release -q -p hilo-cli
cargo build --release -q -p hilo-sim --example bench_sim --example mujoco_scenarios
exec .venv-tools/bin/python tools/mujoco_compare.py "$@"
