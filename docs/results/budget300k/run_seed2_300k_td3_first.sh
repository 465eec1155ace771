#!/usr/bin/env bash
# #14's learning-curve benchmark, seed 2 to 300k, 2 tubes, held-out seed 7, 1000 goals (the goals of run.sh); twelfth session,
# 2026-12-22. The eleventh session's run_seed2_300k.sh was stopped after 150k; this reruns it in the order of what is least known:
# chain 1 SB3 TD3 + HER (one run evaluated at 50k / 100k / 150k / 300k; the fastest-improving SB3 peer on this seed);
# chain 2 our recipe at 300k (one run, schedules following that budget), our recipe on seed 3 at 50k, then SB3 DDPG + HER.
# Both chains at nice 19; benchmarks/paused.sh stops them during the session's timing runs. In the twelfth session chain 1
# got so little CPU (the session's loop benchmarks paused it, and the machine ran slowly) that it had reached only 50k after
# an hour (2.7 %, as before: deterministic); it was stopped at 15:57 so that chain 2's runs could finish. From the repository
# root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --eval-goals 1000 --eval-seed 7"
R="--ours target_policy_noise=0.2 --ours policy_delay=2 --ours policy_average_tau=0.0002 --ours action_l2=0.1"
( nice -n 19 python -u benchmarks/sample_efficiency.py $B --seeds 2 --budgets 50000,100000,150000,300000 --learners sb3-td3 --json $O/sb3_td3_paper2_seed2.json > $O/sb3_td3_paper2_seed2.log 2>&1 ) &
( nice -n 19 python -u benchmarks/sample_efficiency.py $B --seeds 2 --budgets 300000 --learners ours $R --json $O/ours_recipe_paper2_seed2_300000.json > $O/ours_recipe_paper2_seed2_300000.log 2>&1
  nice -n 19 python -u benchmarks/sample_efficiency.py $B --seeds 3 --budgets 50000 --learners ours $R --json $O/ours_recipe_paper2_seed3_50000.json > $O/ours_recipe_paper2_seed3_50000.log 2>&1
  nice -n 19 python -u benchmarks/sample_efficiency.py $B --seeds 2 --budgets 50000,100000,150000,300000 --learners sb3-ddpg --json $O/sb3_ddpg_paper2_seed2.json > $O/sb3_ddpg_paper2_seed2.log 2>&1 ) &
wait
