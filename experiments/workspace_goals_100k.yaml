# Issue #10 (workspace goals), 2026-12-22: train with half of the episode goals drawn uniform over the
# reachable volume (--workspace-goal-fraction 0.5, ctr_sim.core.goal_sampling) instead of all joint-uniform
# (the paper's), on the 3 x 256 recipe at 100k steps. The policies trained on joint goals lose 2-5 points
# on workspace-uniform goals (docs/precision.md). The `h256` cells are those of tubes2_100k (2 tubes) and
# h256_100k (3 tubes): same keys; copied into this grid's folder, not retrained.
#   python -m ctr_policy.experiments run experiments/workspace_goals_100k.yaml --workers 2
#   python -m ctr_policy.experiments report experiments/workspace_goals_100k.yaml --out results/workspace_goals_100k --only cells --goals 1000
# results/workspace_goals_100k/cells keeps each cell's config, curve and summary; the policies the report re-evaluates
# are in the history: `git checkout 56fa42c -- docs/results/workspace_goals_100k/cells`, then copy that folder's cells/* into
# runs/grids/workspace_goals_100k/cells/ to redraw without training, or to resume or extend the grid (finished cells are skipped).
name: workspace_goals_100k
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
blocks:
  ws05:
    set:
      workspace_goal_fraction: 0.5
    vary:
      tubes: [paper2, paper3]
      seed: [1, 2, 3]
  ws05_128:  # 4 tubes at Table 2's 3 x 128 (the 4-tube recipe already meets >= 99 % at 100k there), against budget100k's
    # paper4 recipe cells (same options but the goal share; not copied here: results/budget100k/cells)
    set:
      workspace_goal_fraction: 0.5
      hidden_sizes: "128,128,128"
    vary:
      tubes: [paper4]
      seed: [1, 2, 3]
  ws05_4t:  # 2026-12-23 session (dated 12-22): 4 tubes at 3 x 256 with F = 0.5. The 3 x 128 candidate (ws05_128 seed 1)
    # was more precise than the shipped 4-tube policy but its policy alone held 73 % of workspace goals (not shipped)
    set:
      workspace_goal_fraction: 0.5
    vary:
      tubes: [paper4]
      seed: [1, 2, 3]
  h256:
    vary:
      tubes: [paper2, paper3]
      seed: [1, 2, 3]
report:
  eval_seed: 7
  tolerances_mm: [0.5, 1.0, 2.0]
