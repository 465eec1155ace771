"""The built workspace looks the way `ros2 run`, ament and a full ROS 2 install expect."""

from __future__ import annotations

import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_package_share_directory, get_packages_with_prefixes

ROOT = Path(__file__).resolve().parents[1]
INSTALL = ROOT / "ros2_ws" / "install"
PACKAGES = ("ctr_interfaces", "ctr_sim", "ctr_policy", "ctr_bringup")


@pytest.mark.parametrize("pkg", PACKAGES)
def test_packages_are_in_the_ament_index_of_the_workspace(pkg):
    prefixes = get_packages_with_prefixes()
    assert pkg in prefixes
    assert Path(prefixes[pkg]) == INSTALL / pkg
    assert (INSTALL / pkg / "share" / "ament_index" / "resource_index" / "packages" / pkg).is_file()
    assert (Path(get_package_share_directory(pkg)) / "package.xml").is_file()


def test_sim_node_is_where_ros2_run_looks():
    exe = Path(get_package_prefix("ctr_sim")) / "lib" / "ctr_sim" / "sim_node"
    assert exe.is_file() and os.access(exe, os.X_OK)
    first_line = exe.read_text().splitlines()[0]
    assert first_line.startswith("#!") and "python" in first_line


def test_tube_configs_are_installed_and_load():
    from ctr_sim.core.kinematics import load_tubes_yaml, paper_tubes

    config = Path(get_package_share_directory("ctr_sim")) / "config"
    for n in (2, 3, 4):
        assert load_tubes_yaml(config / f"paper{n}.yaml") == paper_tubes(n)


def test_interface_definitions_are_installed():
    share = Path(get_package_share_directory("ctr_interfaces"))
    for rel in ("msg/JointDelta.msg", "msg/RobotState.msg", "msg/TrainingStep.msg", "srv/ResetRobot.srv", "srv/SetJoints.srv",
                "srv/SampleGoal.srv", "action/ReachGoal.action", "action/FollowPath.action"):
        assert (share / rel).is_file(), rel
    # rosbag2 and ros2 interface look types up through this ament index entry.
    index = INSTALL / "ctr_interfaces" / "share" / "ament_index" / "resource_index" / "rosidl_interfaces" / "ctr_interfaces"
    assert "msg/JointDelta.msg" in index.read_text()


# Every dependency must be a ROS package or a rosdep key, for `rosdep install`. These keys were looked
# up by hand in ros/rosdistro's rosdep/python.yaml (snapshot of 2026-08-22): rosdep cannot be
# queried offline here. mcap has no key of its own; the mcap-ros2-support key installs it.
# python3-pytorch-pip is an end-of-life alias there (migrate_eol_2025_04_30, torch + torchvision): python3-torch.
ROSDEP_NAMES = {
    "python3-numpy", "python3-yaml", "python3-pytest", "python3-hypothesis", "python3-matplotlib", "python3-torch",
    "python3-tqdm", "python3-gymnasium-pip", "mcap-ros2-support",
    # ROS packages that a full install has and the wheels do not (ctr_bringup's launch files need them).
    "launch", "launch_ros",
}


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_xml_is_format_3_with_resolvable_dependencies(pkg):
    root = ET.parse(ROOT / "ros2_ws" / "src" / pkg / "package.xml").getroot()
    assert root.get("format") == "3"
    deps = [e.text for e in root if e.tag.endswith("depend")]
    assert deps
    ros_packages = set(get_packages_with_prefixes()) | {"ament_cmake", "rosidl_default_generators", "rosidl_default_runtime"}
    for dep in deps:
        assert dep in ros_packages or dep in ROSDEP_NAMES, f"{pkg}: unknown dependency {dep!r}"


def test_imports_need_no_ros_for_the_kinematics():
    code = "import sys, ctr_sim.core.kinematics, ctr_sim.driver.command_validation; sys.exit('rclpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], timeout=60).returncode == 0
