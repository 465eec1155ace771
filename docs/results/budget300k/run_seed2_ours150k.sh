#!/usr/bin/env bash
# Our recipe (3 x 128) on seed 2 at 150k, one run whose schedules follow that budget, 2 tubes, held-out seed 7, 1000 goals;
# run beside the SB3 runs of run_seed2_300k.sh (eleventh session, 2026-12-22). From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --seeds 2 --eval-goals 1000 --eval-seed 7"
R="--ours target_policy_noise=0.2 --ours policy_delay=2 --ours policy_average_tau=0.0002 --ours action_l2=0.1"
python -u benchmarks/sample_efficiency.py $B --budgets 150000 --learners ours $R --json $O/ours_recipe_paper2_seed2_150000.json > $O/ours_recipe_paper2_seed2_150000.log 2>&1
