#!/usr/bin/env bash
# Every policy+fine figure of the shipped policies, rerun after the fine stage learned the base order of Eq. 4
# (base_ordered_step, every tube set) and the stall hand-over (stall_switch_radius_m 2 mm, 3 and 4 tubes): commit c59ae51,
# 2026-12-22 (tenth session). Precision (seeds 11 and 13, both samplers, 1 and 0.5 mm), the robustness tables (100 goals,
# and the 1000-goal target cases), the paper's shapes at 1 / 0.1 / 0.25 / 0.5 mm and their spread over seeds. The files of
# the policy+fine rows are overwritten in place (the robustness runs rerun every controller: one file per run).
#   bash docs/results/fine_base_order/rerun.sh paper3   (from the repository root, after source scripts/env.sh; one tube set per call)
set -euo pipefail
T=${1:?tube set: paper2, paper3 or paper4}
P=ros2_ws/src/ctr_policy/policies/$T.pt
rm -f docs/precision/release_2026-12-22/${T}_seed1[13]_1000_*_policy_fine*.json
for seed in 11 13; do
  OUT=docs/precision/release_2026-12-22 CONTROLLERS="policy+fine" bash benchmarks/precision_runs.sh $seed 1000 $T
done
for seed in 11 13; do
  for sampler in joint workspace; do
    python -m ctr_policy.robustness --tubes $T --policy $P --controllers policy jacobian policy+fine \
      --goals 1000 --seed $seed --goal-sampler $sampler --curvature-scales 0.9 1.1 --one-tube-scales --length-offsets-mm \
      --tip-noise-mm 0.25 --delays --drop-rates --stop-window 5 --dwell-steps 3 --out docs/robustness/targets_1000/seed$seed
  done
done
python -m ctr_policy.robustness --tubes $T --policy $P --controllers policy jacobian policy+fine --goals 100 --seed 11 --stop-window 5 --dwell-steps 3 --out docs/robustness/release_2026-12-22
python -m ctr_policy.track_shapes --tubes $T --policy $P --controller policy+fine --tolerance-mm 1 --out docs/precision/tracking/release_2026-12-22
python -m ctr_policy.track_shapes --tubes $T --policy $P --controller policy+fine --tolerance-mm 0.1 --out docs/results/table3_fine/release_2026-12-22
for tol in 0.25 0.5; do
  python -m ctr_policy.track_shapes --tubes $T --policy $P --controller policy+fine --tolerance-mm $tol --out docs/results/table3_fine/release_2026-12-22/tolerance_sweep/tol$tol
done
# the shapes' spread over seeds (docs/precision/tracking/seeds_2026-12-22/run.sh), policy+fine only
C=docs/results/workspace_goals_100k/cells
declare -A CELLS=([paper2-seed2]=paper2-type4-exponential-seed2-1b3cf4c1 [paper2-seed3]=paper2-type4-exponential-seed3-e5925f5c
                  [paper3-seed2]=paper3-type4-exponential-seed2-f63c6118 [paper3-seed3]=paper3-type4-exponential-seed3-372c4725
                  [paper4-seed2]=paper4-type4-exponential-seed2-005e4f59 [paper4-seed3]=paper4-type4-exponential-seed3-0b3ad2bc)
for seed in 2 3; do
  python -m ctr_policy.track_shapes --tubes $T --policy "$C/${CELLS[$T-seed$seed]}/policy.pt" --controller policy+fine --tolerance-mm 1 \
    --out "docs/precision/tracking/seeds_2026-12-22/seed$seed"
done
