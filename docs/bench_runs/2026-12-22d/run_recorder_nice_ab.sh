#!/usr/bin/env bash
# 1 kHz loop on robot_state, the recording process at nice 0 against nice 10 (the nodes at 0 in both), four pairs in
# ABBA order, 10 s each, events executor, 3 tubes; the session's training runs paused.
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22d/run_recorder_nice_ab.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22d
for i in 1 2 3 4; do
  order="0 10"; [ $((i % 2)) -eq 0 ] && order="10 0"
  for n in $order; do
    f="$out/loop_recnice${n}_$i"
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic robot_state --recorder-nice $n --json "$f.json" > "$f.txt" 2>&1
    echo "nice $n $i: $(sed -n 2p "$f.txt") | $(sed -n 3p "$f.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1) | $(grep -o 'CPU per command.*' "$f.txt")"
  done
done
