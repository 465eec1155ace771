# Issue #11, 2026-12-22: exploration types 2 and 3 on 2 tubes with 3 x 256 hidden units, the width that
# lifted type 4 there from 96.7 % to 99.0 % (mean of seeds 1-3, tubes2_100k's h256 block). At 3 x 128
# (budget100k's `types` block) types 2 and 3 miss the paper's >= 95 %: 94.4 % and 93.1 % (docs/RESULTS.md).
# The `type4` cells are tubes2_100k's h256 cells (same keys; copied, not retrained).
# 2026-12-22: type 2 seed 1 ran in the worker; type 2 seeds 2 and 3 were started by hand with the command the worker
# writes into each cell.json (so they could run beside the workspace-goal grid); type 3 was trained later that day by two
# workers of this grid (seed 1 resumed from the checkpoint its first run left at 40.8k steps). Results: docs/RESULTS.md,
# results/types_h256_100k/.
#   python -m ctr_policy.experiments run experiments/types_h256_100k.yaml --workers 1
#   python -m ctr_policy.experiments report experiments/types_h256_100k.yaml --out results/types_h256_100k --only cells --goals 1000
# results/types_h256_100k/cells keeps each cell's config, curve and summary; the policies the report re-evaluates
# are in the history: `git checkout 56fa42c -- docs/results/types_h256_100k/cells`, then copy that folder's cells/* into
# runs/grids/types_h256_100k/cells/ to redraw without training, or to resume or extend the grid (finished cells are skipped).
name: types_h256_100k
runs_dir: runs/grids
base:
  total_steps: 100000
  eval_interval: 10000
  eval_goals: 500
  checkpoint_interval: 50000
  target_policy_noise: 0.2
  policy_delay: 2
  policy_average_tau: 0.0002
  action_l2: 0.1
  hidden_sizes: "256,256,256"
  tubes: paper2
blocks:
  types:
    vary:
      noise_type: [type2, type3]
      seed: [1, 2, 3]
  type4:
    vary:
      seed: [1, 2, 3]
report:
  eval_seed: 7
  tolerances_mm: [0.5, 1.0, 2.0]
