#!/usr/bin/env bash
# The paper's shapes with the policies shipped from 2026-12-22 (2 and 3 tubes, and 4 tubes from the second release of that day: 3 x 256,
# half of the training goals workspace-uniform, 100k steps, seed 1; the paper4 files were written by
# docs/results/workspace_goals_100k/paper4_h256_candidate/run.sh from the cell's policy.pt, the same bytes as policies/paper4.pt): at 1 mm (docs/precision.md, "Paper shapes") and at 0.1 mm (docs/RESULTS.md, Table 3).
#   bash docs/precision/tracking/release_2026-12-22/run.sh   (from the repository root, after source scripts/env.sh)
set -euo pipefail
for tubes in paper2 paper3 paper4; do
  for controller in policy policy+fine; do
    python -m ctr_policy.track_shapes --tubes "$tubes" --policy "ros2_ws/src/ctr_policy/policies/$tubes.pt" --controller "$controller" --tolerance-mm 1 --out docs/precision/tracking/release_2026-12-22
    python -m ctr_policy.track_shapes --tubes "$tubes" --policy "ros2_ws/src/ctr_policy/policies/$tubes.pt" --controller "$controller" --tolerance-mm 0.1 --out docs/results/table3_fine/release_2026-12-22
  done
done
