#!/usr/bin/env bash
# The eleventh session's 1 kHz loop runs (2026-12-22c/run_loop_final.sh: three runs of 10 s, events executor, 3 tubes,
# no display, training paused) again at the twelfth session's start, output here. From the repository root:
#   source scripts/env.sh && export PYTHONPATH=$PWD/ros2_ws/src/ctr_policy:$PWD/ros2_ws/src/ctr_sim:$PYTHONPATH
#   bash docs/bench_runs/2026-12-22d/run_loop_idle.sh
OUT=docs/bench_runs/2026-12-22d exec bash docs/bench_runs/2026-12-22c/run_loop_final.sh "$@"
