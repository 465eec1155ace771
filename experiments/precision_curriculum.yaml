# Issue #10, item 4: a tolerance curriculum that ends at 0.5 mm or 0.25 mm instead of 1 mm (the
# paper trained at a constant 1 mm; its discussion and our earlier constant-0.5 mm pilot collapsed).
# budget100k's recipe (base), 3 tubes, the exponential decay from 10 mm over 0.6 x 100k steps to the
# final tolerance; `recipe` (1 mm) is budget100k's cell (same key, copied, not retrained).
#   python -m ctr_policy.experiments run experiments/precision_curriculum.yaml --workers 1
#   python -m ctr_policy.experiments report experiments/precision_curriculum.yaml --out results/precision_curriculum --only cells --goals 1000
# results/precision_curriculum/cells keeps each cell's config, curve and summary; the policies the report re-evaluates
# are in the history: `git checkout 56fa42c -- docs/results/precision_curriculum/cells`, then copy that folder's cells/* into
# runs/grids/precision_curriculum/cells/ to redraw without training, or to resume or extend the grid (finished cells are skipped).
name: precision_curriculum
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
  final_025mm:
    set:
      tolerance_final_mm: 0.25
    vary:
      seed: [1]
  final_05mm:
    set:
      tolerance_final_mm: 0.5
    vary:
      seed: [1]
  recipe:
    vary:
      seed: [1]
report:
  eval_seed: 7
  tolerances_mm: [0.25, 0.5, 1.0, 2.0]
