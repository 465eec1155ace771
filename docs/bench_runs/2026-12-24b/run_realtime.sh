#!/usr/bin/env bash
# The 1 kHz loop with the nodes' default scheduling against realtime_priority 50 (SCHED_FIFO), on an idle machine and
# beside two busy processes (--cpu-hogs 2: both cores wanted by something else), 10 s each, events executor, 3 tubes,
# the four variants in rotating order per round (the machine's speed drifts). From the repository root:
#   source scripts/env.sh && export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
#   bash docs/bench_runs/2026-12-24b/run_realtime.sh            # ROUNDS="1 2 3" TOPIC=joint_states OUT=dir to vary
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=${OUT:-docs/bench_runs/2026-12-24b}; mkdir -p "$out"
variants=("default=" "rt50=--realtime-priority 50" "default_hogs2=--cpu-hogs 2" "rt50_hogs2=--realtime-priority 50 --cpu-hogs 2")
n=${#variants[@]}
for r in ${ROUNDS:-1 2 3 4 5}; do
  for ((k = 0; k < n; k++)); do
    v=${variants[$(( (k + r) % n ))]}; name=${v%%=*}; args=${v#*=}
    f="$out/loop_${name}_${TOPIC:-robot_state}_$r"
    # shellcheck disable=SC2086
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic "${TOPIC:-robot_state}" \
      $args --json "$f.json" > "$f.txt" 2>&1
    echo "$name $r: $(sed -n 2p "$f.txt" | sed 's/^ *//') | latency $(grep -o 'p50 [0-9.]* / p90 [0-9.]* / p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1 | tr -d '(') | $(grep -o 'threads on SCHED_FIFO: .*' "$f.txt")"
  done
done
