# Source this file (bash) to use the built workspace: `source scripts/env.sh`.
# Puts the virtual environment and ros2_ws/install on the paths and keeps DDS discovery on this
# machine, with the workspace's ROS_DOMAIN_ID unless one is set already (below).
_CTR_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export AMENT_PREFIX_PATH="$_CTR_ROOT/.venv"
export CMAKE_PREFIX_PATH="$_CTR_ROOT/.venv"
export VIRTUAL_ENV="$_CTR_ROOT/.venv"
case ":$PATH:" in *":$_CTR_ROOT/.venv/bin:"*) ;; *) export PATH="$_CTR_ROOT/.venv/bin:$PATH" ;; esac
if [ -f "$_CTR_ROOT/ros2_ws/install/setup.bash" ]; then
    # colcon's setup.bash reads unset variables: relax `set -u` while sourcing it.
    case $- in *u*) _CTR_NOUNSET=1; set +u ;; *) _CTR_NOUNSET= ;; esac
    # shellcheck disable=SC1091
    source "$_CTR_ROOT/ros2_ws/install/setup.bash"
    [ -n "$_CTR_NOUNSET" ] && set -u
    unset _CTR_NOUNSET
    # The executables (ctr, ctr_cli, sim_node, policy_node, ...) on PATH: what `ros2 run` would find.
    for _CTR_LIB in "$_CTR_ROOT"/ros2_ws/install/*/lib/*/; do
        case ":$PATH:" in *":${_CTR_LIB%/}:"*) ;; *) export PATH="${_CTR_LIB%/}:$PATH" ;; esac
    done
    unset _CTR_LIB
else
    echo "env.sh: ros2_ws/install/setup.bash missing; run scripts/setup.sh first" >&2
fi
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
# One domain per workspace (every shell that sources this file from the same checkout sees the same
# graph: sim_node in one terminal, ctr in another), 1..100 from the checkout's path, unless one is
# exported first (CTR_DOMAIN_PER_SHELL=1: one of its own per shell, as before).
if [ -z "${ROS_DOMAIN_ID:-}" ]; then
    if [ -n "${CTR_DOMAIN_PER_SHELL:-}" ]; then
        export ROS_DOMAIN_ID=$(( $$ % 100 + 1 ))
    else
        export ROS_DOMAIN_ID=$(( $(printf '%s' "$_CTR_ROOT" | cksum | cut -d' ' -f1) % 100 + 1 ))
    fi
fi
unset _CTR_ROOT
