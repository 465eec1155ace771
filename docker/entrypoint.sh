#!/usr/bin/env bash
# Source ROS 2 Jazzy and the workspace, then run the command (default: ros2 run ctr_sim sim_node).
set -e
# shellcheck disable=SC1091
source /opt/ros/jazzy/setup.bash
# shellcheck disable=SC1091
source /ws/install/setup.bash
exec "$@"
