#!/usr/bin/env bash
# #10's robustness target at its own measurement standard (>= 1000 held-out goals, both goal samplers, every tube set):
# curvature x0.9 / x1.1 of every tube and 0.25 mm tip noise per axis, held within 1 mm after the episode, for the policy,
# the Jacobian baseline and policy+fine, the shipped policies, seeds 11 and 13, the noise-proof stop rule of docs/robustness.md.
#   bash docs/robustness/targets_1000/run.sh   (from the repository root, after source scripts/env.sh; SEEDS="11" for one seed)
set -euo pipefail
R=docs/robustness/targets_1000
for seed in ${SEEDS:-11 13}; do
  for sampler in joint workspace; do
    for tubes in paper2 paper3 paper4; do
      python -m ctr_policy.robustness --tubes $tubes --policy ros2_ws/src/ctr_policy/policies/$tubes.pt --controllers policy jacobian policy+fine \
        --goals 1000 --seed $seed --goal-sampler $sampler --curvature-scales 0.9 1.1 --one-tube-scales --length-offsets-mm \
        --tip-noise-mm 0.25 --delays --drop-rates --stop-window 5 --dwell-steps 3 --out $R/seed$seed
    done
  done
done
