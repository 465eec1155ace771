#!/usr/bin/env bash
# #14's learning-curve benchmark, SB3 TD3 + HER at the budgets not run before (150k, 300k): one run evaluated at
# 50k / 100k / 150k / 300k; 2 tubes, seed 1, held-out seed 7, 1000 goals (the same goals as run.sh).
# From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
python -u benchmarks/sample_efficiency.py --tubes paper2 --seeds 1 --eval-goals 1000 --eval-seed 7 \
  --budgets 50000,100000,150000,300000 --learners sb3-td3 --json $O/sb3_td3_paper2_seed1.json > $O/sb3_td3_paper2_seed1.log 2>&1
