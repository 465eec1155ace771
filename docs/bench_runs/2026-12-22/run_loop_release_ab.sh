#!/usr/bin/env bash
# The same loop, alternating the 3-tube policy shipped until 2026-12-22 (3 x 128, docs/training/paper3/policy.pt) and the
# new one (3 x 256), same minutes, to separate the policy's cost from the VM's speed drift.
set -euo pipefail
out=docs/bench_runs/2026-12-22
for i in 1 2; do
  for which in old new; do
    p=ros2_ws/src/ctr_policy/policies/paper3.pt; [ $which = old ] && p=docs/training/paper3/policy.pt
    python benchmarks/bench_control_loop.py --tubes paper3 --policy $p --seconds 10 --executor events --json "$out/loop_ab_${which}_$i.json" > "$out/loop_ab_${which}_$i.txt" 2>&1
    echo "$which $i: $(sed -n 2p "$out/loop_ab_${which}_$i.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$out/loop_ab_${which}_$i.txt" | head -1) | $(grep -o 'CPU per command.*' "$out/loop_ab_${which}_$i.txt")"
  done
done
