#!/usr/bin/env bash
# Instructions per simulator step (callgrind: load-independent, so before/after comparisons of a
# speed change hold on a shared machine). Runs `bench_sim SCENARIO 1 N` for N = A and B and prints
# (Ir(B) - Ir(A)) / (B - A) per scenario, which cancels start-up, model build and warm-up.
# Usage: tools/callgrind_sim.sh [scenario ...]   (default: stand trot pronk trot_rough; env A=2000 B=4000;
#        BIN=path/to/bench_sim times another build, e.g. an older commit's, without building)
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "callgrind_sim: valgrind is not installed (apt install valgrind)" >&2; exit 1; }
if [ -z "${BIN:-}" ]; then
  cargo build --release -q -p hilo-sim --example bench_sim
fi
bin="${BIN:-${CARGO_TARGET_DIR:-target}/release/examples/bench_sim}"
a="${A:-2000}"; b="${B:-4000}"
scenarios=("$@"); [ ${#scenarios[@]} -eq 0 ] && scenarios=(stand trot pronk trot_rough)
ir() { valgrind --tool=callgrind --callgrind-out-file=/dev/null "$bin" "$1" 1 "$2" 2>&1 >/dev/null | sed -n 's/.*Collected : \([0-9]*\).*/\1/p'; }
for s in "${scenarios[@]}"; do
  ia=$(ir "$s" "$a"); ib=$(ir "$s" "$b")
  echo "$s $(( (ib - ia) / (b - a) )) instructions/step"
done
