#!/usr/bin/env bash
# #14's learning-curve benchmark at the budgets not run before for SB3 (150k, 300k), 2 tubes, seed 1, held-out seed 7, 1000 goals.
# SB3 DDPG + HER (Table 2) in one run evaluated at 50k / 100k / 150k / 300k; ours (the 3 x 128 recipe, schedules following
# each run's own budget) as one run per budget. From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --seeds 1 --eval-goals 1000 --eval-seed 7"
R="--ours target_policy_noise=0.2 --ours policy_delay=2 --ours policy_average_tau=0.0002 --ours action_l2=0.1"
python -u benchmarks/sample_efficiency.py $B --budgets 50000,100000,150000,300000 --learners sb3-ddpg --json $O/sb3_ddpg_paper2_seed1.json > $O/sb3_ddpg_paper2_seed1.log 2>&1 &
for budget in 150000 300000; do
  python -u benchmarks/sample_efficiency.py $B --budgets $budget --learners ours $R --json $O/ours_recipe_paper2_seed1_$budget.json > $O/ours_recipe_paper2_seed1_$budget.log 2>&1
done
wait
