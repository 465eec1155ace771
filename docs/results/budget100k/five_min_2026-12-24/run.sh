#!/usr/bin/env bash
# Issue #14 "one such run within 5 minutes", rerun on the code of 2026-12-24 (fourteenth session): the 4-tube recipe of
# docs/results/budget100k/five_min_2026-12-20/run.sh (3 x 128, TD3 smoothing and delay 2, actor weight averaging, action L2 0.1),
# 100k steps, seed 1, --threads 2, alone on the machine (benchmarks/paused.sh stops other training and evaluation), then its final
# policy on the 1000 held-out goals of seed 7. Wall time of the first in-training evaluation at >= 99 %: progress.csv, column wall_s.
#   bash docs/results/budget100k/five_min_2026-12-24/run.sh   (repository root, after source scripts/env.sh)
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
here=docs/results/budget100k/five_min_2026-12-24
recipe="--tubes paper4 --target-policy-noise 0.2 --policy-delay 2 --policy-average-tau 0.0002 --action-l2 0.1 --eval-interval 10000 --eval-goals 500 --checkpoint-interval 50000 --seed 1 --threads 2 --no-progress --no-resume"
out=runs/five_min_2026-12-24b/recipe100k
rm -rf "$out"
uptime > "$here/load_before.txt"
python -m ctr_policy.train $recipe --total-steps 100000 --out-dir "$out" > "$here/train_recipe100k.log" 2>&1
cp "$out/progress.csv" "$here/progress_recipe100k.csv"
cp "$out/config.json" "$here/config_recipe100k.json"
python -m ctr_policy.evaluate --policy "$out/policy.pt" --goals 1000 --seed 7 > "$here/heldout_recipe100k.json" 2> "$here/heldout_recipe100k.log"
uptime > "$here/load_after.txt"
