#!/usr/bin/env bash
# Every test: `colcon test` of all packages in ros2_ws (pytest via colcon), `colcon test-result`,
# a check that colcon really ran pytest (not unittest's "Ran 0 tests"), and pytest of tests/.
# Expects scripts/setup.sh to have run (make test does that).
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
STEP="start"
trap 'echo "test.sh: FAILED in step \"$STEP\"" >&2' ERR
step() { STEP="$1"; echo "== test: $STEP"; }

# shellcheck disable=SC1091
source "$ROOT/scripts/env.sh"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export PYTHONDONTWRITEBYTECODE=1

step "colcon test (ros2_ws)"
cd "$ROOT/ros2_ws"
rm -rf build/*/pytest.xml build/*/test_results
colcon test --event-handlers console_cohesion+ status- \
    --pytest-args -p no:cacheprovider --timeout=300  # test failures are reported by test-result below

step "colcon test-result"
colcon test-result --verbose

step "every ament_python package ran pytest"
for pkg_xml in src/*/package.xml; do
    pkg="$(basename "$(dirname "$pkg_xml")")"
    grep -q '<build_type>ament_python</build_type>' "$pkg_xml" || continue
    report="build/$pkg/pytest.xml"
    [ -f "$report" ] || { echo "test.sh: $pkg has no $report: colcon did not run pytest" >&2; false; }
    count="$(python -c 'import sys, xml.etree.ElementTree as ET; r = ET.parse(sys.argv[1]).getroot(); s = r if r.tag == "testsuite" else r[0]; print(s.get("tests"))' "$report")"
    echo "   $pkg: $count pytest tests"
    [ "$count" -gt 0 ] || { echo "test.sh: $pkg ran 0 tests" >&2; false; }
done

step "pytest tests/ (cross-package)"
cd "$ROOT"
python -m pytest -p no:cacheprovider --timeout=300 -q tests/

STEP="done"
echo "== test: all passed"
