#!/usr/bin/env bash
# Python step overhead of hilo's VectorEnv against the same step in Rust (issue 18).
# Builds the release wheel of crates/hilo-py into .venv-py and runs tools/python_overhead.py.
# Usage: tools/python_overhead.sh [--task cajun] [--num-envs 1024] [--json]
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/python_package.sh --no-tests
.venv-py/bin/python tools/python_overhead.py "$@"
