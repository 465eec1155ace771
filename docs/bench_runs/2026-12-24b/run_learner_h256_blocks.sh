#!/usr/bin/env bash
# The learner update against a bare torch update at the shipped sizes and recipe (as docs/bench_runs/2026-12-22c/run_learner_h256.sh:
# 3 x 256, twin critics, TD3 smoothing and delay 2, actor weight averaging 0.0002, action L2 0.1; 3 tubes; CPU clock), five runs,
# each as 30 alternating pairs of 0.3 s blocks (--blocks 30): the ratio is the median of the pairs' ratios.
#   source scripts/env.sh && bash docs/bench_runs/2026-12-24b/run_learner_h256_blocks.sh
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=${OUT:-docs/bench_runs/2026-12-24b}  # OUT=dir for another folder
for i in 1 2 3 4 5; do
  python benchmarks/bench_learner.py --seconds 9 --blocks 30 --clock cpu --twin-critics --td3 --tubes 3 --hidden 256,256,256 \
    --policy-average-tau 0.0002 --action-l2 0.1 > "$out/learner_h256_blocks_$i.txt" 2>&1
  echo "run $i: $(grep 'time ratio' "$out/learner_h256_blocks_$i.txt")"
done
