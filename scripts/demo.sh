#!/usr/bin/env bash
# The main job (the README's first command runs it through `make demo`): start the installed
# sim_node, drive it through a scripted joint-delta sequence over topics and print the tip
# positions it reports. Swap the last line to change the main job.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
exec python "$ROOT/scripts/sim_demo.py" "$@"
