# Issue #14: sample efficiency at a 100k-step budget on 2, 3 and 4 tubes (type 4 exploration).
# Round 1 (seed 1): the 2-tube recipe (TD3 smoothing and delay, weight averaging, action L2 0.1)
# against the same with one gradient update per environment step instead of 0.5.
# Round 2: seed 2 of the recipe (utd1 learns faster to 50k but ends lower at 100k on held-out goals).
# Round 3 (issues #14, #11, #10): seed 3 of the recipe; the exploration types 1-3 under the same
# recipe at the same budget (block `types`, which shares its type-4 cells with `recipe`); and one
# domain-randomised run per 2 and 3 tubes (block `dr`, issue #10: curvature x U[0.8, 1.2] per tube,
# lengths +-2 mm, 0.25 mm tip noise on the observation, commands 0-1 steps late); and a 50k budget
# with one update per step (block `utd1_50k`: the ``>= 95 % within 50k'' target with the schedule
# following that budget). Queue order of round 3 set by hand: types seed 1, utd1_50k, recipe seed 3,
# types seed 2.
# Round 4 (issue #11): type 3 adapted its sigma only once every 10 episode batches (about 8 times
# in a 100k run, by 1 % each: not adaptive at all); it now adapts once every 50 gradient updates as
# stable-baselines. Its cells were retrained (the earlier ones are in
# results/budget100k/type3_legacy_adaptation/, `--param-adapt-updates 0` reproduces them), and
# seeds 2 and 3 of types 1-3 added; seeds 2 and 3 of utd1_50k (the >= 95 % within 50k target).
# The tolerance curriculum follows the budget (decay over 0.6 x 100k). In-training evaluation:
# 500 held-out goals of the eval seed every 10k steps, so the 50k figure is read from progress.csv.
#   python -m ctr_policy.experiments run experiments/budget100k.yaml --workers 2
#   python -m ctr_policy.experiments report experiments/budget100k.yaml --out results/budget100k --only fig5 cells
name: budget100k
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
blocks:
  recipe:
    vary:
      seed: [1, 2, 3]  # seed 2 ran in round 2, seed 3 in round 3
      tubes: [paper2, paper3, paper4]
  dr:
    set:
      dr_curvature_scale: 0.2
      dr_length_offset_mm: 2.0
      dr_tip_noise_mm: 0.25
      dr_command_delay_steps: 1
    vary:
      seed: [1]
      tubes: [paper2, paper3]
  dr_model:  # round 3, after the dr block's results: the tube parameters only (no tip noise, no delay)
    set:
      dr_curvature_scale: 0.2
      dr_length_offset_mm: 2.0
    vary:
      seed: [1]
      tubes: [paper2]
  utd1_50k:  # round 3: a 50k budget (curriculum over 0.6 x 50k), one update per step; seeds 2-3 in round 4
    set:
      total_steps: 50000
      updates_per_step: 1.0
    vary:
      seed: [1, 2, 3]
      tubes: [paper2, paper3, paper4]
  lr_decay:  # round 4, late (issue #14, 2 tubes): learning rates decay linearly to 0.1x over the last 40k steps, after the curriculum (result: lower than the recipe on every seed, not kept)
    set:
      lr_decay_start_steps: 60000
    vary:
      seed: [1, 2, 3]
      tubes: [paper2]
  types:  # round 4 (2026-12-20): seeds 1-3; type 3 retrained with its sigma adapted every 50 updates
    vary:
      seed: [1, 2, 3]
      noise_type: [type1, type2, type3, type4]
      tubes: [paper2, paper3, paper4]
  utd1:
    set:
      updates_per_step: 1.0
    vary:
      seed: [1]
      tubes: [paper2, paper3, paper4]
  # Round 2 added seed 2 to the recipe block, which ended higher at 100k on held-out goals (a
  # utd1 seed 2 was started and dropped for it; seed 3 was queued and dropped: the session's two
  # cores ran out of time).
report:
  exploration_block: types
  eval_seed: 7
  tolerances_mm: [0.5, 1.0, 2.0]
