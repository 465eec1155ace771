#!/usr/bin/env bash
# #10 figures of experiments/workspace_goals_100k.yaml: every cell's policy alone and with the model-free fine
# stage (policy+fine), on joint and workspace goals of seed 11 (1000 goals, 150 steps, paper's stop rule), at 1 mm,
# and policy+fine at 0.5 mm. One JSON per run in fine_eval/ (skipped when present); table: python table.py
# Usage (after `source scripts/env.sh`, from the repository root):
#   bash docs/results/workspace_goals_100k/fine_eval.sh [CELL_DIR ...]   (default runs/grids/workspace_goals_100k/cells/*;
#   docs/results/workspace_goals_100k/cells/* for the committed ones)
# The 4-tube comparison cells (budget100k's recipe, 3 x 128, joint-uniform goals):
#   bash docs/results/workspace_goals_100k/fine_eval.sh docs/results/budget100k/cells/paper4-type4-exponential-seed{1-641b2f61,2-1629519e,3-028b179a}
set -euo pipefail
[ $# -gt 0 ] || set -- runs/grids/workspace_goals_100k/cells/*/
out=docs/results/workspace_goals_100k/fine_eval
mkdir -p "$out"
for cell in "$@"; do
  name=$(basename "$cell")
  [ -s "$cell/policy.pt" ] && [ -s "$cell/summary.json" ] || { echo "skip $name (not finished)"; continue; }
  for sampler in joint workspace; do
    for run in "policy 1" "policy+fine 1" "policy+fine 0.5"; do
      set -- $run
      f="$out/${name}_${sampler}_${1/+/_}_tol$2.json"
      [ -s "$f" ] && continue
      python -m ctr_policy.evaluate --policy "$cell/policy.pt" --controller "$1" --goals 1000 --seed 11 \
        --tolerance-mm "$2" --goal-sampler "$sampler" > "$f.tmp" && mv "$f.tmp" "$f"
      echo "$(date +%T) $f"
    done
  done
done
