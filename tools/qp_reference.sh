#!/usr/bin/env bash
# Times DAQP, proxsuite (dense), OSQP and Clarabel on the MPC and GRF QPs that
# `hilo bench control --dump-qp DIR` writes, beside hilo's own solve times from the same run,
# and checks that every solver reaches hilo's optimum (objective, x, KKT residual).
# Installs the pinned solvers into .venv-tools (only those missing), builds hilo, runs
# qp_reference.py. Usage: tools/qp_reference.sh [--json out.json] [--budget 1.0] [--dump-dir DIR]
set -euo pipefail
cd "$(dirname "$0")/.."
if [ ! -x .venv-tools/bin/python ]; then
  python3 -m venv .venv-tools
fi
pins=("daqp==0.11.0" "proxsuite==0.8.0" "osqp==1.1.3" "clarabel==0.11.1" "numpy==2.4.6" "scipy==1.17.1")
missing=()
for pin in "${pins[@]}"; do
  name=${pin%%==*}
  want=${pin##*==}
  have=$(.venv-tools/bin/python -c "from importlib.metadata import version; print(version('$name'))" 2>/dev/null || true)
  [ "$have" = "$want" ] || missing+=("$pin")
done
if [ ${#missing[@]} -gt 0 ]; then
  .venv-tools/bin/pip install -q "${missing[@]}"
fi
cargo build --release -q -p hilo-cli
exec .venv-tools/bin/python tools/qp_reference.py --hilo target/release/hilo "$@"
