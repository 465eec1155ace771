# policy_node parameters. policy_path empty = the shipped policy for `tubes`.
# Keyed '/**' (every node name, every namespace): the file also applies under -r __ns:=/robot1
# or a launch namespace (a 'policy_node:' key would be silently ignored there).
/**:
  ros__parameters:
    tubes: paper3
    policy_path: ""
    # What computes the commands (docs/ros_graph.md): policy+fine, the learned policy far from the goal and the
    # model-free fine stage near it (the best by measurement: settles at 0.000 mm median on held-out goals, the
    # policy alone at 0.27-0.40 mm); policy, jacobian, fine or jacobian-cosserat. jacobian and fine need no policy
    # file: a custom tube set works before any training.
    controller: policy+fine
    frame_prefix: ""              # e.g. robot1/ beside sim_node's frame_prefix: goals are transformed into robot1/ctr_base
    goal_plane_z_m: 0.07          # RViz's 2-D goal tools with fixed frame ctr_goal_plane give goals this high above the base
    command_interface: joint_delta   # or joint_commands (sensor_msgs/JointState absolute targets, topic_based_ros2_control)
    control_rate_hz: 100.0
    catch_up_periods: 1           # periods of lateness made up for after a stall (docs/ros_graph.md)
    executor: single_threaded     # or events (rclpy EventsExecutor) for control_rate_hz of 500-1000
    realtime_priority: 0          # 1-99: SCHED_FIFO for every thread (1 kHz beside other load; needs CAP_SYS_NICE)
    state_topic: joint_states     # joint_states + tip_pose; robot_state: sim_node's both-in-one message (1 kHz loops)
    goal_tolerance_m: 0.001
    state_timeout_s: 0.5
    workspace_margin_m: 0.005
    goal_timeout_s: 30.0
    path_timeout_s: 120.0
    path_steps_per_waypoint: 10
    approach_steps: 300
    # A command that changed no joint counts as applied after settle_s. 0.1 s instead of the node's 0.02 s:
    # a loaded machine's sim_node can take longer than 20 ms to apply a command, and the policy then sends
    # more from the same state, which the sim applies after the goal was reached (seen in the walk).
    settle_s: 0.1
    # The robot's per-step limits: must equal sim_node's (sim.yaml); a policy trained with other step sizes is refused.
    max_rotation_step_rad: 0.0872664626   # 5 deg per command
    max_extension_step_m: 0.001   # 1 mm per command
