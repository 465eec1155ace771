#!/usr/bin/env bash
# Every 2-tube policy+fine figure of the shipped policy, rerun after the fine stage's probe on entry was limited to a path's
# later goals (commit of 2026-12-22, ninth session; only 2 tubes probe on entry, so 3 and 4 tubes are unchanged):
# precision (seeds 11 and 13, both samplers, 1 and 0.5 mm), the robustness tables (100 goals, and the 1000-goal target cases),
# and the paper's shapes at 1 / 0.1 / 0.25 / 0.5 mm. The files of the 2-tube policy+fine rows are overwritten in place.
#   bash docs/results/fine_noise/rerun_paper2.sh   (from the repository root, after source scripts/env.sh)
set -euo pipefail
P=ros2_ws/src/ctr_policy/policies/paper2.pt
rm -f docs/precision/release_2026-12-22/paper2_seed1[13]_1000_*_policy_fine*.json
for seed in 11 13; do
  OUT=docs/precision/release_2026-12-22 CONTROLLERS="policy+fine" bash benchmarks/precision_runs.sh $seed 1000 paper2
done
for seed in 11 13; do
  for sampler in joint workspace; do
    python -m ctr_policy.robustness --tubes paper2 --policy $P --controllers policy jacobian policy+fine \
      --goals 1000 --seed $seed --goal-sampler $sampler --curvature-scales 0.9 1.1 --one-tube-scales --length-offsets-mm \
      --tip-noise-mm 0.25 --delays --drop-rates --stop-window 5 --dwell-steps 3 --out docs/robustness/targets_1000/seed$seed
  done
done
python -m ctr_policy.robustness --tubes paper2 --policy $P --controllers policy jacobian policy+fine --goals 100 --seed 11 --stop-window 5 --dwell-steps 3 --out docs/robustness/release_2026-12-22
python -m ctr_policy.track_shapes --tubes paper2 --policy $P --controller policy+fine --tolerance-mm 1 --out docs/precision/tracking/release_2026-12-22
python -m ctr_policy.track_shapes --tubes paper2 --policy $P --controller policy+fine --tolerance-mm 0.1 --out docs/results/table3_fine/release_2026-12-22
for tol in 0.25 0.5; do
  python -m ctr_policy.track_shapes --tubes paper2 --policy $P --controller policy+fine --tolerance-mm $tol --out docs/results/table3_fine/release_2026-12-22/tolerance_sweep/tol$tol
done
# the shapes' spread over seeds (docs/precision/tracking/seeds_2026-12-22/run.sh), 2-tube policy+fine only
C=docs/results/workspace_goals_100k/cells
for s in 2:paper2-type4-exponential-seed2-1b3cf4c1 3:paper2-type4-exponential-seed3-e5925f5c; do
  python -m ctr_policy.track_shapes --tubes paper2 --policy "$C/${s#*:}/policy.pt" --controller policy+fine --tolerance-mm 1 \
    --out "docs/precision/tracking/seeds_2026-12-22/seed${s%%:*}"
done
