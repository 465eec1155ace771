#!/usr/bin/env bash
# The ROS user's walk of docs/ros_graph.md, command for command (tests/test_ros_walk.py runs it and
# checks that the doc's commands are these): start sim and policy with the installed parameter
# files, record a bag, send a goal pose, see the tip frame move in TF, read the bag back and draw
# what RViz and Foxglove show. Usage: bash scripts/ros_walk.sh [OUTPUT_DIR] (default walk_output).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
OUT="${1:-walk_output}"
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
mkdir -p "$OUT"
# walk:begin
source scripts/env.sh
CONFIG=ros2_ws/install/ctr_bringup/share/ctr_bringup/config
sim_node --ros-args --params-file $CONFIG/sim.yaml -p tubes:=paper2 > $OUT/sim_node.log 2>&1 &
PIDS+=($!)
policy_node --ros-args --params-file $CONFIG/policy.yaml -p tubes:=paper2 > $OUT/policy_node.log 2>&1 &
PIDS+=($!)
recorder_node --ros-args -p output:=$OUT/bag -p topics:="['/joint_states', '/tip_pose', '/tf', '/tf_static', '/robot_markers', '/goal_markers', '/current_goal', '/joint_delta']" > $OUT/recorder_node.log 2>&1 &
RECORDER=$!
PIDS+=($RECORDER)
wait_for_line $OUT/recorder_node.log "recording /robot_markers"
ctr tf world ctr_base --timeout-s 60
ctr tf ctr_base ctr_tip --timeout-s 60 | tee $OUT/tip_before.txt
ctr goal-pose 0.030 -0.006 0.076 --timeout-s 60
ctr tf ctr_base ctr_tip | tee $OUT/tip_after.txt
kill -INT $RECORDER && wait $RECORDER
ctr bag-info $OUT/bag
python -m ctr_policy.nodes.marker_render --bag $OUT/bag --view rviz --out $OUT/rviz.png
python -m ctr_policy.nodes.marker_render --bag $OUT/bag --view foxglove --out $OUT/foxglove.png
# walk:end
echo "ros_walk: done ($OUT)"
