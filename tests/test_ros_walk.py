"""The ROS user's walk of docs/ros_graph.md works as written: scripts/ros_walk.sh runs its commands."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

from ctr_sim.testing import ros_env

ROOT = Path(__file__).resolve().parents[1]


def _commands(text: str) -> list[str]:
    block = text[text.index("# walk:begin") if "# walk:begin" in text else text.index("<!-- walk:begin -->"):]
    block = block[: block.index("walk:end")]
    lines = [line.strip() for line in block.splitlines()]
    return [line for line in lines if line and not line.startswith(("#", "```", "<!--", "PIDS+=", "wait_for_line"))]


def test_the_doc_lists_the_commands_of_the_script():
    doc = _commands((ROOT / "docs" / "ros_graph.md").read_text())
    script = [re.sub(r"\s*&$", " &", line) for line in _commands((ROOT / "scripts" / "ros_walk.sh").read_text())]
    assert doc == script


@pytest.mark.timeout(400)
def test_the_walk_runs_two_robots_with_goals_in_world(tmp_path, domain_id):
    """Two namespaced robots side by side, each reaching its own goal sent in frame world, TF trees apart."""
    out = tmp_path / "walk"
    run = subprocess.run(["bash", "scripts/ros_walk.sh", str(out)], cwd=ROOT, env=ros_env(domain_id), capture_output=True, text=True,
                         timeout=380)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "world -> robot1/ctr_base: translation (0.100000, 0.000000, 0.000000)" in run.stdout
    assert "world -> robot2/ctr_base: translation (-0.100000, 0.000000, 0.000000)" in run.stdout
    assert "rate_hz: 100.0" in run.stdout  # the /** parameter file applied in the namespace
    # each goal, sent in world, became (0.030, -0.006, 0.076) m in its own robot's base frame and was reached
    for robot in ("robot1", "robot2"):
        assert f"goal in {robot}/ctr_base: (0.0300, -0.0060, 0.0760) m" in run.stdout, run.stdout[-3000:]
    assert run.stdout.count(": reached") == 2, run.stdout[-3000:]
    before = (out / "tip_before.txt").read_text()
    after = (out / "tip_after.txt").read_text()
    assert before.startswith("robot1/ctr_base -> robot1/ctr_tip") and after.startswith("robot1/ctr_base -> robot1/ctr_tip")
    assert before != after
    refused = (out / "refused.txt").read_text()
    assert "refused by /robot1/policy_node: goal_pose.header.frame_id: no transform from 'map' to 'robot1/ctr_base'" in refused
    diagnostics = (out / "diagnostics.txt").read_text()
    assert "/robot1/policy_node" in diagnostics or "/robot2/policy_node" in diagnostics
    for topic in ("/tf", "/tf_static", "/robot1/robot_markers", "/robot2/robot_markers", "/robot1/goal_markers",
                  "/robot1/current_goal", "/robot1/joint_delta", "/robot2/joint_delta", "/robot1/tip_pose", "/diagnostics"):
        assert topic in run.stdout, f"{topic} not in the bag summary"
    # TF trees apart: every transform of the bag is world -> robotN/..., or within one robot's frames
    from ctr_policy.bags import read_messages

    edges = set()
    for _topic, _t, msg in read_messages(out / "bag", ["/tf", "/tf_static"], allow_truncated=True):
        edges.update((tr.header.frame_id, tr.child_frame_id) for tr in msg.transforms)
    assert ("robot1/ctr_base", "robot1/ctr_tip") in edges and ("robot2/ctr_base", "robot2/ctr_tip") in edges
    for parent, child in edges:
        robot = child.split("/")[0]
        assert robot in ("robot1", "robot2") and (parent == "world" or parent.split("/")[0] == robot), (parent, child)
    for png in ("rviz.png", "foxglove.png"):
        assert (out / png).stat().st_size > 10_000
