#!/usr/bin/env bash
# 1 kHz loop on robot_state, the whole benchmark (nodes and recorder) under the default scheduler against SCHED_FIFO
# priority 10 (chrt -f 10; children inherit it), two pairs, 10 s each; training paused. source scripts/env.sh first.
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
out=docs/bench_runs/2026-12-22d
for i in 1 2; do
  for m in other fifo; do
    f=$out/loop_sched_${m}_$i
    pre=""; [ $m = fifo ] && pre="chrt -f 10"
    $pre python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic robot_state --json $f.json > $f.txt 2>&1
    echo "$m $i: $(sed -n 2p $f.txt | cut -c1-120) | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' $f.txt | head -1) | $(grep -o 'CPU per command.*' $f.txt | cut -c1-60)"
  done
done
