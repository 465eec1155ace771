#!/usr/bin/env bash
# Regenerates the evaluation JSONs of docs/precision.md (one file per tube set, seed, sampler and controller,
# scored at 1 mm, and the same episodes scored at 0.5 mm: *_tol0.5.json).
# Usage: bash benchmarks/precision_runs.sh SEED [GOALS] [TUBES...]   (after `source scripts/env.sh`)
# Environment: POLICIES, the policy file per tube set with {tubes} for the name (default the shipped ones,
#   ros2_ws/src/ctr_policy/policies/{tubes}.pt; the policies shipped until 2026-12-22: results/training/{tubes}/policy.pt);
#   OUT, the folder (default results/precision); CONTROLLERS (default "policy jacobian policy+fine").
set -euo pipefail
seed=${1:?seed}; goals=${2:-1000}; shift 2 || true
tubes=("${@:-paper2 paper3 paper4}"); [ $# -eq 0 ] && tubes=(paper2 paper3 paper4)
default_policies='ros2_ws/src/ctr_policy/policies/{tubes}.pt'
policies=${POLICIES:-$default_policies}
out=${OUT:-docs/precision}
read -r -a controllers <<< "${CONTROLLERS:-policy jacobian policy+fine}"
mkdir -p "$out"
for t in "${tubes[@]}"; do
  policy=${policies//\{tubes\}/$t}
  for sampler in joint workspace; do
    for c in "${controllers[@]}"; do
      f="$out/${t}_seed${seed}_${goals}_${sampler}_${c/+/_}.json"
      for tol in 1 0.5; do
        g=$f; [ "$tol" = 1 ] || g="${f%.json}_tol$tol.json"
        [ -s "$g" ] && continue
        python -m ctr_policy.evaluate --policy "$policy" --controller "$c" --goals "$goals" --seed "$seed" \
          --tolerance-mm "$tol" --goal-sampler "$sampler" > "$g.tmp"
        mv "$g.tmp" "$g"
        echo "$(date +%T) $g"
      done
    done
  done
done
