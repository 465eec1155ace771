"""sim_node and policy_node as separate processes (installed executables), driven over DDS.

* end to end: the shipped policy reaches held-out goals (sim_node's ``sample_goal`` with a seed
  used neither in training nor in evaluation) to under 1 mm, at least 4 of 5;
* ``kill -9`` of policy_node: sim_node holds still after its ``command_timeout_s``; a restarted
  policy_node drives the robot again;
* invalid goals (NaN, wrong frame, outside the workspace) are refused and nothing is applied.

The last two need any policy for the tube set, so they use an untrained network
(ctr_policy.testing.policy_factories); only the first needs the shipped policy and skips when its file is missing.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

pytest.importorskip("rclpy")

from ctr_policy.nodes.graph_client import GraphClient  # noqa: E402
from ctr_policy.deploy.policy_paths import default_policy_path  # noqa: E402
from ctr_policy.testing.policy_factories import untrained_policy_file  # noqa: E402
from ctr_policy.testing.processes import NodeProcess  # noqa: E402

pytestmark = pytest.mark.timeout(240)
TUBES = "paper3"
HELD_OUT_SEED = 31_337  # training uses seeds 0..10 and the evaluation set 20_201_000


class Nodes:
    """sim_node + policy_node processes and a client in this process, on the test's domain id."""

    def __init__(self, domain_id: int, tmp_path, policy: str, sim_parameters=None, policy_parameters=None):
        self.domain_id = domain_id
        self.tmp_path = tmp_path
        self.policy_path = policy
        self.policy_parameters = dict(tubes=TUBES, policy_path=policy, **(policy_parameters or {}))
        self.sim = NodeProcess("ctr_sim", "sim_node", dict(tubes=TUBES, seed=HELD_OUT_SEED, **(sim_parameters or {})),
                               self.domain_id, tmp_path / "sim_node.log")
        self.policy = self.start_policy()
        self.client = GraphClient("test_closed_loop", domain_id=self.domain_id)
        self.joints: list = []
        from sensor_msgs.msg import JointState

        self.client.node.create_subscription(JointState, "joint_states", lambda m: self.joints.append(np.array(m.position)), 50)
        assert self.client.wait_for_server("reach_goal", 90.0), self.policy.log_text()
        assert self.client.spin_until(lambda: self.joints, 30.0), self.sim.log_text()

    def start_policy(self, log_name: str = "policy_node.log") -> NodeProcess:
        return NodeProcess("ctr_policy", "policy_node", self.policy_parameters, self.domain_id, self.tmp_path / log_name)

    def latest_joints(self) -> np.ndarray:
        """The joints of a state published from now on (sim_node publishes at 100 Hz)."""
        count = len(self.joints)
        assert self.client.spin_until(lambda: len(self.joints) > count, 10.0), self.sim.log_text()
        return self.joints[-1].copy()

    def publish_goal(self, xyz, frame="ctr_base") -> None:
        from geometry_msgs.msg import PointStamped
        from rclpy.qos import QoSProfile

        if not hasattr(self, "_goal_pub"):
            self._goal_pub = self.client.node.create_publisher(PointStamped, "goal", QoSProfile(depth=10))
        assert self.client.spin_until(lambda: self._goal_pub.get_subscription_count() > 0, 30.0)
        msg = PointStamped()
        msg.header.frame_id = frame
        msg.header.stamp = self.client.node.get_clock().now().to_msg()
        msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
        self._goal_pub.publish(msg)

    def close(self) -> None:
        self.client.close()
        self.policy.stop()
        self.sim.stop()


@pytest.fixture
def untrained(tmp_path):
    return untrained_policy_file(tmp_path / "untrained_paper3.pt")


E2E_GOALS = 5
E2E_MIN_REACHED = 4  # the shipped 3-tube policy reaches 99.7 % of held-out goals offline (docs/learning.md); one miss allowed for timing over DDS


