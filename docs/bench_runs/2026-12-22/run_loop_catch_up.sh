#!/usr/bin/env bash
# 1 kHz loop, policy_node's catch_up_periods 1 (the rule before the parameter) against 20, alternating, 10 s per run,
# events executor, the shipped 3-tube policy, nodes from the source tree on PYTHONPATH. The machine's training
# processes, if any, are stopped for the runs (benchmarks/paused.sh).
#   source scripts/env.sh && export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
#   bash docs/bench_runs/2026-12-22/run_loop_catch_up.sh          (RUNS="4 5 6 7 8": a later series)
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22
for i in ${RUNS:-1 2 3}; do
  for catch_up in 1 20; do
    f="$out/loop_catch_up${catch_up}_$i"
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --policy-param catch_up_periods=$catch_up \
      --json "$f.json" > "$f.txt" 2>&1
    echo "catch_up_periods $catch_up, run $i: $(sed -n 2p "$f.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1) | $(grep -o 'CPU per command.*' "$f.txt")"
  done
done
