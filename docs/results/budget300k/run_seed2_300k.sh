#!/usr/bin/env bash
# #14's learning-curve benchmark, seed 2 at every budget (50k / 100k / 150k / 300k), 2 tubes, held-out seed 7, 1000 goals
# (the goals of run.sh). Two chains on the two cores, at nice 19: SB3 DDPG + HER (Table 2) then our recipe at 150k;
# SB3 TD3 + HER then our recipe at 300k (ours: one run per budget, so that its schedules follow that budget; its 50k / 100k
# runs are run_seed2_ours.sh's). Started 2026-12-22, eleventh session. In that session the two chains' shells were killed
# at 12:25, before the SB3 runs ended, so our runs never started (our 150k run was run_seed2_ours150k.sh, beside the SB3 runs), and the SB3
# runs were stopped by hand after their 150k evaluation (figures in the logs, no JSON). From the repository root, after
# source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --seeds 2 --eval-goals 1000 --eval-seed 7"
R="--ours target_policy_noise=0.2 --ours policy_delay=2 --ours policy_average_tau=0.0002 --ours action_l2=0.1"
( python -u benchmarks/sample_efficiency.py $B --budgets 50000,100000,150000,300000 --learners sb3-ddpg --json $O/sb3_ddpg_paper2_seed2.json > $O/sb3_ddpg_paper2_seed2.log 2>&1
  python -u benchmarks/sample_efficiency.py $B --budgets 150000 --learners ours $R --json $O/ours_recipe_paper2_seed2_150000.json > $O/ours_recipe_paper2_seed2_150000.log 2>&1 ) &
( python -u benchmarks/sample_efficiency.py $B --budgets 50000,100000,150000,300000 --learners sb3-td3 --json $O/sb3_td3_paper2_seed2.json > $O/sb3_td3_paper2_seed2.log 2>&1
  python -u benchmarks/sample_efficiency.py $B --budgets 300000 --learners ours $R --json $O/ours_recipe_paper2_seed2_300000.json > $O/ours_recipe_paper2_seed2_300000.log 2>&1 ) &
wait
