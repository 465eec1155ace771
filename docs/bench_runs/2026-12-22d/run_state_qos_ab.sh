#!/usr/bin/env bash
# 1 kHz loop on robot_state, sim_node's state_qos reliable (default) against sensor_data (best effort), six pairs in
# ABBA order (the machine's speed drifts), 6 s each, events executor, 3 tubes; the session's training runs paused.
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22d/run_state_qos_ab.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22d
for i in 1 2 3 4 5 6; do
  order="reliable sensor_data"; [ $((i % 2)) -eq 0 ] && order="sensor_data reliable"
  for q in $order; do
    f="$out/loop_qos_${q}_$i"
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 6 --executor events --state-topic robot_state --sim-param state_qos=$q --json "$f.json" > "$f.txt" 2>&1
    echo "$q $i: $(sed -n 2p "$f.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1) | $(grep -o 'CPU per command.*' "$f.txt")"
  done
done
