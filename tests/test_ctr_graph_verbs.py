"""``ctr``'s graph verbs against a namespaced sim_node: node/topic lists, param list/get, echo of any topic, --ros-args."""

from __future__ import annotations

import subprocess

import pytest

pytest.importorskip("rclpy")

from ctr_policy.testing.processes import NodeProcess  # noqa: E402
from ctr_sim.testing import installed_executable, ros_env  # noqa: E402

pytestmark = pytest.mark.timeout(300)


def _ctr(domain_id: int, *args: str, timeout_s: float = 90.0) -> subprocess.CompletedProcess:
    return subprocess.run([str(installed_executable("ctr_policy", "ctr")), *args], env=ros_env(domain_id), capture_output=True,
                          text=True, timeout=timeout_s)


@pytest.fixture
def robot1(tmp_path, domain_id):
    sim = NodeProcess("ctr_sim", "sim_node", {"tubes": "paper2", "frame_prefix": "robot1/", "rate_hz": 20.0}, domain_id,
                      tmp_path / "sim_node.log", ros_args=["-r", "__ns:=/robot1"])
    try:
        up = _ctr(domain_id, "param-get", "robot1/sim_node", "rate_hz", "--wait-s", "60")
        assert up.returncode == 0, up.stderr + sim.log_text()
        assert up.stdout.strip() == "rate_hz: 20.0"
        yield domain_id
    finally:
        sim.stop()


def test_lists_params_and_echo_reach_the_namespaced_robot(robot1):
    nodes = _ctr(robot1, "node-list", "--wait-s", "30")
    assert "/robot1/sim_node" in nodes.stdout.split(), nodes.stdout
    topics = _ctr(robot1, "topic-list", "--wait-s", "30")
    assert "/robot1/joint_states [sensor_msgs/msg/JointState]" in topics.stdout
    assert "/diagnostics [diagnostic_msgs/msg/DiagnosticArray]" in topics.stdout
    params = _ctr(robot1, "param-list", "robot1/sim_node")
    assert {"rate_hz", "frame_prefix", "base_xyz_m"} <= set(params.stdout.split())
    missing = _ctr(robot1, "param-get", "robot1/sim_node", "no_such_parameter")
    assert missing.returncode == 1 and "has no parameter 'no_such_parameter'" in missing.stderr
    # echo: a relative name through --ros-args (the namespace), and absolute names of any type
    state = _ctr(robot1, "echo", "joint_states", "-n", "1", "--ros-args", "-r", "__ns:=/robot1")
    assert state.returncode == 0 and "tube_1_rotation" in state.stdout and "frame_id: robot1/ctr_base" in state.stdout
    diagnostics = _ctr(robot1, "echo", "/diagnostics", "-n", "1")
    assert diagnostics.returncode == 0 and "/robot1/sim_node" in diagnostics.stdout and "state_rate_hz" in diagnostics.stdout
    static = _ctr(robot1, "echo", "/tf_static", "-n", "1")  # latched: heard although published long before
    assert static.returncode == 0 and "child_frame_id: robot1/ctr_base" in static.stdout
    nothing = _ctr(robot1, "echo", "/no_such_topic", "--wait-s", "2")
    assert nothing.returncode == 1 and "not on the graph" in nothing.stderr
