#!/usr/bin/env bash
# docs/robustness.md's tables for the policies shipped from 2026-12-22 (2 and 3 tubes), the same commands as for
# the earlier ones with the policy named (an installed workspace built before the change would still hold the old files).
#   bash docs/robustness/release_2026-12-22/run.sh   (from the repository root, after source scripts/env.sh)
set -euo pipefail
R=docs/robustness/release_2026-12-22
P=ros2_ws/src/ctr_policy/policies
python -m ctr_policy.robustness --tubes paper2 --policy $P/paper2.pt --controllers policy jacobian policy+fine --goals 100 --seed 11 --stop-window 5 --dwell-steps 3 --out $R
# 3 and 4 tubes: since the tenth session of 2026-12-22 (docs/results/fine_base_order/rerun.sh) the committed files are of
# the full grid at 100 goals, as for 2 tubes (before: 50 goals, reduced grid: --goals 50 --one-tube-scales --tip-noise-mm 0.25 0.5 --delays 1)
python -m ctr_policy.robustness --tubes paper3 --policy $P/paper3.pt --controllers policy jacobian policy+fine --goals 100 --seed 11 --stop-window 5 --dwell-steps 3 --out $R
python -m ctr_policy.robustness --tubes paper4 --policy $P/paper4.pt --controllers policy jacobian policy+fine --goals 100 --seed 11 --stop-window 5 --dwell-steps 3 --out $R
