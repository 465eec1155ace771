#!/usr/bin/env bash
# Table 3 with the shipped policies and the fine stage at the waypoint tolerances between the 0.1 mm of the Table 3 rows and
# the 1 mm of docs/precision.md: 0.25 and 0.5 mm (the 0.1 and 1 mm runs are ../ and docs/precision/tracking/release_2026-12-22/).
# Every tube set and shape at every tolerance, so a cell beaten at one tolerance is shown beside the others; both
# controllers (the policy alone added on 2026-12-22, ninth session; CONTROLLERS="policy" reruns only those).
#   bash docs/results/table3_fine/release_2026-12-22/tolerance_sweep/run.sh   (from the repository root, after source scripts/env.sh)
set -euo pipefail
D=docs/results/table3_fine/release_2026-12-22/tolerance_sweep
read -r -a controllers <<< "${CONTROLLERS:-policy+fine policy}"
for controller in "${controllers[@]}"; do
  for tubes in paper2 paper3 paper4; do
    for tol in 0.25 0.5; do
      python -m ctr_policy.track_shapes --tubes "$tubes" --policy "ros2_ws/src/ctr_policy/policies/$tubes.pt" --controller "$controller" \
        --tolerance-mm "$tol" --out "$D/tol$tol"
    done
  done
done
