#!/usr/bin/env bash
# Policy inference per path with the compiled one-sample kernel (ctr_policy.deploy.mlp_kernel, numba 0.61.2) beside
# the NumPy calls it replaces, three passes, shipped policies (2 and 3 tubes 3 x 256, 4 tubes 3 x 128). The grid's training
# processes, if any, are stopped (SIGSTOP) for the run and continued after it, so the machine is otherwise idle.
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22/run_inference_compiled.sh
set -euo pipefail
out=docs/bench_runs/2026-12-22
pids=$(pgrep -f "ctr_policy.learning.train|ctr_policy.evaluate|ctr_policy.robustness" || true)
[ -n "$pids" ] && kill -STOP $pids
trap '[ -n "$pids" ] && kill -CONT $pids' EXIT
for pass in 1 2 3; do
  python -u benchmarks/bench_inference.py --calls 10000 --repeats 5 --json "$out/inference_compiled_$pass.json" > "$out/inference_compiled_$pass.txt"
  grep -E "^paper|compiled|NumPy calls\)" "$out/inference_compiled_$pass.txt"
done
