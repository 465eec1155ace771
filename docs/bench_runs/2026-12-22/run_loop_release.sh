#!/usr/bin/env bash
# 1 kHz loop with the 3-tube policy shipped from 2026-12-22 (3 x 256), installed nodes of this commit, idle machine
# (no training running), 10 s per run, events executor. bash docs/bench_runs/2026-12-22/run_loop_release.sh (after source scripts/env.sh)
set -euo pipefail
out=docs/bench_runs/2026-12-22
for i in 1 2 3; do
  python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --json "$out/loop_release_$i.json" > "$out/loop_release_$i.txt" 2>&1
  sed -n 2,6p "$out/loop_release_$i.txt"
done
