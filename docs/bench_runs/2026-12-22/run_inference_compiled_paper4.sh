#!/usr/bin/env bash
# The same as run_inference_compiled.sh for the 4-tube policy shipped later on 2026-12-22 (3 x 256), three passes; the grid's
# training processes, if any, are stopped (SIGSTOP) for the run.
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22/run_inference_compiled_paper4.sh
set -euo pipefail
out=docs/bench_runs/2026-12-22
pids=$(pgrep -f "ctr_policy.learning.train|ctr_policy.evaluate|ctr_policy.robustness" || true)
[ -n "$pids" ] && kill -STOP $pids
trap '[ -n "$pids" ] && kill -CONT $pids' EXIT
for pass in 1 2 3; do
  python -u benchmarks/bench_inference.py --tubes paper4 --calls 10000 --repeats 5 --json "$out/inference_compiled_paper4_$pass.json" > "$out/inference_compiled_paper4_$pass.txt"
  grep -E "^paper|compiled|NumPy calls\)|torch eager  |control step, numpy policy" "$out/inference_compiled_paper4_$pass.txt"
done
