# sim_node parameters (ros2 run ctr_sim sim_node --ros-args --params-file sim.yaml).
# Every name is a parameter of sim_node (checked by tests/test_launch_files.py).
# Keyed '/**' (every node name, every namespace): the file also applies under -r __ns:=/robot1
# or a launch namespace (a 'sim_node:' key would be silently ignored there).
/**:
  ros__parameters:
    tubes: paper3                 # paper2 / paper3 / paper4 (Table 1) or a YAML path; the launch argument overrides it
    rate_hz: 100.0                # joint_states, tip_pose and /tf (Hz)
    backbone_rate_hz: 10.0        # backbone and robot_markers (Hz)
    max_rotation_step_rad: 0.0872664626   # 5 deg per command
    max_extension_step_m: 0.001   # 1 mm per command (the authors' released environments)
    command_timeout_s: 0.5
    over_limit_policy: clip
    seed: 0
    state_qos: reliable
    executor: single_threaded     # or events (rclpy EventsExecutor) for rate_hz of 500-1000
    realtime_priority: 0          # 1-99: SCHED_FIFO for every thread (1 kHz beside other load; needs CAP_SYS_NICE)
    frame_prefix: ""              # e.g. robot1/: frames robot1/ctr_base, robot1/ctr_tip (several robots on one /tf)
    world_frame: world            # static TF world -> ctr_base (not prefixed: shared by all robots)
    base_xyz_m: [0.0, 0.0, 0.0]
    base_rpy_rad: [0.0, 0.0, 0.0]
