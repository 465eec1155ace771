# sim_node and policy_node in two containers on one private network.
#   docker compose -f docker/compose.yaml up --build
# Discovery is limited to that network (SUBNET); the host's LAN sees nothing of it.
name: ctr

x-ros: &ros
  image: ctr:jazzy
  build:
    context: ..
    dockerfile: docker/Dockerfile
  environment:
    ROS_DOMAIN_ID: "42"
    ROS_AUTOMATIC_DISCOVERY_RANGE: SUBNET
  networks: [ros]
  init: true

services:
  sim:
    <<: *ros
    command: ["ros2", "run", "ctr_sim", "sim_node", "--ros-args", "-p", "tubes:=paper3"]

  policy:
    <<: *ros
    command: ["ros2", "run", "ctr_policy", "policy_node"]
    depends_on: [sim]

networks:
  ros:
    internal: true
