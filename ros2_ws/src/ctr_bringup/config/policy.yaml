# policy_node parameters. policy_path empty = the shipped policy for `tubes`.
policy_node:
  ros__parameters:
    tubes: paper3
    policy_path: ""
    control_rate_hz: 100.0
    goal_tolerance_m: 0.001
    state_timeout_s: 0.5
    workspace_margin_m: 0.005
    goal_timeout_s: 30.0
    path_timeout_s: 120.0
    path_steps_per_waypoint: 10
    approach_steps: 300
