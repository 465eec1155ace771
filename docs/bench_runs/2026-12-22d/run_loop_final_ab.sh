#!/usr/bin/env bash
# The 1 kHz loop, the nodes at the session's start (660278b, two state topics) against this checkout's on both
# state_topic settings, three rounds in rotating order (the machine's speed drifts), 10 s each, events executor,
# 3 tubes, no display; the session's training runs paused. From the repository root:
#   rm -rf /tmp/ab_before && mkdir -p /tmp/ab_before && git archive 660278b ros2_ws/src | tar -x -C /tmp/ab_before
#   source scripts/env.sh && export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
#   bash docs/bench_runs/2026-12-22d/run_loop_final_ab.sh            (ROUNDS="4 5" for more; OUT=dir for another folder)
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=${OUT:-docs/bench_runs/2026-12-22d}
python benchmarks/bench_node_callbacks.py --tubes paper3 --cycles 2000 --repeats 3 2>&1 | grep -v "\[INFO\]\|\[WARN\]" > "$out/final_callbacks_rounds$(echo ${ROUNDS:-1 2 3} | tr -d " ").txt"
echo "in-process cycle (speed of the machine): $(tail -n 1 "$out/final_callbacks_rounds$(echo ${ROUNDS:-1 2 3} | tr -d " ").txt")"
run() {  # variant round
  local f="$out/final_$1_$2"
  case $1 in
    before) python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --node-source /tmp/ab_before --json "$f.json" > "$f.txt" 2>&1 ;;
    after_joint_states) python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --json "$f.json" > "$f.txt" 2>&1 ;;
    after_robot_state) python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic robot_state --json "$f.json" > "$f.txt" 2>&1 ;;
  esac
  echo "$1 $2: $(sed -n 2p "$f.txt") | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1) | $(grep -o 'CPU per command.*' "$f.txt")"
}
variants=(before after_joint_states after_robot_state)
for r in ${ROUNDS:-1 2 3}; do
  for k in 0 1 2; do run "${variants[$(( (k + r) % 3 ))]}" "$r"; done
done
