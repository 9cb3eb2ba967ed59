#!/usr/bin/env bash
# Installs Pinocchio (pip package `pin`) into .venv-tools and runs pinocchio_reference.py.
# Usage: tools/pinocchio_reference.sh [--bench] [--no-fixture] [--robots go1,a1]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv-tools/bin/python ]; then
  python3 -m venv .venv-tools
fi
.venv-tools/bin/python -c "import pinocchio" 2>/dev/null || .venv-tools/bin/pip install -q "pin==4.1.0"
cargo build --release -q -p hilo-cli
exec .venv-tools/bin/python tools/pinocchio_reference.py "$@"
