# trainer_node parameters (the learner's fields are those of ctr_policy.learning.config.TrainConfig).
# Keyed '/**' (every node name, every namespace): the file also applies under -r __ns:=/robot1
# or a launch namespace (a 'trainer_node:' key would be silently ignored there).
/**:
  ros__parameters:
    tubes: paper3
    episodes: 20
    output_dir: ""                # default runs/ros-<tubes>-<noise>-<preset>-seed<seed>
    checkpoint_interval_episodes: 10
    noise_type: type4
    step_preset: release          # must match sim_node's step limits (5 deg, 1 mm), given here:
    max_rotation_step_rad: 0.0872664626
    max_extension_step_m: 0.001
    seed: 1
