#!/usr/bin/env bash
# Builds the `hilo` Python package (crates/hilo-py) as a release abi3 wheel, installs it into
# .venv-py with its test dependencies, and runs its pytest suite (called by .ci/run).
# Usage: tools/python_package.sh [--no-tests] [pytest args...]
set -euo pipefail
cd "$(dirname "$0")/.."
tests=1
if [[ "${1:-}" == "--no-tests" ]]; then tests=0; shift; fi
py=${PYTHON:-python3}
[[ -x .venv-py/bin/python ]] || "$py" -m venv .venv-py
.venv-py/bin/pip install -q --upgrade pip >/dev/null
.venv-py/bin/pip install -q "maturin>=1.7,<2" "gymnasium>=1.0" "numpy>=1.21" "pytest>=7" "mujoco>=4.2" "ray>=2.9"
rm -rf target/wheels/hilo-*.whl
.venv-py/bin/maturin build --release -q -m crates/hilo-py/Cargo.toml -o target/wheels
.venv-py/bin/pip install -q --force-reinstall --no-deps target/wheels/hilo-*.whl
if [[ $tests == 1 ]]; then
  # from the repo root, so `import hilo` is the installed wheel, not the source folder
  .venv-py/bin/python -m pytest -q crates/hilo-py/tests "$@"
fi
