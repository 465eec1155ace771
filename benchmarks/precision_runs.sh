#!/usr/bin/env bash
# Regenerates the evaluation JSONs of docs/precision.md (one file per tube set, seed, sampler and controller).
# Usage: bash benchmarks/precision_runs.sh SEED [GOALS] [TUBES...]   (after `source scripts/env.sh`)
set -euo pipefail
seed=${1:?seed}; goals=${2:-1000}; shift 2 || true
tubes=("${@:-paper2 paper3 paper4}"); [ $# -eq 0 ] && tubes=(paper2 paper3 paper4)
out=docs/precision
mkdir -p "$out"
for t in "${tubes[@]}"; do
  for sampler in joint workspace; do
    for c in policy jacobian policy+fine; do
      f="$out/${t}_seed${seed}_${goals}_${sampler}_${c/+/_}.json"
      [ -s "$f" ] && continue
      python -m ctr_policy.evaluate --policy "ros2_ws/src/ctr_policy/policies/$t.pt" --controller "$c" --goals "$goals" --seed "$seed" \
        --tolerance-mm 1 --goal-sampler "$sampler" > "$f.tmp" && mv "$f.tmp" "$f"
      echo "$(date +%T) $f"
    done
  done
done
