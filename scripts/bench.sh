#!/usr/bin/env bash
# Benchmarks (figures, not pass/fail): batched kinematics, sim_node's sustained rate, and the
# sim_node <-> policy_node closed loop (latency, command rate; needs the shipped policy).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
python "$ROOT/benchmarks/bench_kinematics.py"
python "$ROOT/benchmarks/bench_sim_node_rate.py"
python "$ROOT/benchmarks/bench_sim_display.py"
python "$ROOT/benchmarks/bench_state_messages.py"
python "$ROOT/benchmarks/bench_learner.py" --twin-critics  # the trainer default
python "$ROOT/benchmarks/bench_learner.py" --twin-critics --td3 --tubes 2  # the 3 x 128 recipe of the budget100k runs
python "$ROOT/benchmarks/bench_learner.py" --twin-critics --td3 --tubes 3 --hidden 256,256,256 --policy-average-tau 0.0002 --action-l2 0.1  # the shipped policies' sizes and recipe
python "$ROOT/benchmarks/bench_learner.py"  # one critic, as in the paper
python "$ROOT/benchmarks/bench_closed_loop.py"
