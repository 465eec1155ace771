"""policy_node under bad input, with the shipped 3-tube policy and sim_node in one process.

Each case used to crash the node, hang it or be accepted silently (issue 13): a NaN state during a
goal, a policy producing NaN, a request's own tolerance, a huge path, a flood of refusals, results
kept for 15 minutes, many pending goals.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from builtin_interfaces.msg import Time  # noqa: E402
from ctr_interfaces.action import FollowPath, ReachGoal  # noqa: E402
from geometry_msgs.msg import PointStamped, PoseStamped  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.qos import QoSProfile  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from ctr_policy.deploy.policy_validation import MAX_PATH_POSES  # noqa: E402
from ctr_policy.nodes.policy_node import PolicyNode  # noqa: E402
from ctr_sim.ros_common.ros_conversions import path_msg  # noqa: E402

pytestmark = pytest.mark.timeout(120)


@pytest.fixture
def graph(policy_graph):
    """sim_node + policy_node (shipped policy) + a client, all on one executor (ctr_policy.testing.policy_graph)."""
    return policy_graph(sim_seed=3)


def nan_tip() -> PoseStamped:
    msg = PoseStamped()
    msg.header.frame_id = "ctr_base"
    msg.pose.position.x = math.nan
    msg.pose.position.z = math.inf
    return msg


def nan_joints() -> JointState:
    msg = JointState()
    msg.name = [f"tube_{i}_rotation" for i in (1, 2, 3)] + [f"tube_{i}_extension" for i in (1, 2, 3)]
    msg.position = [math.nan, 0.0, 0.0, -0.05, -0.03, -0.01]
    return msg


def test_nan_state_during_a_goal_is_ignored_and_the_goal_ends_with_a_result(graph):
    tip_pub, joint_pub = graph.publisher(PoseStamped, "tip_pose"), graph.publisher(JointState, "joint_states")
    handle = graph.send(ReachGoal, "reach_goal", graph.reach_goal(graph.sampled(), tolerance_m=1e-5, timeout_s=3.0))
    assert handle.accepted
    assert graph.client.spin_until(lambda: len(graph.deltas) > 3, 10.0)
    for _ in range(20):  # each used to reach the policy (NaN action: the node died)
        tip_pub.publish(nan_tip())
        joint_pub.publish(nan_joints())
        graph.client.spin_for(0.02)  # the flood's pace (part of the input), not a wait
    response = graph.result(handle)
    assert graph.policy.states_ignored >= 1  # best effort: some may be dropped under load
    # a result either way: the policy alone times out at 0.01 mm, the default policy+fine may reach it
    assert response.result.steps > 0 and ("timed out" in response.result.message or "reached" in response.result.message)
    status, result = graph.client.reach(graph.sampled(), timeout_s=20.0)  # still serving
    assert status == "succeeded" and result.success, result.message


def test_non_finite_policy_output_is_refused_the_robot_holds_and_the_goal_aborts(graph):
    # weights corrupted after loading, in the deployed NumPy policy (each of its code paths: batched, NumPy calls and
    # the compiled kernel's own float32 copy, which is the one that runs)
    deployed = graph.policy.policy
    assert deployed.inference_path == "compiled"
    deployed._layers[0][1][0][0, 0] = math.nan
    deployed._aug_weights[0][0, 0] = math.nan
    deployed._kernel._layers[0][0][0, 0] = math.nan
    before = graph.sim.commands_applied
    status, result = graph.client.reach(graph.sampled(), timeout_s=10.0)
    assert status == "aborted" and not result.success
    assert result.message.startswith("aborted, no command sent: action: must be finite"), result.message
    assert result.steps == 0 and graph.sim.commands_applied == before and not graph.deltas
    assert "policy output" in graph.policy.last_refusal


@pytest.mark.parametrize("tolerance_m", [0.5, -0.001, 1e-9, math.inf])
def test_a_request_tolerance_out_of_range_is_refused(graph, tolerance_m):
    status, result = graph.client.reach(graph.sampled(), tolerance_m=tolerance_m, timeout_s=10.0)
    assert status == "aborted" and "tolerance_m" in result.message and result.steps == 0
    waypoints = graph.policy.workspace.tips_m[:3]
    status, result = graph.client.follow(waypoints, tolerance_m=tolerance_m, timeout_s=10.0)
    assert status == "aborted" and "tolerance_m" in result.message
    assert not graph.deltas


def test_request_timeouts_out_of_range_are_refused(graph):
    status, result = graph.client.reach(graph.sampled(), timeout_s=-1.0, wait_s=10.0)
    assert status == "aborted" and "timeout_s" in result.message


def test_a_path_over_the_limit_is_refused_and_a_long_path_can_be_cancelled_at_once(graph):
    tips = graph.policy.workspace.tips_m
    rng = np.random.default_rng(0)
    too_long = FollowPath.Goal(path=path_msg(Time(), tips[rng.integers(0, len(tips), MAX_PATH_POSES + 1)]))
    response = graph.result(graph.send(FollowPath, "follow_path", too_long), 30.0)
    assert "more than the limit" in response.result.message and not graph.deltas
    longest = FollowPath.Goal(path=path_msg(Time(), tips[rng.integers(0, len(tips), MAX_PATH_POSES)]))
    handle = graph.send(FollowPath, "follow_path", longest)
    assert graph.client.spin_until(lambda: graph.policy.task is not None, 30.0)
    cancel = handle.cancel_goal_async()
    assert graph.client.spin_until(cancel.done, 5.0), "cancel not answered"
    response = graph.result(handle, 10.0)
    assert response.result.message == "canceled"


def test_refusals_are_throttled_and_do_not_echo_huge_frame_ids(graph, capfd):
    msg = PointStamped()
    msg.header.frame_id = "x" * 10_000
    capfd.readouterr()
    for i in range(50):
        graph.goal_pub.publish(msg)
        assert graph.client.spin_until(lambda: graph.policy.refusals > i, 10.0)
    err = capfd.readouterr().err + capfd.readouterr().out
    lines = [line for line in err.splitlines() if "refused" in line]
    assert 1 <= len(lines) <= 5, len(lines)  # throttled (1 s), not one line per message
    assert all(len(line) < 400 for line in lines)
    assert "10000 characters" in graph.policy.last_refusal


def test_finished_goals_are_forgotten_after_the_result_keep_time(policy_graph, monkeypatch):
    monkeypatch.setattr(PolicyNode, "RESULT_KEEP_S", 1)
    g = policy_graph(sim_seed=3)
    for _ in range(3):
        status, _ = g.client.reach((0.0, 0.0, 0.4), timeout_s=5.0)  # refused at once: a finished goal
        assert status == "aborted"
    server = g.policy.action_servers["reach_goal"]
    assert len(server._goal_handles) == 3
    assert g.client.spin_until(lambda: not server._goal_handles, 10.0), "results kept (memory grows per goal)"


def test_many_pending_goals_all_get_their_results(graph):
    deep = QoSProfile(depth=1000)  # the client's own queues are not what is tested here
    client = ActionClient(graph.client.node, ReachGoal, "reach_goal", goal_service_qos_profile=deep,
                          result_service_qos_profile=deep, cancel_service_qos_profile=deep)
    assert graph.client.spin_until(client.server_is_ready, 10.0)
    goal = graph.sampled()
    sent = [client.send_goal_async(graph.reach_goal(goal, tolerance_m=1e-5, timeout_s=2.0)) for _ in range(25)]
    assert graph.client.spin_until(lambda: all(f.done() for f in sent), 20.0)
    results = [f.result().get_result_async() for f in sent]
    assert graph.client.spin_until(lambda: all(f.done() for f in results), 60.0), \
        f"{sum(not f.done() for f in results)} of {len(results)} results lost"
    messages = [f.result().result.message for f in results]
    assert sum("preempted" in m for m in messages) >= 20
    client.destroy()


def test_graph_client_reuses_its_sample_goal_client(graph):
    """A new service client per call adds DDS endpoints that every node of the domain keeps: the
    soak's sim_node grew about 13 kB and policy_node 6 kB per goal from it."""
    graph.sampled()
    clients = len(list(graph.client.node.clients))
    for _ in range(5):
        graph.sampled()
    assert len(list(graph.client.node.clients)) == clients
