#!/usr/bin/env bash
# 1 kHz loop with the compiled inference kernel (ctr_policy.deploy.mlp_kernel) in policy_node, the shipped 3-tube policy
# (3 x 256), installed nodes of this commit (bash scripts/setup.sh first), 10 s per run, events executor. The machine's
# training processes, if any, are stopped for the runs (benchmarks/paused.sh).
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22/run_loop_compiled.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22
for i in 1 2 3; do
  python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --json "$out/loop_compiled_$i.json" > "$out/loop_compiled_$i.txt" 2>&1
  sed -n 2,6p "$out/loop_compiled_$i.txt"
done
