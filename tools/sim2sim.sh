#!/usr/bin/env bash
# Sim-to-sim: hilo's controller in hilo-sim and in MuJoCo (tools/sim2sim.py). Builds the hilo
# wheel into .venv-py (tools/python_package.sh) and installs MuJoCo from PyPI into it.
# Usage: tools/sim2sim.sh [walk|policies|all] [--cases "go1 slow-trot 1.0"] [--seconds 10] [--with-gait] [--json out.json]
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/python_package.sh --no-tests

.venv-py/bin/python tools/sim2sim.py "$@"
