#!/usr/bin/env bash
# #14's learning-curve benchmark, a second seed (2) at 50k / 100k / 150k: SB3 DDPG + HER (Table 2 values) and SB3 TD3 + HER
# (one run each, evaluated at the three budgets) and our recipe (one run per budget: its schedules follow the budget);
# 2 tubes, held-out seed 7, 1000 goals (the same goals as run.sh). Run at nice 19 beside a CI run (2026-12-22, tenth session).
# In that session the SB3 runs were stopped after their 100k evaluation (so no JSON: the figures are in the logs) and our
# learner's 50k / 100k runs were made by run_seed2_ours.sh instead of this script's last loop.
# From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --seeds 2 --eval-goals 1000 --eval-seed 7"
R="--ours target_policy_noise=0.2 --ours policy_delay=2 --ours policy_average_tau=0.0002 --ours action_l2=0.1"
python -u benchmarks/sample_efficiency.py $B --budgets 50000,100000,150000 --learners sb3-ddpg --json $O/sb3_ddpg_paper2_seed2.json > $O/sb3_ddpg_paper2_seed2.log 2>&1 &
python -u benchmarks/sample_efficiency.py $B --budgets 50000,100000,150000 --learners sb3-td3 --json $O/sb3_td3_paper2_seed2.json > $O/sb3_td3_paper2_seed2.log 2>&1 &
wait
for budget in 50000 100000 150000; do
  python -u benchmarks/sample_efficiency.py $B --budgets $budget --learners ours $R --json $O/ours_recipe_paper2_seed2_$budget.json > $O/ours_recipe_paper2_seed2_$budget.log 2>&1
done
