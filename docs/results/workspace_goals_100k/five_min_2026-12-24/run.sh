#!/usr/bin/env bash
# Issue #14 "one such run within 5 minutes", for the shipped option set (block ws05 / ws05_4t of
# experiments/workspace_goals_100k.yaml: the recipe at 3 x 256 with half of the training goals workspace-uniform),
# 100k steps, seed 1, --threads 2, each run alone on the machine (benchmarks/paused.sh stops the session's
# other training and evaluation processes), then its final policy on the 1000 held-out goals of seed 7.
# Wall time of the first in-training evaluation at >= 99 % is read from progress.csv (column wall_s).
#   bash docs/results/workspace_goals_100k/five_min_2026-12-24/run.sh [paper3 paper4 paper2]   (repository root, after source scripts/env.sh)
# On 2026-12-24 only paper3 ran: at 8.5 min to >= 99 % it settled the question for the 3 x 256 set, and paper4 was stopped
# at its start so that the session's SB3 runs could go on.
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
here=docs/results/workspace_goals_100k/five_min_2026-12-24
shipped="--target-policy-noise 0.2 --policy-delay 2 --policy-average-tau 0.0002 --action-l2 0.1 --hidden-sizes 256,256,256 --workspace-goal-fraction 0.5"
run_opts="--total-steps 100000 --eval-interval 10000 --eval-goals 500 --checkpoint-interval 50000 --seed 1 --threads 2 --no-progress --no-resume"
for tubes in "${@:-paper3 paper4 paper2}"; do
  for t in $tubes; do
    out="runs/five_min_2026-12-24/$t"
    rm -rf "$out"
    uptime > "$here/load_before_$t.txt"
    python -m ctr_policy.train --tubes "$t" $shipped $run_opts --out-dir "$out" > "$here/train_$t.log" 2>&1
    cp "$out/progress.csv" "$here/progress_$t.csv"
    cp "$out/config.json" "$here/config_$t.json"
    python -m ctr_policy.evaluate --policy "$out/policy.pt" --goals 1000 --seed 7 > "$here/heldout_$t.json" 2> "$here/heldout_$t.log"
    uptime > "$here/load_after_$t.txt"
  done
done
