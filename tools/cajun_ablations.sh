#!/usr/bin/env bash
# CAJun ablations and the end-to-end baseline (thesis §5.5.5-5.5.6, Fig. 5.9, Table 5.3), one
# command: trains CAJun, CAJun-QP, no-swing, no-gait (1.66 Hz) and E2E with the same iteration
# budget and seed, evaluates each with `hilo eval cajun --json` (with the GRF solver it was
# trained with, and again with the exact QP in the loop), and writes a markdown table.
#
#   tools/cajun_ablations.sh [--gaits "pronk bound"] [--iterations 200] [--seed 1]
#                            [--out runs/ablations] [--table docs/cajun_ablations.md]
#
# Wall clock is measured around each `hilo train` (the machine's other load is not controlled:
# run it on a quiet machine). Final reward = mean of the last 10 iterations' mean return.
set -euo pipefail
cd "$(dirname "$0")/.."
gaits="pronk bound"
iters=200
seed=1
out=runs/ablations
table=docs/cajun_ablations.md
while [ $# -gt 0 ]; do
  case "$1" in
    --gaits) gaits="$2"; shift 2 ;;
    --iterations) iters="$2"; shift 2 ;;
    --seed) seed="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --table) table="$2"; shift 2 ;;
    *) echo "unknown argument $1" >&2; exit 2 ;;
  esac
done
cargo build --release -q -p hilo-cli
hilo=target/release/hilo
# CJ configs/{pronk,bound}_e2e.py: the end-to-end goal is always 1 m
variants=("cajun|" "cajun-qp|--set task.solver=qp" "no-swing|--set task.no_swing_residual=true" "no-gait|--set task.fixed_frequency=1.66" "e2e|--set task.policy=end-to-end --set task.distance_range=[1.0,1.0]")
for gait in $gaits; do
  for v in "${variants[@]}"; do
    name=${v%%|*}
    flags=${v#*|}
    dir="$out/$gait/$name"
    if [ -f "$dir/eval.json" ]; then
      echo "== $gait $name: done ($dir/eval.json)"
      continue
    fi
    rm -rf "$dir"
    mkdir -p "$dir"
    echo "== $gait $name: hilo train cajun --set task.gait=$gait $flags --set train.iterations=$iters"
    t0=$(date +%s.%N)
    # shellcheck disable=SC2086
    "$hilo" train cajun --set task.gait="$gait" --set train.iterations="$iters" --set train.seed="$seed" --out "$dir" $flags > "$dir/train.log" 2>&1
    t1=$(date +%s.%N)
    echo "$t0 $t1" > "$dir/wall.txt"
    "$hilo" eval cajun --checkpoint "$dir" --json --set plots="$dir/eval" > "$dir/eval.json" 2> "$dir/eval.log"
    if [ "$name" != e2e ]; then
      "$hilo" eval cajun --checkpoint "$dir" --set grf=qp --json --set plots="$dir/eval_qp" > "$dir/eval_qp.json" 2>> "$dir/eval.log"
    fi
    tail -1 "$dir/train.log"
  done
done
python3 - "$out" "$table" "$iters" "$seed" $gaits <<'EOF'
import json, sys, pathlib
out, table, iters, seed, gaits = pathlib.Path(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:]
names = ["cajun", "cajun-qp", "no-swing", "no-gait", "e2e"]
lines = ["# CAJun ablations and end-to-end baseline (thesis §5.5.5-5.5.6)", "",
         f"Written by `tools/cajun_ablations.sh --gaits \"{' '.join(gaits)}\" --iterations {iters} --seed {seed}`: every variant "
         f"trained with the cpu preset for {iters} PPO iterations ({int(iters) * 24576 / 1e6:.1f} M policy steps), seed {seed}, one seed "
         "each (the thesis uses 5); evaluated with the GRF solver each was trained with, and again with the exact QP swapped in (E2E has "
         "no GRF solver). Final reward: mean of the "
         "last 10 iterations' mean episode return. Distance: total CoM displacement after 6 jumps at a 1 m command (thesis Table 5.3 "
         "and Fig. 5.9a). Gap: widest gap crossed from at least one of 10 start positions (share of starts at 0.3 / 0.6 m).", "",
         "| gait | variant | final reward | distance 6 × 1 m (m) | jumps | widest gap (m) | gap 0.3 / 0.6 m | distance with QP (m) | train wall clock (s) | wall / CAJun | env steps/s |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
for g in gaits:
    base = None
    for n in names:
        d = out / g / n
        if not (d / "eval.json").exists():
            continue
        rows = [json.loads(l) for l in open(d / "metrics.jsonl")]
        rets = [r["mean_return"] for r in rows[-10:] if r["mean_return"] is not None]
        t0, t1 = map(float, open(d / "wall.txt").read().split())
        wall = t1 - t0
        steps = rows[-1]["total_steps"]
        if n == "cajun":
            base = wall
        e = json.load(open(d / "eval.json"))
        frac = {round(x["width"], 2): x["crossed_fraction"] for x in e["gaps"]}
        ratio = f"{wall / base:.2f}" if base else "-"
        q = d / "eval_qp.json"
        qd = f"{json.load(open(q))['distance_6x1m']:.2f}" if q.exists() else "-"
        lines.append(f"| {g} | {n} | {sum(rets) / max(len(rets), 1):.1f} | {e['distance_6x1m']:.2f} | {e['run_6x1m']['jumps']} | "
                     f"{e['widest_gap']:.1f} | {100 * frac.get(0.3, 0):.0f} % / {100 * frac.get(0.6, 0):.0f} % | {qd} | {wall:.0f} | {ratio} | {steps / wall:.0f} |")
pathlib.Path(table).write_text("\n".join(lines) + "\n")
print("\n".join(lines))
EOF
