#!/usr/bin/env bash
# Issue #10: the domain-randomised 100k-step policies of experiments/budget100k.yaml (block dr)
# against the same recipe, seed and budget without randomisation (block recipe, seed 1), on the
# robustness cases. Run from the repository root after `source scripts/env.sh`.
set -euo pipefail
cells=${CELLS:-runs/grids/budget100k/cells}
out=docs/robustness/dr_budget100k
for spec in paper2:paper2-type4-exponential-seed1-14f70f07:paper2-type4-exponential-seed1-f56ad340 \
            paper3:paper3-type4-exponential-seed1-bb64000b:paper3-type4-exponential-seed1-acd4bf80; do
  IFS=: read -r tubes nominal dr <<< "$spec"
  for which in nominal dr; do
    cell=$nominal; [ $which = dr ] && cell=$dr
    python -m ctr_policy.robustness --tubes "$tubes" --policy "$cells/$cell/policy.pt" --controllers policy \
      --goals 100 --seed 11 --one-tube-scales --tip-noise-mm 0.1 0.25 0.5 --delays 1 2 --stop-window 5 --dwell-steps 3 \
      --out "$out/$which"
  done
done
# block dr_model (tube parameters only), 2 tubes
python -m ctr_policy.robustness --tubes paper2 --policy "$cells/paper2-type4-exponential-seed1-120cb4ca/policy.pt" --controllers policy \
  --goals 100 --seed 11 --one-tube-scales --tip-noise-mm 0.1 0.25 0.5 --delays 1 2 --stop-window 5 --dwell-steps 3 \
  --out "$out/dr_model"
