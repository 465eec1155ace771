#!/usr/bin/env bash
# 1 kHz loop with this checkout's nodes, three runs of 10 s, events executor, 3 tubes, no display; training paused.
#   source scripts/env.sh && export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
#   bash docs/bench_runs/2026-12-22c/run_loop_final.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=${OUT:-docs/bench_runs/2026-12-22c}  # OUT: another folder for a rerun
python benchmarks/bench_node_callbacks.py --tubes paper3 --cycles 2000 --repeats 3 2>&1 | grep -v "\[INFO\]\|\[WARN\]" > "$out/final_callbacks.txt"
echo "in-process cycle: $(tail -1 "$out/final_callbacks.txt")"
for i in 1 2 3; do
  f="$out/loop_final_$i"
  python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --json "$f.json" > "$f.txt" 2>&1
  echo "run $i: $(sed -n 2p "$f.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1) | $(grep -o 'CPU per command.*' "$f.txt")"
done
