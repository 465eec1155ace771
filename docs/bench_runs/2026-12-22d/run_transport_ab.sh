#!/usr/bin/env bash
# 1 kHz loop on robot_state, Fast DDS default transports (shared memory) against UDPv4 only (FASTDDS_BUILTIN_TRANSPORTS,
# all three processes), two pairs, 10 s each; training paused. source scripts/env.sh first.
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
out=docs/bench_runs/2026-12-22d
for i in 1 2; do
  for tr in DEFAULT UDPv4; do
    f=$out/loop_transport_${tr}_$i
    FASTDDS_BUILTIN_TRANSPORTS=$tr python benchmarks/bench_control_loop.py --tubes paper3 --seconds 10 --executor events --state-topic robot_state --json $f.json > $f.txt 2>&1
    echo "$tr $i: $(sed -n 2p $f.txt) | $(grep -o 'p99 [0-9.]* / max [0-9.]* ms (' $f.txt | head -1) | $(grep -o 'CPU per command.*' $f.txt)"
  done
done
