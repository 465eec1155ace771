"""docker/Dockerfile and docker/compose.yaml agree with requirements/ and the package manifests.

No Docker engine runs here, so the image is never built in these tests; what can be checked
without one is checked: every pin of requirements/python.txt reaches the image (pip, or apt for
the few that must match the ROS binaries), the rosdep keys skipped are keys the packages use, no
end-of-life rosdep key is used, every ROS package the nodes need has a wheel pin (or is vendored)
for the development machines, and compose starts each node with its bringup parameter file.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCKERFILE = (ROOT / "docker" / "Dockerfile").read_text()
COMPOSE = yaml.safe_load((ROOT / "docker" / "compose.yaml").read_text())
PACKAGES = ("ctr_interfaces", "ctr_sim", "ctr_policy", "ctr_bringup")
# Python packages the image takes from apt, with the rosdep key (in a package.xml) or the base image that brings them.
FROM_APT = {"numpy": "python3-numpy", "PyYAML": "python3-yaml", "matplotlib": "python3-matplotlib", "tqdm": "python3-tqdm",
            "pytest": "python3-pytest", "hypothesis": "python3-hypothesis",
            "colcon-common-extensions": "ros:jazzy", "catkin-pkg": "ros:jazzy", "empy": "ros:jazzy", "lark": "ros:jazzy"}
# rosdep keys that ros/rosdistro's rosdep/python.yaml marks end-of-life (snapshot of 2026-08-22, commit 8468e88).
EOL_KEYS = {"python3-pytorch-pip", "python-pytorch-pip"}
# skipped rosdep key -> the pinned pip package that replaces it
SKIPPED_BY = {"python3-torch": "torch", "python3-gymnasium-pip": "gymnasium", "mcap-ros2-support": "mcap-ros2-support"}


def _pins(path: Path) -> dict[str, str]:
    pins = {}
    for line in path.read_text().splitlines():
        m = re.match(r"^([A-Za-z0-9_.\[\]-]+)==([^\s#]+)", line.strip())
        if m:
            pins[m.group(1)] = m.group(2)
    return pins


def _deps(pkg: str) -> set[str]:
    root = ET.parse(ROOT / "ros2_ws" / "src" / pkg / "package.xml").getroot()
    return {e.text.strip() for e in root if e.tag.endswith("depend")}


def _excluded_from_pip() -> set[str]:
    m = re.search(r"grep -v -E '\^\(([^)]*)\)==' requirements/python.txt", DOCKERFILE)
    assert m, "the Dockerfile's pip step must install requirements/python.txt minus an explicit apt list"
    return set(m.group(1).split("|"))


def test_every_python_pin_reaches_the_image():
    pins = _pins(ROOT / "requirements" / "python.txt")
    excluded = _excluded_from_pip()
    assert excluded == set(FROM_APT), "the apt list of the Dockerfile and of this test differ"
    for name in ("optuna", "sqlalchemy", "numba", "torch", "gymnasium", "mcap"):
        assert name in pins and name not in excluded, name
    keys = set().union(*(_deps(p) for p in PACKAGES))
    for name, source in FROM_APT.items():
        assert source == "ros:jazzy" or source in keys, f"{name}: comes from apt, but no package.xml names {source}"
    assert "--extra-index-url https://download.pytorch.org/whl/cpu" in DOCKERFILE  # torch's CPU build


def test_rosdep_keys_exist_and_the_skipped_ones_are_pinned():
    keys = set().union(*(_deps(p) for p in PACKAGES))
    assert not keys & EOL_KEYS, f"end-of-life rosdep keys: {sorted(keys & EOL_KEYS)}"
    skipped = set(re.search(r'--skip-keys "([^"]*)"', DOCKERFILE).group(1).split())
    assert skipped <= keys, f"skip-keys the packages do not use: {sorted(skipped - keys)}"
    pins = _pins(ROOT / "requirements" / "python.txt")
    for key in skipped:
        assert SKIPPED_BY[key] in pins and SKIPPED_BY[key] not in _excluded_from_pip(), key


def test_every_ros_dependency_has_a_wheel_pin_or_is_vendored():
    wheels = {name.split("[")[0].removeprefix("ros-jazzy-").replace("-", "_") for name in _pins(ROOT / "requirements" / "ros-jazzy.txt")}
    vendored = {p.name for p in (ROOT / "vendor").iterdir() if (p / "package.xml").is_file()}
    ours = set(PACKAGES)
    full_install_only = {"launch", "launch_ros"}  # no wheels (shared ROS2_WHEELS.md); ctr_bringup's launch files
    for pkg in PACKAGES:
        for dep in _deps(pkg):
            if dep.startswith("python3-") or dep in ("mcap-ros2-support",) or dep in ours | full_install_only:
                continue
            assert dep in wheels | vendored, f"{pkg}: {dep} has no ros-jazzy-* pin in requirements/ros-jazzy.txt"


def test_compose_runs_each_node_with_its_bringup_parameter_file():
    config = ROOT / "ros2_ws" / "src" / "ctr_bringup" / "config"
    seen = set()
    for name, service in COMPOSE["services"].items():
        command = service["command"]
        assert command[:2] == ["ros2", "run"], name
        node = command[3]
        i = command.index("--params-file")
        installed = command[i + 1]
        assert installed == f"/ws/install/ctr_bringup/share/ctr_bringup/config/{node.removesuffix('_node')}.yaml", name
        assert (config / Path(installed).name).is_file(), installed
        seen.add(node)
    assert seen == {"sim_node", "policy_node"}
    text = (ROOT / "docker" / "compose.yaml").read_text()
    assert "ros2 topic pub --once /goal" in text and "ros2 action send_goal" in text  # a documented way to send goals
