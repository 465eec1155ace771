#!/usr/bin/env bash
# #14's learning-curve benchmark, a third seed (3) of both SB3 peers at 50k / 100k (one run each, evaluated at both budgets),
# 2 tubes, held-out seed 7, 1000 goals (the goals of run.sh). Ours on seed 3 at 100k is the budget100k grid's recipe cell
# (docs/results/budget100k, block recipe, seed 3; the same recipe, budget-following schedules and held-out goals).
# Run 2026-12-22, eleventh session, on the idle machine after the final CI. From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --seeds 3 --eval-goals 1000 --eval-seed 7 --budgets 50000,100000"
python -u benchmarks/sample_efficiency.py $B --learners sb3-ddpg --json $O/sb3_ddpg_paper2_seed3.json > $O/sb3_ddpg_paper2_seed3.log 2>&1 &
python -u benchmarks/sample_efficiency.py $B --learners sb3-td3 --json $O/sb3_td3_paper2_seed3.json > $O/sb3_td3_paper2_seed3.log 2>&1 &
wait
