#!/usr/bin/env bash
# Both nodes' callbacks of one cycle in-process (no DDS hops), policy_node's state_topic joint_states against robot_state,
# alternating, three pairs; the session's training runs paused.  source scripts/env.sh && bash docs/bench_runs/2026-12-22d/run_callbacks_state_topic.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
for i in 1 2 3; do
  for topic in joint_states robot_state; do
    echo "pair $i, state_topic $topic:"
    python benchmarks/bench_node_callbacks.py --tubes paper3 --cycles 2000 --repeats 3 --state-topic $topic 2>&1 | grep -v "\[INFO\]\|\[WARN\]" | tail -n 3
  done
done
