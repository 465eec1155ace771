#!/usr/bin/env bash
# Runs CMD [ARGS...] with this machine's training and evaluation processes stopped (SIGSTOP) and continues them
# afterwards (SIGCONT, also when CMD fails or is interrupted), so that a benchmark sees an otherwise idle machine.
# A run script puts itself under it with one line at its top:
#   [ -n "${CTR_PAUSED:-}" ] || exec bash benchmarks/paused.sh bash "$0" "$@"
#   bash benchmarks/paused.sh python benchmarks/bench_inference.py   (from the repository root)
set -euo pipefail
[ $# -ge 1 ] || { echo "usage: bash benchmarks/paused.sh CMD [ARGS...]" >&2; exit 2; }
# Python processes only (the command line starts with the interpreter), so this script, its subshells and its
# callers never match; a process that has ended meanwhile is skipped.
pids=$(pgrep -f '^[^ ]*python[0-9.]* .*(ctr_policy\.learning\.train|ctr_policy\.evaluate|ctr_policy\.robustness|benchmarks/sample_efficiency\.py)' || true)
[ -n "$pids" ] && { kill -STOP $pids 2>/dev/null || true; }
trap '[ -n "$pids" ] && { kill -CONT $pids 2>/dev/null || true; }' EXIT
[ -n "$pids" ] && echo "paused.sh: stopped $(echo $pids | wc -w) training / evaluation processes for the run" >&2
CTR_PAUSED=1 "$@"
