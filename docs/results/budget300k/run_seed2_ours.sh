#!/usr/bin/env bash
# Our recipe on seed 2 at 50k and 100k (one run per budget), run beside the SB3 runs of run_seed2.sh (whose own loop for our
# learner was not reached in the session: the SB3 runs were stopped after their 100k evaluation). 2 tubes, held-out seed 7, 1000 goals.
# From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --seeds 2 --eval-goals 1000 --eval-seed 7"
R="--ours target_policy_noise=0.2 --ours policy_delay=2 --ours policy_average_tau=0.0002 --ours action_l2=0.1"
for budget in 50000 100000; do
  python -u benchmarks/sample_efficiency.py $B --budgets $budget --learners ours $R --json $O/ours_recipe_paper2_seed2_$budget.json > $O/ours_recipe_paper2_seed2_$budget.log 2>&1
done
