#!/usr/bin/env bash
# Hand-over radius 1 mm (back beyond 2 mm) against the default 3 mm (back beyond 6 mm) on the
# reported seeds 11 and 13, 1000 goals, both goal samplers, every tube set (policy+fine).
# Run from the repository root after `source scripts/env.sh`; output: one log line per run.
set -euo pipefail
here=docs/results/fine_handover
for seed in 11 13; do
  for t in paper2 paper3 paper4; do
    for sampler in joint workspace; do
      echo "== $t seed $seed $sampler"
      python $here/tune.py $t 1000 $seed $sampler '{}' '{"switch_radius_m":0.001,"exit_radius_m":0.002}'
    done
  done
done
