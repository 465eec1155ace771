# Issues #14 and #11, round 5 (2026-12-21): the 2-tube set at a 100k-step budget, the weakest tube set
# everywhere (recipe 98.4 / 95.0 / 96.6 % on seeds 1-3 against >= 99 % asked). Its misses are near
# misses: at 2 mm the same policies reach 98.7-99.4 %. Each block changes one option of the recipe
# (budget100k.yaml's base), screened on seeds 2 and 3 (the recipe's weaker seeds) first; the `recipe`
# block's cells are budget100k's (same keys; copied into this grid's folder, not retrained).
#   python -m ctr_policy.experiments run experiments/tubes2_100k.yaml --workers 2
#   python -m ctr_policy.experiments report experiments/tubes2_100k.yaml --out docs/results/tubes2_100k --only fig5 cells
name: tubes2_100k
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
  tubes: paper2
blocks:
  tol08:  # train to 0.8 mm instead of 1 mm: a margin under the 1 mm of the evaluation
    set:
      tolerance_final_mm: 0.8
    vary:
      seed: [2, 3]
  eps01:  # 10 % uniformly random actions instead of Table 2's 29.4 %
    set:
      random_eps: 0.1
    vary:
      seed: [2, 3]
  fine1mm:  # the fine goal-delta input saturates at 1 mm instead of 2 mm
    set:
      fine_delta_scale_m: 0.001
    vary:
      seed: [2, 3]
  decay04:  # the tolerance reaches 1 mm at 40k steps instead of 60k
    set:
      tolerance_decay_fraction: 0.4
    vary:
      seed: [2, 3]
  recipe:
    vary:
      seed: [1, 2, 3]
report:
  eval_seed: 7
  tolerances_mm: [0.5, 1.0, 2.0]
