"""Goals from any frame, the RViz goal plane, /diagnostics, joint_commands and controllers without a policy.

Real nodes in one process (sim_node with a frame prefix and a base offset in world, policy_node, a
client): the harness's PolicyGraph. The Jacobian controller runs with a policy_path that does not
exist: it needs no policy, so none is read.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

pytestmark = pytest.mark.timeout(240)
LOADED = 60.0
BASE = (0.1, -0.05, 0.02)  # robot1/ctr_base in world (m)


@pytest.fixture
def graph(policy_graph):
    return policy_graph(policy_path="/nonexistent/none.pt", controller="jacobian", frame_prefix="robot1/", sim_seed=5,
                        state_timeout_s=5.0, goal_timeout_s=LOADED, settle_s=0.2,
                        sim_parameters={"frame_prefix": "robot1/", "base_xyz_m": list(BASE)})


def _wait_tf(graph, frame: str) -> None:
    assert graph.client.spin_until(lambda: frame in graph.policy.goal_frames.buffer.frames(), 10.0), frame


def test_a_goal_in_world_is_transformed_into_the_prefixed_base_and_reached(graph):
    _wait_tf(graph, "world")
    sampled = graph.client.sample_goal().goal
    assert sampled.header.frame_id == "robot1/ctr_base"
    goal_base = np.array([sampled.point.x, sampled.point.y, sampled.point.z])
    status, result = graph.client.reach(goal_base + BASE, frame_id="world", timeout_s=LOADED)
    assert status == "succeeded", result.message
    assert math.dist(graph.sim.tip_m, goal_base) <= 5e-3
    assert graph.policy.goal_frames.transformed >= 1


def test_goals_in_frames_without_a_transform_are_refused_with_the_reason(graph):
    _wait_tf(graph, "world")
    status, result = graph.client.reach((0.0, 0.0, 0.1), frame_id="map", timeout_s=5.0)
    assert status == "aborted" and "goal.header.frame_id: no transform from 'map' to 'robot1/ctr_base'" in result.message
    assert "frame 'map' is unknown" in result.message
    # the unprefixed name is another robot's frame, not this one's
    status, result = graph.client.reach((0.0, 0.0, 0.1), frame_id="ctr_base", timeout_s=5.0)
    assert status == "aborted" and "'ctr_base' is unknown" in result.message
    status, result = graph.client.follow([(0.0, 0.0, 0.1)], frame_id="map", timeout_s=5.0)
    assert status == "aborted" and "path.poses[0].header.frame_id: no transform from 'map'" in result.message
    assert graph.sim.commands_applied == 0


def test_a_path_in_world_is_followed_in_the_base(graph):
    _wait_tf(graph, "world")
    goal = graph.client.sample_goal().goal.point
    waypoints = np.array([[goal.x, goal.y, goal.z]] * 2) + BASE
    status, result = graph.client.follow(waypoints, frame_id="world", timeout_s=LOADED)
    assert len(result.followed_tips) == 2, result.message
    followed = np.array([[p.x, p.y, p.z] for p in result.followed_tips])
    assert np.all(np.linalg.norm(followed - (waypoints - BASE), axis=1) <= 2e-3), result.message


def test_rviz_2d_goal_pose_on_the_goal_plane_gets_the_plane_height(graph):
    _wait_tf(graph, "world")
    goal = graph.client.sample_goal().goal.point
    results = graph.client.set_parameters("policy_node", {"goal_plane_z_m": goal.z})
    assert results[0].successful, results[0].reason
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    shown = []
    graph.client.node.create_subscription(PointStamped, "current_goal", shown.append, latched)
    msg = PoseStamped()  # what RViz's "2D Goal Pose" sends with fixed frame robot1/ctr_goal_plane: z = 0
    msg.header.frame_id = "robot1/ctr_goal_plane"
    msg.pose.position.x, msg.pose.position.y = goal.x, goal.y
    msg.pose.orientation.w = 1.0
    graph.publisher(PoseStamped, "goal_pose").publish(msg)
    assert graph.client.spin_until(lambda: shown and shown[-1].point.z == pytest.approx(goal.z), 10.0), graph.policy.last_refusal
    assert shown[-1].header.frame_id == "robot1/ctr_base"
    assert graph.client.spin_until(lambda: graph.policy.task is None and graph.policy.last_outcome.startswith("reached"), LOADED)


def test_diagnostics_report_controller_frames_and_refusals(graph):
    statuses = {}
    graph.client.node.create_subscription(
        DiagnosticArray, "/diagnostics", lambda m: statuses.update({s.name: s for s in m.status}), 10)
    assert graph.client.spin_until(lambda: {"/sim_node", "/policy_node"} <= set(statuses), 5.0), list(statuses)
    values = {kv.key: kv.value for kv in statuses["/policy_node"].values}
    assert values["controller"] == "jacobian" and values["policy_file"] == "" and values["base_frame"] == "robot1/ctr_base"
    sim_values = {kv.key: kv.value for kv in statuses["/sim_node"].values}
    assert float(sim_values["rate_hz"]) == 100.0 and statuses["/sim_node"].hardware_id == "robot1/ctr_base"
    # the achieved rate is measured (the first window holds the start-up; a loaded machine may run below rate_hz)
    assert graph.client.spin_until(lambda: float({kv.key: kv.value for kv in statuses["/sim_node"].values}["state_rate_hz"]) > 0.0, 5.0)
    graph.publish_goal((0.0, 0.0, 0.1), "map")  # a refusal: WARN with the reason in the next second
    assert graph.client.spin_until(lambda: statuses["/policy_node"].level == b"\x01" and "refused" in statuses["/policy_node"].message, 5.0)
    assert "map" in statuses["/policy_node"].message


def test_policy_node_drives_the_sim_through_joint_commands(policy_graph):
    graph = policy_graph(policy_path="/nonexistent/none.pt", controller="jacobian", command_interface="joint_commands",
                         state_timeout_s=5.0, goal_timeout_s=LOADED, settle_s=0.2, sim_seed=7)
    commands = []
    graph.client.node.create_subscription(JointState, "joint_commands", commands.append, 100)
    goal = graph.client.sample_goal().goal.point
    status, result = graph.client.reach((goal.x, goal.y, goal.z), timeout_s=LOADED)
    assert status == "succeeded", result.message
    assert graph.sim.commands_applied > 0 and not graph.deltas  # nothing on joint_delta
    assert commands and list(commands[-1].name) == [f"tube_{i}_{k}" for k in ("rotation", "extension") for i in (1, 2, 3)]
    assert math.dist(graph.sim.tip_m, (goal.x, goal.y, goal.z)) <= 5e-3
