#!/usr/bin/env bash
# 1 kHz loop, policy_node's state_topic joint_states (joint_states + tip_pose) against robot_state (one message per state),
# alternating, 10 s each, events executor, 3 tubes, no display; the session's training runs paused (benchmarks/paused.sh).
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22d/run_state_topic_ab.sh      (RUNS="4 5" for more pairs)
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22d
for i in ${RUNS:-1 2 3}; do
  for topic in joint_states robot_state; do
    f="$out/loop_${topic}_$i"
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic $topic --json "$f.json" > "$f.txt" 2>&1
    echo "$topic $i: $(sed -n 2p "$f.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1) | $(grep -o 'CPU per command.*' "$f.txt")"
  done
done
