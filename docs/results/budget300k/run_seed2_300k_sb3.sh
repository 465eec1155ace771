#!/usr/bin/env bash
# #14's learning-curve benchmark: both SB3 peers on seed 2 to 300k, 2 tubes, held-out seed 7, 1000 goals (the goals of
# run.sh); thirteenth session, 2026-12-24. The eleventh and twelfth sessions stopped these runs at 150k (DDPG) and 50k (TD3)
# for lack of CPU; the runs are deterministic, so the earlier budgets' figures come out again. One run per core, nice 19;
# benchmarks/paused.sh stops them during the session's timing runs. From the repository root, after source scripts/env.sh:
set -euo pipefail
O=docs/results/budget300k
B="--tubes paper2 --eval-goals 1000 --eval-seed 7 --seeds 2 --budgets 50000,100000,150000,300000"
for learner in td3 ddpg; do
  ( nice -n 19 python -u benchmarks/sample_efficiency.py $B --learners sb3-$learner --json $O/sb3_${learner}_paper2_seed2.json > $O/sb3_${learner}_paper2_seed2.log 2>&1 ) &
done
wait
