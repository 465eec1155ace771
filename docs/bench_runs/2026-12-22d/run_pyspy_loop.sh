#!/usr/bin/env bash
# Where the two nodes' main threads spend the 1 kHz loop: py-spy (0.4.0, native frames) on sim_node and policy_node
# for 6 s of a 20 s loop on robot_state, training paused. py-spy is a profiling tool, not a dependency of the package:
#   pip download py-spy==0.4.0 --no-deps -d /tmp/pyspy_dl && mkdir /tmp/pyspy && cd /tmp/pyspy && python3 -m zipfile -e /tmp/pyspy_dl/py_spy-*.whl .
# then from the repository root: source scripts/env.sh && bash docs/bench_runs/2026-12-22d/run_pyspy_loop.sh
# (sampling costs the 2 cores too: the loop ran at 315 Hz during it). Summary: python docs/bench_runs/2026-12-22d/pyspy_summary.py
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
out=docs/bench_runs/2026-12-22d
SPY=${SPY:-/tmp/pyspy/py_spy-0.4.0.data/scripts/py-spy}
python benchmarks/bench_control_loop.py --tubes paper3 --seconds 20 --executor events --state-topic robot_state > $out/pyspy_loop.txt 2>&1 &
for i in $(seq 60); do P=$(pgrep -f "lib/ctr_policy/policy_node" | head -1); S=$(pgrep -f "lib/ctr_sim/sim_node" | head -1); [ -n "$P" ] && [ -n "$S" ] && break; sleep 0.5; done
sleep 12  # past the nodes' start-up and into the goal
$SPY record --native -r 200 -d 6 -f raw -o $out/pyspy_policy_node_raw.txt -p "$P" > /dev/null 2>&1 &
$SPY record --native -r 200 -d 6 -f raw -o $out/pyspy_sim_node_raw.txt -p "$S" > /dev/null 2>&1 &
wait