@pytest.mark.parametrize("executor", ["single_threaded", "events"])
def test_shipped_policy_reaches_held_out_goals_under_1mm(tmp_path, domain_id, executor):
    """Each goal is reached (as sim_node itself reports the tip) to < 1 mm, or the action says it failed;
    with either executor of both nodes (ctr_sim.ros_common.executors), and both nodes stop on SIGINT."""
    policy = default_policy_path(3)
    if not policy.exists():
        pytest.skip(f"shipped policy {policy} is missing (train it and rebuild the workspace)")
    nodes = Nodes(domain_id, tmp_path, str(policy), sim_parameters={"executor": executor}, policy_parameters={"executor": executor})
    try:
        reached = []
        for _ in range(E2E_GOALS):
            goal = nodes.client.sample_goal().goal.point
            status, result = nodes.client.reach((goal.x, goal.y, goal.z), tolerance_m=1e-3, timeout_s=15.0)
            tip = nodes.client.collect("tip_pose", 1)[0].pose.position
            sim_error_m = math.dist((tip.x, tip.y, tip.z), (goal.x, goal.y, goal.z))
            if status == "succeeded" and result.success:
                assert result.final_error_m < 1e-3
                assert sim_error_m < 1e-3  # as sim_node reports it, not only as policy_node saw it
            else:  # not reached: the action says so (status and result agree, with a reason)
                assert status != "succeeded" and not result.success and result.message, (status, result)
            reached.append(bool(result.success))
        assert sum(reached) >= E2E_MIN_REACHED, f"reached {reached}\n{nodes.policy.log_text()}"
        for process in (nodes.sim, nodes.policy):
            assert f"spinning with the {executor} executor" in process.log_text()
    finally:
        nodes.close()
    # SIGINT (NodeProcess.stop) ended both within its grace period, quietly: exit 0, not SIGKILL
    assert (nodes.sim.process.returncode, nodes.policy.process.returncode) == (0, 0), (nodes.sim.log_text(), nodes.policy.log_text())


def test_kill_9_of_policy_node_leaves_the_robot_still_and_a_restart_takes_over(tmp_path, domain_id, untrained):
    command_timeout_s = 0.5
    nodes = Nodes(domain_id, tmp_path, untrained, sim_parameters={"command_timeout_s": command_timeout_s})
    try:
        goal = nodes.client.sample_goal().goal.point
        start = nodes.latest_joints()
        nodes.publish_goal((goal.x, goal.y, goal.z))
        assert nodes.client.spin_until(lambda: not np.array_equal(nodes.joints[-1], start), 15.0), "policy_node never moved the robot"

        holds = nodes.sim.log_text().count("holding still")
        nodes.policy.kill9()
        # the event: sim_node's command timeout has passed without a command (it logs that it holds still)
        assert nodes.client.spin_until(lambda: nodes.sim.log_text().count("holding still") > holds, 30.0), nodes.sim.log_text()
        held = nodes.latest_joints()
        count = len(nodes.joints)
        # alive (100 Hz): 50 more states, waited for as an event (a 1.5 s window failed under load)
        assert nodes.client.spin_until(lambda: len(nodes.joints) > count + 50, 30.0), "sim_node stopped publishing"
        for joints in nodes.joints[count:]:
            np.testing.assert_array_equal(joints, held)  # holds still

        nodes.policy = nodes.start_policy("policy_node_restarted.log")
        assert nodes.client.wait_for_server("reach_goal", 90.0), nodes.policy.log_text()
        # The killed node's subscription lingers in discovery for a while, so the goal is
        # re-sent until the new node has matched it and moves the robot.
        moved = False
        for _ in range(30):
            nodes.publish_goal((goal.x, goal.y, goal.z))
            if nodes.client.spin_until(lambda: not np.array_equal(nodes.joints[-1], held), 0.5):
                moved = True
                break
        assert moved, nodes.policy.log_text()
    finally:
        nodes.close()


def test_invalid_goals_are_refused_with_nothing_applied(tmp_path, domain_id, untrained):
    nodes = Nodes(domain_id, tmp_path, untrained)
    try:
        before = nodes.latest_joints()
        cases = [((math.nan, 0.0, 0.1), "ctr_base", "goal.point.x: must be finite"),
                 ((0.02, 0.0, 0.12), "map", "goal.header.frame_id: no transform from 'map' to 'ctr_base'"),
                 ((0.0, 0.0, 0.5), "ctr_base", "outside the workspace")]
        for xyz, frame, text in cases:
            # the topic goal: its refusal is in the node's log before the action goal is sent (the log
            # is throttled per refused field, so the action's refusal of the same field shows in its result)
            nodes.publish_goal(xyz, frame)
            assert nodes.client.spin_until(lambda: text in nodes.policy.log_text(), 10.0), nodes.policy.log_text()
            status, result = nodes.client.reach(xyz, frame_id=frame, timeout_s=5.0)
            assert status == "aborted" and not result.success and text in result.message, result.message
        nodes.client.spin_for(1.0)  # a window under test: the robot may not move in it
        for joints in nodes.joints[-50:]:
            np.testing.assert_array_equal(joints, before)
    finally:
        nodes.close()
