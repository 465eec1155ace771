#!/usr/bin/env bash
# The 1 kHz loop for several node source trees, in rotating order per round (the machine's speed drifts),
# 10 s each, events executor, 3 tubes, state on robot_state unless TOPIC says otherwise. From the repository root:
#   source scripts/env.sh && export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
#   VARIANTS="head=. q1=/tmp/ab_q1" ROUNDS="1 2" OUT=/tmp/loop bash docs/bench_runs/2026-12-24/run_loop_variants.sh
# A source "." is this checkout's source tree; any other is a tree made with `git archive REV ros2_ws/src | tar -x -C DIR`.
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
out=${OUT:-docs/bench_runs/2026-12-24}; mkdir -p "$out"
read -r -a variants <<< "${VARIANTS:?name=source ...}"
n=${#variants[@]}
for r in ${ROUNDS:-1 2 3}; do
  for ((k = 0; k < n; k++)); do
    v=${variants[$(( (k + r) % n ))]}; name=${v%%=*}; src=${v#*=}
    f="$out/loop_${name}_${TOPIC:-robot_state}_$r"
    extra=(); [ "$src" = "." ] || extra=(--node-source "$src")
    python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic "${TOPIC:-robot_state}" \
      "${extra[@]}" ${BENCH_ARGS:-} --json "$f.json" > "$f.txt" 2>&1
    echo "$name $r: $(sed -n 2p "$f.txt" | sed 's/^ *//') | latency $(grep -o 'p50 [0-9.]* / p90 [0-9.]* / p99 [0-9.]* / max [0-9.]* ms (' "$f.txt" | head -1 | tr -d '(') | policy side $(grep -o 'policy side): .*' "$f.txt" | cut -d' ' -f3-) | $(grep -o 'CPU per command: [^;]*' "$f.txt")"
  done
done
