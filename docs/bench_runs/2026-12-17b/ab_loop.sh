#!/usr/bin/env bash
# A/B of the 1 kHz loop: the nodes of BEFORE (a source tree) against this checkout's, alternating,
# with the training processes of this machine paused (SIGSTOP) for the window.
#   bash docs/bench_runs/2026-12-17b/ab_loop.sh /tmp/ab_before OUTDIR [executor]
set -euo pipefail
before=$1; out=$2; executor=${3:-events}
here=$(cd "$(dirname "$0")/../../.." && pwd)
cd "$here"; source scripts/env.sh >/dev/null
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
mkdir -p "$out"
pids=$(pgrep -f "ctr_policy.learning.train" || true)
trap '[ -n "$pids" ] && kill -CONT $pids || true' EXIT
[ -n "$pids" ] && kill -STOP $pids
sleep 5
base=$PYTHONPATH
for round in 1 2; do
  for which in before after; do
    if [ $which = before ]; then src=$before/ros2_ws/src; k=0; else src=$here/ros2_ws/src; k=1; fi
    export PYTHONPATH=$src/ctr_policy:$src/ctr_sim:$base
    export ROS_DOMAIN_ID=$((40 + round * 2 + k))
    python -c "import ctr_sim, ctr_policy; print('nodes from', ctr_sim.__file__, ctr_policy.__file__)"
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 5 --executor "$executor" --json "$out/loop_${executor}_${which}_$round.json" 2>&1 | tee "$out/loop_${executor}_${which}_$round.txt" | tail -12
  done
done
