#!/usr/bin/env bash
# #14's learning-curve benchmark: seed 3 at 150k and 300k, 2 tubes, held-out seed 7, 1000 goals (the goals of run.sh);
# thirteenth session, 2026-12-24, beside run_seed2_300k_sb3.sh. Both SB3 peers in one run each, evaluated at
# 50k / 100k / 150k / 300k (50k and 100k repeat run_seed3_sb3.sh's figures: the runs are deterministic); ours
# in one run per budget (150k, then 300k), so that its schedules follow that budget. All at nice 19;
# benchmarks/paused.sh stops them during the session's timing runs. From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --eval-goals 1000 --eval-seed 7 --seeds 3"
R="--ours target_policy_noise=0.2 --ours policy_delay=2 --ours policy_average_tau=0.0002 --ours action_l2=0.1"
for learner in td3 ddpg; do
  ( nice -n 19 python -u benchmarks/sample_efficiency.py $B --budgets 50000,100000,150000,300000 --learners sb3-$learner \
      --json $O/sb3_${learner}_paper2_seed3_300k.json > $O/sb3_${learner}_paper2_seed3_300k.log 2>&1 ) &
done
( for budget in 150000 300000; do
    nice -n 19 python -u benchmarks/sample_efficiency.py $B --budgets $budget --learners ours $R \
      --json $O/ours_recipe_paper2_seed3_$budget.json > $O/ours_recipe_paper2_seed3_$budget.log 2>&1
  done ) &
wait
