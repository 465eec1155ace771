#!/usr/bin/env bash
# The paper's shapes at 1 mm with the other seeds of the shipped recipe (3 x 256, half of the training goals workspace-uniform,
# 100k steps; grid experiments/workspace_goals_100k.yaml, seeds 2 and 3; seed 1 is the shipped policy, whose figures are in
# ../release_2026-12-22/): the spread over seeds of "every waypoint reached". Not used to choose a policy.
#   bash docs/precision/tracking/seeds_2026-12-22/run.sh   (from the repository root, after source scripts/env.sh)
set -euo pipefail
D=docs/precision/tracking/seeds_2026-12-22
C=docs/results/workspace_goals_100k/cells
declare -A CELLS=([paper2-seed2]=paper2-type4-exponential-seed2-1b3cf4c1 [paper2-seed3]=paper2-type4-exponential-seed3-e5925f5c
                  [paper3-seed2]=paper3-type4-exponential-seed2-f63c6118 [paper3-seed3]=paper3-type4-exponential-seed3-372c4725
                  [paper4-seed2]=paper4-type4-exponential-seed2-005e4f59 [paper4-seed3]=paper4-type4-exponential-seed3-0b3ad2bc)
for key in paper3-seed2 paper3-seed3 paper2-seed2 paper2-seed3 paper4-seed2 paper4-seed3; do
  tubes=${key%-seed*}
  for controller in policy policy+fine; do
    python -m ctr_policy.track_shapes --tubes "$tubes" --policy "$C/${CELLS[$key]}/policy.pt" --controller "$controller" --tolerance-mm 1 \
      --out "$D/${key#*-}"
  done
done
