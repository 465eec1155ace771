# Issue #14 (and #11's 3-tube cells), round 5c (2026-12-21): the recipe with 3 x 256 hidden units on
# 3 tubes, after tubes2_100k's h256 block lifted 2 tubes' seed 2 from 95.0 to 99.1 % (held-out seed 7).
# The recipe cells are budget100k's (same keys; copied, not retrained).
#   python -m ctr_policy.experiments run experiments/h256_100k.yaml --workers 1
#   python -m ctr_policy.experiments report experiments/h256_100k.yaml --out results/h256_100k --only cells --goals 1000
# results/h256_100k/cells keeps each cell's config, curve and summary; the policies the report re-evaluates
# are in the history: `git checkout 56fa42c -- docs/results/h256_100k/cells`, then copy that folder's cells/* into
# runs/grids/h256_100k/cells/ to redraw without training, or to resume or extend the grid (finished cells are skipped).
name: h256_100k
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
  tubes: paper3
blocks:
  h256:
    set:
      hidden_sizes: "256,256,256"
    vary:
      seed: [1, 2, 3]
  recipe:
    vary:
      seed: [1, 2, 3]
report:
  eval_seed: 7
  tolerances_mm: [0.5, 1.0, 2.0]
