#!/usr/bin/env bash
# 1 kHz loop, nodes without (before: commit b8b7448, exported to /tmp/perf_before) and with gc.freeze
# in ctr_sim.executors.spin_node (after: this commit's tree, /tmp/perf_after), alternating, 10 s each, events
# executor, 3 tubes. The day's training runs are stopped (SIGSTOP) around each run by the caller.
#   git archive <before> ros2_ws/src | tar -x -C /tmp/perf_before; git archive <after> ros2_ws/src | tar -x -C /tmp/perf_after
#   bash docs/bench_runs/2026-12-22/run_gc_freeze.sh   (after source scripts/env.sh)
set -euo pipefail
out=docs/bench_runs/2026-12-22
for i in 1 2 3; do
  for which in before after; do
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --node-source /tmp/perf_$which \
      --json "$out/loop_${which}_$i.json" > "$out/loop_${which}_$i.txt" 2>&1
    tail -4 "$out/loop_${which}_$i.txt"
  done
done
