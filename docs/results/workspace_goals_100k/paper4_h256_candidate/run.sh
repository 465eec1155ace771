#!/usr/bin/env bash
# The 4-tube candidate at 3 x 256 (workspace_goals_100k, block ws05_4t, seed 1: half of the training goals
# workspace-uniform, 100k steps; policy sha256 a10ee1da4bf8f26faa9e6918ba871cb69b2f682cf0f986e6fbf943eb22a88a1c), measured as
# the shipped policies are: precision on seeds 11 and 13 (1000 goals; the Jacobian rows are the policy-free ones of
# docs/precision/), robustness (50 goals, seed 11), the paper's shapes at 1 and 0.1 mm.
#   bash docs/results/workspace_goals_100k/paper4_h256_candidate/run.sh   (from the repository root, after source scripts/env.sh)
set -euo pipefail
C=docs/results/workspace_goals_100k/paper4_h256_candidate
P=docs/results/workspace_goals_100k/cells/paper4-type4-exponential-seed1-1ef7ba4d/policy.pt
for seed in 11 13; do
  POLICIES=$P OUT=$C/precision CONTROLLERS="policy policy+fine" bash benchmarks/precision_runs.sh $seed 1000 paper4
done
for controller in policy policy+fine; do
  python -m ctr_policy.track_shapes --tubes paper4 --policy $P --controller $controller --tolerance-mm 1 --out $C/tracking_1mm
  python -m ctr_policy.track_shapes --tubes paper4 --policy $P --controller $controller --tolerance-mm 0.1 --out $C/tracking_0.1mm
done
python -m ctr_policy.robustness --tubes paper4 --policy $P --controllers policy jacobian policy+fine --goals 50 --seed 11 --one-tube-scales --tip-noise-mm 0.25 0.5 --delays 1 --stop-window 5 --dwell-steps 3 --out $C/robustness
