#!/usr/bin/env bash
# Every test: `colcon test` of all packages in ros2_ws (pytest via colcon), `colcon test-result`,
# a check that colcon really ran pytest (not unittest's "Ran 0 tests"), and pytest of tests/.
# Expects scripts/setup.sh to have run (make test does that).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# Every step runs even when an earlier one failed; the failed steps are listed at the end.
FAILED_STEPS=()
run_step() {
    local name="$1"; shift
    echo "== test: $name"
    if ! "$@"; then
        echo "== test: FAILED: $name" >&2
        FAILED_STEPS+=("$name")
    fi
}

# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export PYTHONDONTWRITEBYTECODE=1

colcon_test() {
    cd "$ROOT/ros2_ws"
    rm -rf build/*/pytest.xml build/*/test_results
    # Test failures are reported by colcon test-result; this fails only when colcon itself does.
    colcon test --event-handlers console_cohesion+ status- --pytest-args -p no:cacheprovider --timeout=300 --durations=15
}

colcon_test_result() {
    cd "$ROOT/ros2_ws" && colcon test-result --verbose
}

pytest_ran_in_every_python_package() {
    cd "$ROOT/ros2_ws"
    local pkg_xml pkg report count ok=0
    for pkg_xml in src/*/package.xml; do
        pkg="$(basename "$(dirname "$pkg_xml")")"
        grep -q '<build_type>ament_python</build_type>' "$pkg_xml" || continue
        report="build/$pkg/pytest.xml"
        if [ ! -f "$report" ]; then
            echo "test.sh: $pkg has no $report: colcon did not run pytest" >&2; ok=1; continue
        fi
        count="$(python -c 'import sys, xml.etree.ElementTree as ET; r = ET.parse(sys.argv[1]).getroot(); s = r if r.tag == "testsuite" else r[0]; print(s.get("tests"))' "$report")"
        echo "   $pkg: $count pytest tests"
        [ "$count" -gt 0 ] || { echo "test.sh: $pkg ran 0 tests" >&2; ok=1; }
    done
    return "$ok"
}

cross_package_tests() {
    cd "$ROOT" && python -m pytest -p no:cacheprovider --timeout=300 --durations=15 -q tests/
}

run_step "colcon test (ros2_ws)" colcon_test
run_step "colcon test-result" colcon_test_result
run_step "every ament_python package ran pytest" pytest_ran_in_every_python_package
run_step "pytest tests/ (cross-package)" cross_package_tests

if [ "${#FAILED_STEPS[@]}" -gt 0 ]; then
    printf 'test.sh: FAILED steps: %s\n' "$(IFS=,; echo "${FAILED_STEPS[*]}")" >&2
    exit 1
fi
echo "== test: all passed"
