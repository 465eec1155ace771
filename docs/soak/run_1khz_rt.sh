#!/usr/bin/env bash
# Two 5-minute soaks of the 1 kHz loop (sim_node rate_hz 1000, policy_node control_rate_hz 1000, events executor, 3 tubes),
# one with normal scheduling and one with realtime_priority 50 on both nodes, one after the other on an idle machine.
#   source scripts/env.sh && bash docs/soak/run_1khz_rt.sh      (repository root)
[ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
set -euo pipefail
for v in default:0 rt50:50; do
  name=${v%%:*}; prio=${v#*:}
  ROS_DOMAIN_ID=${ROS_DOMAIN_ID:-66} python benchmarks/soak.py --minutes 5 --control-rate-hz 1000 --executor events \
    --realtime-priority "$prio" --warmup-s 60 --out "docs/soak/soak5_1khz_$name.json" --log-dir "runs/soak5_1khz_$name" > /dev/null
  echo "$name done"
done
