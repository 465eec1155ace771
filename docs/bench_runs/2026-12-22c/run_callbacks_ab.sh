#!/usr/bin/env bash
# Both nodes' callbacks of one control cycle, in-process (benchmarks/bench_node_callbacks.py), the nodes of 644c636 against
# this checkout's, alternating, three pairs; training paused for the runs.
#   git archive 644c636 ros2_ws/src | tar -x -C /tmp/ab_head;  source scripts/env.sh;  bash docs/bench_runs/2026-12-22c/run_callbacks_ab.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22c
base=$PYTHONPATH
for i in 1 2 3; do
  for which in before after; do
    if [ $which = before ]; then src=${BEFORE:-/tmp/ab_head}; else src=$PWD; fi
    PYTHONPATH=$src/ros2_ws/src/ctr_policy:$src/ros2_ws/src/ctr_sim:$base python benchmarks/bench_node_callbacks.py --tubes paper3 --cycles 2000 --repeats 3 \
      2>&1 | grep -v "\[INFO\]\|\[WARN\]" > "$out/callbacks_${which}_$i.txt"
    echo "$which $i: $(tr '\n' ' ' < "$out/callbacks_${which}_$i.txt" | grep -o 'policy_node.*')"
  done
done
