# The four exploration types on 2 tubes under the 2-tube recipe of the shipped paper2 policy
# (TD3 smoothing and delay, weight averaging, a smaller action penalty: docs/learning.md), the
# follow-up of docs/RESULTS.md's Fig. 5 where the default recipe left 2 tubes at 52-78 %.
# 50k steps and two seeds each (what one session's two cores allow).
#   python -m ctr_policy.experiments run experiments/paper2_recipe.yaml --workers 2
#   python -m ctr_policy.experiments report experiments/paper2_recipe.yaml --out results/paper2_recipe --only fig5 fig6 table3 cells
name: paper2_recipe
runs_dir: runs/grids
base:
  total_steps: 50000
  eval_interval: 5000
  eval_goals: 200
  checkpoint_interval: 10000
  tubes: paper2
  target_policy_noise: 0.2
  policy_delay: 2
  policy_average_tau: 0.0002
  action_l2: 0.1
blocks:
  exploration:
    vary:
      seed: [1, 2]
      noise_type: [type1, type2, type3, type4]
report:
  exploration_block: exploration
  eval_seed: 7
  tolerances_mm: [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0]
