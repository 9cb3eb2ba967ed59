#!/usr/bin/env bash
# Instructions per MuJoCo step (callgrind, load-independent) on the bench scenarios, the same
# scenarios and option sets as tools/mujoco_compare.py, for comparison with tools/callgrind_sim.sh:
# (Ir(B steps) - Ir(A steps)) / (B - A), which cancels Python start-up and model compilation.
# Usage: tools/callgrind_mujoco.sh [scenario ...]   (default: stand trot pronk trot_rough;
#        env SETS="exported menagerie elliptic_condim3 exported_loose", A=1000, B=3000)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "callgrind_mujoco: valgrind is not installed" >&2; exit 1; }
[ -x .venv-tools/bin/python ] || python3 -m venv .venv-tools
.venv-tools/bin/python -c "import mujoco" 2>/dev/null || .venv-tools/bin/pip install -q "mujoco==4.0.1"
cargo build --release -q -p hilo-cli
cargo build --release -q -p hilo-sim --example mujoco_scenarios
export TMPDIR="$(mktemp -d)"
a="${A:-1000}"; b="${B:-3000}"
scenarios=("$@"); [ ${#scenarios[@]} -eq 0 ] && scenarios=(stand trot pronk trot_rough)
ir() { valgrind --tool=callgrind --callgrind-out-file=/dev/null .venv-tools/bin/python tools/mujoco_steps.py "$1" "$2" "$3" 2>&1 >/dev/null | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'; }
for s in "${scenarios[@]}"; do
  for o in ${SETS:-exported menagerie elliptic_condim3 exported_loose}; do
    ia=$(ir "$s" "$o" "$a"); ib=$(ir "$s" "$o" "$b")
    echo "$s $o $(( (ib - ia) / (b - a) )) instructions/step"
  done
done
