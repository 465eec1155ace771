#!/usr/bin/env bash
# The 4-tube candidate (workspace_goals_100k, block ws05_128, seed 1: 3 x 128, half of the training goals workspace-uniform,
# 100k steps; policy sha256 1df0b6c0206a85915a9f1f5dd339a887e6c741d8eb16f4016cafa51df549adae), measured as the shipped policies are, and not shipped (docs/precision.md).
# The files here were written while the candidate was copied over ros2_ws/src/ctr_policy/policies/paper4.pt, so their
# "policy" field names that path; this script names the cell's file instead. From the repository root, after source scripts/env.sh:
set -euo pipefail
C=docs/results/workspace_goals_100k/paper4_candidate
P=docs/results/workspace_goals_100k/cells/paper4-type4-exponential-seed1-09992f13/policy.pt
for seed in 11 13; do
  POLICIES=$P OUT=$C/precision CONTROLLERS="policy policy+fine" bash benchmarks/precision_runs.sh $seed 1000 paper4
done
python -m ctr_policy.robustness --tubes paper4 --policy $P --controllers policy jacobian policy+fine --goals 50 --seed 11 --one-tube-scales --tip-noise-mm 0.25 0.5 --delays 1 --stop-window 5 --dwell-steps 3 --out $C/robustness
for controller in policy policy+fine; do
  python -m ctr_policy.track_shapes --tubes paper4 --policy $P --controller $controller --tolerance-mm 1 --out $C/tracking_1mm
  python -m ctr_policy.track_shapes --tubes paper4 --policy $P --controller $controller --tolerance-mm 0.1 --out $C/tracking_0.1mm
done
