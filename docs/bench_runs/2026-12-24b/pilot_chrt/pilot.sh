#!/usr/bin/env bash
# The pilot of 2026-12-24 13:00-13:03: one bench_control_loop run (3 tubes, events, robot_state, 10 s); with PRIO > 0 both node
# processes are switched to SCHED_FIFO PRIO from outside (chrt -a -f -p) once they are up. Runs were alternated: base1 rt1 base2 rt2 ...
# (loadbase/loadrt: the same beside two `python3 -c "while 1: pass"` processes).
# usage: pilot.sh NAME PRIO(0=none)
cd "$(dirname "$0")/../../../.."
source scripts/env.sh
export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
export ROS_DOMAIN_ID=$((70 + RANDOM % 20))
name=$1; prio=$2; out=${OUT:-docs/bench_runs/2026-12-24b/pilot_chrt}
python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic robot_state --json $out/$name.json > $out/$name.txt 2>&1 &
bp=$!
if [ "$prio" != 0 ]; then
  for i in $(seq 100); do
    pids=$(pgrep -f 'lib/ctr_(sim/sim|policy/policy)_node' | tr '\n' ' ')
    [ $(echo $pids | wc -w) -ge 2 ] && break; sleep 0.05
  done
  sleep 0.3
  for p in $(pgrep -f 'lib/ctr_(sim/sim|policy/policy)_node'); do chrt -a -f -p $prio $p; done
  echo "rt set on: $(pgrep -f 'lib/ctr_(sim/sim|policy/policy)_node' | tr '\n' ' ')"
fi
wait $bp
echo "$name: $(sed -n 2p $out/$name.txt) | $(grep -o 'p50 [0-9.]* / p90 [0-9.]* / p99 [0-9.]* / max [0-9.]* ms' $out/$name.txt | head -1)"
