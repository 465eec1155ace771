#!/usr/bin/env bash
# sim_node's display tick, the nodes of 644c636 against this checkout's, alternating, twice; training paused for the runs.
#   git archive 644c636 ros2_ws/src | tar -x -C /tmp/ab_head;  source scripts/env.sh;  bash docs/bench_runs/2026-12-22c/run_sim_display.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22c
base=$PYTHONPATH
for i in 1 2; do
  for which in before after; do
    if [ $which = before ]; then src=${BEFORE:-/tmp/ab_head}; else src=$PWD; fi
    PYTHONPATH=$src/ros2_ws/src/ctr_sim:$src/ros2_ws/src/ctr_policy:$base python benchmarks/bench_sim_display.py --json "$out/sim_display_${which}_$i.json" 2>&1 \
      | grep -v "\[INFO\]" | tee "$out/sim_display_${which}_$i.txt"
  done
done
