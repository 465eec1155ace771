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
    return [line for line in lines if line and not line.startswith(("#", "```", "<!--", "PIDS+=", "RECORDER=", "wait_for_line"))
            and not line.startswith("kill -INT")]


def test_the_doc_lists_the_commands_of_the_script():
    doc = _commands((ROOT / "docs" / "ros_graph.md").read_text())
    script = [re.sub(r"\s*&$", " &", line) for line in _commands((ROOT / "scripts" / "ros_walk.sh").read_text())]
    assert doc == script


@pytest.mark.timeout(400)
def test_the_walk_runs_and_the_tip_moves(tmp_path, domain_id):
    out = tmp_path / "walk"
    run = subprocess.run(["bash", "scripts/ros_walk.sh", str(out)], cwd=ROOT, env=ros_env(domain_id), capture_output=True, text=True,
                         timeout=380)
    assert run.returncode == 0, run.stdout[-3000:] + run.stderr[-3000:]
    assert "world -> ctr_base: translation (0.000000, 0.000000, 0.000000)" in run.stdout
    assert "reached" in run.stdout
    before = (out / "tip_before.txt").read_text()
    after = (out / "tip_after.txt").read_text()
    assert before.startswith("ctr_base -> ctr_tip") and after.startswith("ctr_base -> ctr_tip") and before != after
    for topic in ("/tf", "/tf_static", "/robot_markers", "/goal_markers", "/current_goal", "/joint_delta", "/tip_pose"):
        assert topic in run.stdout, f"{topic} not in the bag summary"
    for png in ("rviz.png", "foxglove.png"):
        assert (out / png).stat().st_size > 10_000
