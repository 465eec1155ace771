#!/usr/bin/env bash
# The main job (the README's first command runs it through `make demo`): start the installed
# sim_node and policy_node with the shipped policy, follow the paper's circle through the
# follow_path action, print the mean tracking error and leave demo_output/ (PNG plot, MCAP bag,
# node logs, result.json). Options go to scripts/demo_policy.py (--tubes, --policy, --shape, ...).
# The scripted sim-only demo of the workspace issue is still there: python scripts/sim_demo.py
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/demo_policy.py" "$@"
