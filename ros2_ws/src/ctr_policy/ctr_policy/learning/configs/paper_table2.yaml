# The paper's Table 2 (Iyengar et al. 2020, "Base hyperparameters table") and its training setup, as
# training options of ctr_policy.learning.train:
#   python -m ctr_policy.train --config paper_table2 --tubes paper2     (a shipped name, or this file's path)
# Flags given beside --config override it. This is NOT the default: the default recipe is the best
# measured one (python -m ctr_policy.train --help, docs/defaults.md). With these values the learner is
# the paper's: a single critic, no goal-delta inputs, a constant 1 mm goal tolerance, gamma 0.95 and a
# 10000-transition replay; docs/learning.md ("Hyperparameters: Table 2 and our overrides") shows why
# each override exists (e.g. 42 % of held-out goals ended > 5 mm off with gamma 0.95).
recipe: base                # start from TrainConfig's field defaults, not a measured recipe
future_k: 4                 # Table 2: future sampled goals
buffer_size: 10000          # Table 2: buffer size (transitions)
batch_size: 256             # Table 2
gamma: 0.95                 # Table 2
tau: 0.001                  # Table 2
random_eps: 0.294           # Table 2: random exploration
learning_rate: 0.001        # Table 2: actor and critic learning rate
hidden_sizes: "128,128,128" # Table 2: actor and critic hidden layers
# The paper's training setup beside Table 2: 2 million time steps, type 4 (Ornstein-Uhlenbeck), one of its four exploration types,
# a constant 1 mm goal tolerance (the decay is only proposed in its discussion of Fig. 6).
total_steps: 2000000
noise_type: type4
tolerance_schedule: constant
tolerance_initial_mm: 1.0
tolerance_final_mm: 1.0
# Additions of this project switched off, so that the learner is DDPG + HER as published.
twin_critics: false
goal_delta_input: false
fine_delta_scale_m: 0.0
target_policy_noise: 0.0
policy_delay: 1
policy_average_tau: 0.0
workspace_goal_fraction: 0.0
