# sim_node and policy_node in two containers sharing one network namespace.
#   docker compose -f docker/compose.yaml up --build
# Discovery is localhost-only (the nodes' own default, set here explicitly too): policy_node joins
# sim_node's network namespace (network_mode: service:sim), so the two see each other over the
# loopback interface and nothing is sent on any other interface. The network itself is internal.
# For nodes on several hosts set ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET and read docs/security.md.
# Both load the bringup parameter files (share/ctr_bringup/config, the settle_s of policy.yaml among them).
# Sending goals: from inside the shared network namespace, e.g.
#   docker compose -f docker/compose.yaml exec policy ros2 topic pub --once /goal geometry_msgs/msg/PointStamped \
#     "{header: {frame_id: world}, point: {x: 0.02, y: 0.0, z: 0.12}}"
#   docker compose -f docker/compose.yaml exec policy ros2 action send_goal --feedback /reach_goal \
#     ctr_interfaces/action/ReachGoal "{goal: {header: {frame_id: ctr_base}, point: {x: 0.02, y: 0.0, z: 0.12}}}"
# (exec runs through the entrypoint, which sources ROS and the workspace.)
# For a 1 kHz loop beside other load (both nodes' realtime_priority, SCHED_FIFO) give both services
#   cap_add: [SYS_NICE]
# and add `-p realtime_priority:=50` to their commands; without the capability the nodes say so and run as before.
name: ctr

x-ros: &ros
  image: ctr:jazzy
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: LOCALHOST
  init: true

services:
  sim:
    <<: *ros
    networks: [ros]
    ipc: shareable
    command: ["ros2", "run", "ctr_sim", "sim_node", "--ros-args",
              "--params-file", "/ws/install/ctr_bringup/share/ctr_bringup/config/sim.yaml", "-p", "tubes:=paper3"]

  policy:
    <<: *ros
    network_mode: "service:sim"
    ipc: "service:sim"  # Fast DDS's shared-memory transport needs one /dev/shm for both
    command: ["ros2", "run", "ctr_policy", "policy_node", "--ros-args",
              "--params-file", "/ws/install/ctr_bringup/share/ctr_bringup/config/policy.yaml", "-p", "tubes:=paper3"]
    depends_on: [sim]

networks:
  ros:
    internal: true
