# Issues #14 and #11, round 5 (2026-12-21): the 2-tube set at a 100k-step budget, the weakest tube set
# everywhere (recipe 98.4 / 95.0 / 96.6 % on seeds 1-3 against >= 99 % asked). Its misses are near
# misses: at 2 mm the same policies reach 98.7-99.4 %. Each block changes one option of the recipe
# (budget100k.yaml's base), screened on seeds 2 and 3 (the recipe's weaker seeds) first; the `recipe`
# block's cells are budget100k's (same keys; copied into this grid's folder, not retrained).
#   python -m ctr_policy.experiments run experiments/tubes2_100k.yaml --workers 2
#   python -m ctr_policy.experiments report experiments/tubes2_100k.yaml --out results/tubes2_100k --only cells --goals 1000
# results/tubes2_100k/cells keeps each cell's config, curve and summary; the policies the report re-evaluates
# are in the history: `git checkout 56fa42c -- docs/results/tubes2_100k/cells`, then copy that folder's cells/* into
# runs/grids/tubes2_100k/cells/ to redraw without training, or to resume or extend the grid (finished cells are skipped).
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
  # Round 5b, queued after 5a's in-training figures (none above the recipe on seeds 2-3): the
  # recipe's misses end stuck 1-3 mm off (benchmarks/failure_breakdown.py on seed 2: 46 of 50 misses
  # stuck, 23 of them in a two-step cycle), so damping, capacity, gradient quality and constraint
  # awareness.
  l2_03:  # action L2 0.3 instead of 0.1
    set:
      action_l2: 0.3
    vary:
      seed: [2, 3]
  batch512:  # minibatch 512 instead of 256 (same number of updates)
    set:
      batch_size: 512
    vary:
      seed: [2]  # seed 3 stopped at 40k steps for time (seed 2 below the recipe, 1.7x its cost)
  h256:  # 3 x 256 hidden units instead of 3 x 128 (seed 1 added after seed 2's 99.1 %)
    set:
      hidden_sizes: "256,256,256"
    vary:
      seed: [1, 2, 3]
  ewin:  # each extension's place in its Eq. 4-5 window as an input
    set:
      extension_window_input: true
    vary:
      seed: [2]  # seed 3 not run: the time went to h256 (as were blocks k8, future_k 8, and envs2, num_envs 2, queued and dropped)
  h256_utd1_50k:  # round 5c: the width on budget100k's utd1_50k block (>= 95 % within 50k steps: 94.2 / 83.4 / 91.5 % at 3 x 128)
    set:
      hidden_sizes: "256,256,256"
      total_steps: 50000
      updates_per_step: 1.0
    vary:
      seed: [1, 2, 3]
  recipe:
    vary:
      seed: [1, 2, 3]
report:
  eval_seed: 7
  tolerances_mm: [0.5, 1.0, 2.0]
