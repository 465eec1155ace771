#!/usr/bin/env bash
# Table 3 (issue #11) with the learned controller plus the model-free fine stage, at the waypoint
# tolerance chosen on the tuning plane (tune_tolerance.py -> tuning.log: 0.1 mm for every tube set),
# beside the policy alone and the Jacobian baseline at the same tolerance. Shipped policies (type 4).
#   bash docs/results/table3_fine/run.sh      (from the repository root, after source scripts/env.sh)
set -euo pipefail
out=docs/results/table3_fine/tol_0.1
for tubes in paper2 paper3 paper4; do
  for controller in policy+fine policy jacobian; do
    python -m ctr_policy.track_shapes --tubes "$tubes" --controller "$controller" --tolerance-mm 0.1 --out "$out"
  done
done
