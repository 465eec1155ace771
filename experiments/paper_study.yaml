# The paper's exploration study (types 1-4 of Eqs. 12-15 on the Table 1 tube sets) and the
# tolerance-curriculum comparison its discussion proposes, three seeds per cell.
#   python -m ctr_policy.experiments run experiments/paper_study.yaml --workers 2
#   python -m ctr_policy.experiments report experiments/paper_study.yaml --out results/paper_study
# Budget: 50k steps per cell, set by the 2-core machine (42 cells); docs/RESULTS.md says where the
# curves stand at that budget. Everything not named here is TrainConfig's default.
name: paper_study
runs_dir: runs/grids
base:
  total_steps: 50000
  eval_interval: 5000
  eval_goals: 200
  checkpoint_interval: 10000
blocks:
  exploration:
    vary:
      seed: [1, 2, 3]
      tubes: [paper2, paper3, paper4]
      noise_type: [type1, type2, type3, type4]
  curriculum:
    set: {tubes: paper2, noise_type: type4}
    vary:
      seed: [1, 2, 3]
      tolerance_schedule: [linear, exponential]
  curriculum_constant:
    # the paper's training rule: a constant 1 mm tolerance
    set: {tubes: paper2, noise_type: type4, tolerance_schedule: constant, tolerance_initial_mm: 1.0}
    vary:
      seed: [1, 2, 3]
report:
  exploration_block: exploration
  curriculum_blocks: [curriculum, curriculum_constant]
  eval_seed: 7
  tolerances_mm: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0]
  q_value_types: [type1, type4]
