#!/usr/bin/env bash
# Policy inference per path with the compiled one-sample kernel (ctr_policy.deploy.mlp_kernel, numba 0.61.2) beside
# the NumPy calls it replaces, three passes, shipped policies. The machine's training processes, if any, are stopped
# for the run (benchmarks/paused.sh).
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22/run_inference_compiled.sh          (2 and 3 tubes 3 x 256, 4 tubes 3 x 128 then:
#                                                                                              inference_compiled_N.*)
#   source scripts/env.sh && bash docs/bench_runs/2026-12-22/run_inference_compiled.sh paper4   (the 4-tube 3 x 256 policy shipped later
#                                                                                              that day: inference_compiled_paper4_N.*)
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=docs/bench_runs/2026-12-22
tubes=${1:-}  # bench_inference.py's --tubes (comma-separated); empty: its default, every tube set
name=inference_compiled${tubes:+_${tubes//,/_}}
pattern="^paper|compiled|NumPy calls\)"
[ -n "$tubes" ] && pattern="$pattern|torch eager  |control step, numpy policy"
for pass in 1 2 3; do
  python -u benchmarks/bench_inference.py ${tubes:+--tubes "$tubes"} --calls 10000 --repeats 5 --json "$out/${name}_$pass.json" > "$out/${name}_$pass.txt"
  grep -E "$pattern" "$out/${name}_$pass.txt"
done
