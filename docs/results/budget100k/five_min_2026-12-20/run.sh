#!/usr/bin/env bash
# Issue #14 "one such run within 5 minutes": the 4-tube recipe alone on the machine (every other
# job stopped), 100k steps, and the 4-tube 50k / one-update-per-step variant, then each final
# policy on the 1000 held-out goals of seed 7. Wall time of the first in-training evaluation at
# >= 99 % is read from progress.csv (column wall_s).
#   bash docs/results/budget100k/five_min_2026-12-20/run.sh   (repository root, after source scripts/env.sh)
set -euo pipefail
here=docs/results/budget100k/five_min_2026-12-20
recipe="--tubes paper4 --target-policy-noise 0.2 --policy-delay 2 --policy-average-tau 0.0002 --action-l2 0.1 --eval-interval 10000 --eval-goals 500 --checkpoint-interval 50000 --seed 1 --threads 2 --no-progress"
uptime > "$here/load_before.txt"
python -m ctr_policy.train $recipe --total-steps 100000 --out-dir "runs/five_min/recipe100k" > "$here/train_recipe100k.log" 2>&1
python -m ctr_policy.train $recipe --total-steps 50000 --updates-per-step 1.0 --out-dir "runs/five_min/utd1_50k" > "$here/train_utd1_50k.log" 2>&1
for run in recipe100k utd1_50k; do
  cp "runs/five_min/$run/progress.csv" "$here/progress_$run.csv"
  cp "runs/five_min/$run/config.json" "$here/config_$run.json"
  python -m ctr_policy.evaluate --policy "runs/five_min/$run/policy.pt" --goals 1000 --seed 7 > "$here/heldout_$run.json" 2> "$here/heldout_$run.log"
done
uptime > "$here/load_after.txt"
