#!/usr/bin/env bash
# 1 kHz loop A/B: the nodes of commit 644c636 (sim_node builds the backbone and markers at backbone_rate_hz whether or not
# anyone listens: 2-4.5 ms of its single thread per tick) against this checkout's (skipped without a subscriber, and
# cheaper with one), alternating, 10 s per run, events executor, 3 tubes, plus this checkout with a display's
# subscriptions (--display). The machine's training processes, if any, are stopped for the runs (benchmarks/paused.sh).
#   git archive 644c636 ros2_ws/src | tar -x -C /tmp/ab_head
#   source scripts/env.sh && export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
#   bash docs/bench_runs/2026-12-22c/run_loop_lazy_display.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22c
before=${BEFORE:-/tmp/ab_head}
for i in ${RUNS:-1 2 3}; do
  for which in before after after_display; do
    f="$out/loop_${which}_$i"
    case $which in
      before) extra=(--node-source "$before") ;;
      after) extra=() ;;
      after_display) extra=(--display) ;;
    esac
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events "${extra[@]}" --json "$f.json" > "$f.txt" 2>&1
    echo "$which, run $i: $(sed -n 2p "$f.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1) | $(grep -o 'CPU per command.*' "$f.txt")"
  done
done
