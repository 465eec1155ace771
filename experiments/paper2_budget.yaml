# Where the 2-tube curves flatten: types 2 and 4 on 2 tubes, three seeds, 100k steps (the
# paper_study grid's 50k left 2 tubes at about 70 %). Same options as paper_study otherwise.
#   python -m ctr_policy.experiments run experiments/paper2_budget.yaml --workers 2
#   python -m ctr_policy.experiments report experiments/paper2_budget.yaml --out results/paper2_budget --only fig5 fig6 table3 cells
name: paper2_budget
runs_dir: runs/grids
base:
  total_steps: 100000
  eval_interval: 10000
  eval_goals: 200
  checkpoint_interval: 20000
  tubes: paper2
blocks:
  budget:
    vary:
      seed: [1, 2, 3]
      noise_type: [type2, type4]
report:
  exploration_block: budget
  eval_seed: 7
  tolerances_mm: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0]
