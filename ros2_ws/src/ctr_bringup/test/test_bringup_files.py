"""The package's own files are well formed (colcon test of ctr_bringup; no ROS graph needed).

What the files name is checked against the installed nodes by tests/test_launch_files.py (every
executable, parameter name and value); here: each file parses, has the layout its tool expects,
and each file a launch file names exists in this package.
"""

from __future__ import annotations

import ast
import json
from pathlib import Path

import pytest
import yaml

PACKAGE = Path(__file__).resolve().parents[1]
LAUNCH_FILES = sorted((PACKAGE / "launch").glob("*.launch.py"))
CONFIG_FILES = sorted((PACKAGE / "config").glob("*.yaml"))


def test_the_package_ships_launch_and_parameter_files():
    assert {p.name for p in LAUNCH_FILES} >= {"sim_policy.launch.py", "sim_trainer.launch.py"}
    assert {p.name for p in CONFIG_FILES} >= {"sim.yaml", "policy.yaml", "trainer.yaml"}


@pytest.mark.parametrize("path", CONFIG_FILES, ids=lambda p: p.name)
def test_parameter_files_have_the_ros2_layout(path):
    data = yaml.safe_load(path.read_text())
    assert isinstance(data, dict) and data, path
    for node, section in data.items():
        assert isinstance(section, dict) and set(section) == {"ros__parameters"}, (node, section)
        parameters = section["ros__parameters"]
        assert parameters, node
        for name, value in parameters.items():
            assert isinstance(name, str) and name.isidentifier(), name
            assert isinstance(value, (bool, int, float, str, list)), (name, value)
            if isinstance(value, list):  # ROS parameter arrays hold one type
                assert len({type(v) for v in value}) <= 1, (name, value)


@pytest.mark.parametrize("path", LAUNCH_FILES, ids=lambda p: p.name)
def test_launch_files_define_a_description_and_name_existing_files(path):
    tree = ast.parse(path.read_text(), filename=str(path))
    assert any(isinstance(n, ast.FunctionDef) and n.name == "generate_launch_description" for n in tree.body)
    # PathJoinSubstitution([share, "config", "sim.yaml"]) and the like: the folder/file pairs
    named = []
    for node in ast.walk(tree):
        if isinstance(node, ast.List):
            strings = [e.value for e in node.elts if isinstance(e, ast.Constant) and isinstance(e.value, str)]
            if len(strings) == 2 and strings[0] in ("config", "rviz", "foxglove"):
                named.append(PACKAGE / strings[0] / strings[1])
    assert named, "a launch file without a parameter file"
    for file in named:
        assert file.is_file(), f"{path.name} names {file.relative_to(PACKAGE)}, which does not exist"


def test_rviz_config_uses_the_robot_frames_and_topics():
    text = (PACKAGE / "rviz" / "ctr.rviz").read_text()
    config = yaml.safe_load(text)
    # the goal-plane convention: 2-D goal tools and the grid in policy_node's ctr_goal_plane (3-D goals)
    assert config["Visualization Manager"]["Global Options"]["Fixed Frame"] == "ctr_goal_plane"
    for topic in ("/robot_markers", "/goal_pose"):
        assert topic in text, topic


def test_foxglove_layout_is_json_with_the_robot_topics():
    text = (PACKAGE / "foxglove" / "ctr_layout.json").read_text()
    layout = json.loads(text)
    assert "layout" in layout and layout["configById"]
    for topic in ("/robot_markers", "/tip_pose", "/joint_states", "/diagnostics"):
        assert topic in text, topic
    # the goal-plane convention: Foxglove's publish tools click on the display frame's z = 0 plane
    assert layout["configById"]["3D!ctr"]["followTf"] == "ctr_goal_plane"
