#!/usr/bin/env bash
# The ROS user's walk of docs/ros_graph.md, command for command (tests/test_ros_walk.py runs it and
# checks that the doc's commands are these): two robots side by side, each in its namespace with its
# frame prefix, started with the installed parameter files; record a bag, send each a goal pose in
# frame world, see the tip frame move in TF, see a goal in an unknown frame refused with its reason,
# read /diagnostics and the bag back, and draw what RViz and Foxglove show. Usage: bash scripts/ros_walk.sh [OUTPUT_DIR] (default walk_output).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
export OUT="${1:-${OUT:-walk_output}}"
PIDS=()
cleanup() { for pid in "${PIDS[@]}"; do kill -INT "$pid" 2>/dev/null || true; done; wait 2>/dev/null || true; }
trap cleanup EXIT
wait_for_line() {  # wait_for_line FILE TEXT: until a started node has logged TEXT (at most 120 s)
    local deadline=$((SECONDS + 120))
    until grep -q -- "$2" "$1" 2>/dev/null; do
        [ "$SECONDS" -lt "$deadline" ] || { echo "ros_walk: '$2' not in $1 after 120 s" >&2; cat "$1" >&2; return 1; }
        sleep 0.2
    done
}
rm -rf "$OUT/bag"
# walk:begin
source scripts/env.sh
OUT=${OUT:-walk_output}
mkdir -p $OUT
CONFIG=ros2_ws/install/ctr_bringup/share/ctr_bringup/config
# Two robots side by side in world (x = +0.1 m and -0.1 m), each in its namespace with its frame prefix;
# robot1 runs the shipped policy, robot2 the Jacobian controller (no policy file).
sim_node --ros-args -r __ns:=/robot1 --params-file $CONFIG/sim.yaml -p tubes:=paper2 -p frame_prefix:=robot1/ -p "base_xyz_m:=[0.1, 0.0, 0.0]" > $OUT/robot1_sim_node.log 2>&1 &
PIDS+=($!)
policy_node --ros-args -r __ns:=/robot1 --params-file $CONFIG/policy.yaml -p tubes:=paper2 -p frame_prefix:=robot1/ > $OUT/robot1_policy_node.log 2>&1 &
PIDS+=($!)
sim_node --ros-args -r __ns:=/robot2 --params-file $CONFIG/sim.yaml -p tubes:=paper2 -p frame_prefix:=robot2/ -p "base_xyz_m:=[-0.1, 0.0, 0.0]" > $OUT/robot2_sim_node.log 2>&1 &
PIDS+=($!)
policy_node --ros-args -r __ns:=/robot2 --params-file $CONFIG/policy.yaml -p tubes:=paper2 -p frame_prefix:=robot2/ -p controller:=jacobian > $OUT/robot2_policy_node.log 2>&1 &
PIDS+=($!)
recorder_node --ros-args -p output:=$OUT/bag -p topics:="['/robot1/joint_states', '/robot1/tip_pose', '/robot2/tip_pose', '/tf', '/tf_static', '/robot1/robot_markers', '/robot2/robot_markers', '/robot1/goal_markers', '/robot2/goal_markers', '/robot1/current_goal', '/robot1/joint_delta', '/robot2/joint_delta', '/diagnostics']" > $OUT/recorder_node.log 2>&1 &
RECORDER=$!
PIDS+=($RECORDER)
wait_for_line $OUT/recorder_node.log "recording /robot2/robot_markers"
ctr tf world robot1/ctr_base --timeout-s 60
ctr tf world robot2/ctr_base --timeout-s 60
ctr tf robot1/ctr_base robot1/ctr_tip --timeout-s 60 | tee $OUT/tip_before.txt
ctr param-get robot1/sim_node rate_hz
# One goal pose in world for each robot: (0.030, -0.006, 0.076) m in its own base frame.
ctr goal-pose 0.130 -0.006 0.076 --frame world --timeout-s 60 --ros-args -r __ns:=/robot1
ctr goal-pose -0.070 -0.006 0.076 --frame world --timeout-s 60 --ros-args -r __ns:=/robot2
ctr tf robot1/ctr_base robot1/ctr_tip | tee $OUT/tip_after.txt
# A frame without a transform is refused, with the reason.
! ctr goal-pose 0.0 0.0 0.1 --frame map --timeout-s 30 --ros-args -r __ns:=/robot1 2>&1 | tee $OUT/refused.txt
ctr echo /diagnostics -n 4 > $OUT/diagnostics.txt
kill -INT $RECORDER && wait $RECORDER
ctr bag-info $OUT/bag
python -m ctr_policy.nodes.marker_render --bag $OUT/bag --namespace robot1 --view rviz --out $OUT/rviz.png
python -m ctr_policy.nodes.marker_render --bag $OUT/bag --namespace robot2 --view foxglove --out $OUT/foxglove.png
# walk:end
echo "ros_walk: done ($OUT)"
