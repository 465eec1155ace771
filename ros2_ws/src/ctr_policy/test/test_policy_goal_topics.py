"""RViz goal topics (goal_pose, clicked_point), the current goal / markers, and one controller per joint_delta.

Real nodes in one process (sim_node, policy_node with the Jacobian stand-in policy, a client), as
test_policy_node.py: the harness's PolicyGraph and stand-in policy (ctr_policy.testing).
"""

from __future__ import annotations

import math

import pytest

rclpy = pytest.importorskip("rclpy")

from ctr_interfaces.msg import JointDelta  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

pytestmark = pytest.mark.timeout(240)
LOADED = 60.0  # s: generous deadlines; the waits end on the event, so they cost nothing when it comes


@pytest.fixture
def graph(stand_in_policy, policy_graph):
    # A wide state timeout: on a loaded machine the in-process sim can lag the policy by more than 0.5 s.
    return policy_graph(policy_path="stand-in", sim_seed=99, state_timeout_s=5.0, goal_timeout_s=LOADED, settle_s=0.2)


def _pose(xyz, frame="ctr_base"):
    msg = PoseStamped()
    msg.header.frame_id = frame
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = (float(v) for v in xyz)
    msg.pose.orientation.z, msg.pose.orientation.w = 0.6, 0.8  # ignored: only the position is a goal
    return msg


def _point(xyz, frame="ctr_base"):
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
    return msg


@pytest.mark.parametrize("topic", ["goal_pose", "clicked_point"])
def test_rviz_goal_topics_are_reached(graph, topic):
    goal = graph.client.sample_goal().goal.point
    xyz = (goal.x, goal.y, goal.z)
    msg_type, make = (PoseStamped, _pose) if topic == "goal_pose" else (PointStamped, _point)
    graph.publisher(msg_type, topic).publish(make(xyz))
    assert graph.client.spin_until(lambda: graph.policy.commands_sent > 0 and graph.policy.task is None, LOADED)
    assert graph.policy.last_outcome.startswith("reached"), graph.policy.last_outcome
    # Reached by the policy's own measure (1 mm); the sim may still apply a command or two that were in
    # flight when a loaded machine delayed it (policy_node's settle_s), hence the wider bound here.
    assert math.dist(graph.sim.tip_m, xyz) <= 5e-3


def test_rviz_goals_are_refused_with_the_field_named(graph):
    pose_pub = graph.publisher(PoseStamped, "goal_pose")
    pose_pub.publish(_pose((0.0, 0.0, 0.1), frame="map"))
    assert graph.client.spin_until(lambda: "goal_pose.header.frame_id" in graph.policy.last_refusal, 10.0)
    pose_pub.publish(_pose((math.nan, 0.0, 0.1)))
    assert graph.client.spin_until(lambda: "goal_pose.pose.position.x" in graph.policy.last_refusal, 10.0)
    point_pub = graph.publisher(PointStamped, "clicked_point")
    point_pub.publish(_point((0.5, 0.5, 0.5)))
    assert graph.client.spin_until(lambda: "clicked_point.point" in graph.policy.last_refusal
                                   and "outside the workspace" in graph.policy.last_refusal, 10.0)
    graph.client.spin_for(0.2)  # a window under test: no command may be sent in it
    assert graph.policy.commands_sent == 0 and graph.policy.task is None  # the node kept running, idle


def test_current_goal_and_goal_markers_show_the_goal(graph):
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    goals, markers = [], []
    graph.client.node.create_subscription(PointStamped, "current_goal", goals.append, latched)
    graph.client.node.create_subscription(MarkerArray, "goal_markers", markers.append, latched)
    goal = graph.client.sample_goal().goal.point
    graph.publish_goal((goal.x, goal.y, goal.z))
    assert graph.client.spin_until(lambda: goals and markers, 10.0)
    assert (goals[-1].point.x, goals[-1].point.y, goals[-1].point.z) == pytest.approx((goal.x, goal.y, goal.z))
    sphere = next(m for m in markers[-1].markers if m.ns == "goal")
    assert sphere.type == Marker.SPHERE and sphere.action == Marker.ADD
    assert sphere.pose.position.z == pytest.approx(goal.z)
    assert next(m for m in markers[-1].markers if m.ns == "path").action == Marker.DELETE


def test_policy_refuses_to_drive_joint_delta_while_another_node_does(graph, ros_context):
    other = Node("other_controller", context=ros_context)
    pub = other.create_publisher(JointDelta, "joint_delta", 10)
    graph.client.executor.add_node(other)
    try:
        assert graph.client.spin_until(lambda: graph.policy.count_publishers("/joint_delta") == 2, 10.0)
        goal = graph.client.sample_goal().goal.point
        graph.publish_goal((goal.x, goal.y, goal.z))
        assert graph.client.spin_until(lambda: "/other_controller" in graph.policy.last_refusal, 10.0)
        assert "already driven" in graph.policy.last_refusal
        status, result = graph.client.reach((goal.x, goal.y, goal.z), timeout_s=5.0)
        assert status == "aborted" and "/other_controller" in result.message
        assert graph.policy.commands_sent == 0 and graph.sim.commands_applied == 0
    finally:
        graph.client.executor.remove_node(other)
        other.destroy_publisher(pub)
        other.destroy_node()
    # Once the other controller is gone the same goal is accepted and reached.
    assert graph.client.spin_until(lambda: graph.policy.count_publishers("/joint_delta") == 1, 10.0)
    status, result = graph.client.reach((goal.x, goal.y, goal.z), timeout_s=LOADED)
    assert status == "succeeded", result.message


def test_trainer_refuses_to_start_beside_a_policy_node(graph, tmp_path):
    from rclpy.parameter import Parameter

    from ctr_policy.nodes.trainer_node import GraphError, TrainerNode

    trainer = TrainerNode(context=graph.client.context, parameter_overrides=[
        Parameter("tubes", value="paper3"), Parameter("output_dir", value=str(tmp_path)), Parameter("connect_timeout_s", value=10.0)])
    try:
        with pytest.raises(GraphError, match="/policy_node"):
            trainer.wait_for_driver()
        assert trainer.published["/trainer/goal"] == 0 and trainer.published["/joint_delta"] == 0
        # Its goals go to trainer/goal, which policy_node does not take for goals of its own.
        assert graph.policy.count_subscribers("/trainer/goal") == 0
    finally:
        trainer.destroy_node()
