"""policy_node with sim_node in one process (fresh Context and domain id per test).

The policy is a stand-in with the Policy interface (:class:`ctr_policy.testing.policy_factories.JacobianPolicy`,
the ``stand_in_policy`` fixture), so these tests check the node (goals, actions, gate, refusals,
parameters) without a trained network; the shipped policy is exercised end to end by
tests/test_policy_closed_loop.py. The graph is :class:`ctr_policy.testing.policy_graph.PolicyGraph`.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from ctr_policy.control.trajectories import circle  # noqa: E402
from ctr_policy.nodes.policy_node import PolicyNode  # noqa: E402
from ctr_policy.testing.policy_graph import params  # noqa: E402

pytestmark = pytest.mark.timeout(120)
STAND_IN = dict(policy_path="stand-in", sim_seed=99)  # the PolicyGraph of these tests


@pytest.fixture
def graph(stand_in_policy, policy_graph):
    return policy_graph(**STAND_IN)


def test_reach_goal_action_reaches_a_sampled_goal(graph):
    goal = graph.client.sample_goal().goal.point
    feedback = []
    status, result = graph.client.reach((goal.x, goal.y, goal.z), timeout_s=20.0, on_feedback=feedback.append)
    assert status == "succeeded" and result.success, result.message
    assert result.final_error_m < 1e-3
    assert feedback and feedback[-1].steps <= result.steps
    # Every command was applied (each from a state newer than the one before) and none after the end.
    # wait for the last command to reach sim_node (an event, not a time window: under load 0.2 s was not enough)
    assert graph.client.spin_until(
        lambda: graph.sim.commands_applied == graph.policy.commands_sent == result.steps == len(graph.deltas), 10.0), (
        graph.sim.commands_applied, graph.policy.commands_sent, result.steps, len(graph.deltas))
    tip = graph.sim.tip_m
    assert math.dist(tip, (goal.x, goal.y, goal.z)) < 1e-3


def test_reach_goal_on_the_one_message_robot_state(stand_in_policy, policy_graph):
    """state_topic:=robot_state: policy_node acts on sim_node's RobotState alone (joint_states and
    tip_pose are then not sent at all: nobody subscribes them) and reaches the goal as on the two topics."""
    g = policy_graph(state_topic="robot_state", **STAND_IN)
    assert g.sim._joint_pub.get_subscription_count() == 0 == g.sim._tip_pub.get_subscription_count()
    goal = g.client.sample_goal().goal.point
    status, result = g.client.reach((goal.x, goal.y, goal.z), timeout_s=20.0)
    assert status == "succeeded" and result.success, result.message
    assert g.client.spin_until(lambda: g.sim.commands_applied == g.policy.commands_sent == result.steps == len(g.deltas), 10.0)
    assert math.dist(g.sim.tip_m, (goal.x, goal.y, goal.z)) < 1e-3
    assert g.policy.states_ignored == 0


def test_a_state_whose_tip_comes_before_its_joints_is_acted_on_at_once(stand_in_policy, policy_graph):
    """joint_states and tip_pose are two topics with no order between them: the command goes out on
    whichever message completes the state, not at the next timer tick (the callbacks are called here
    directly, so no timer runs in between)."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    from ctr_sim.core import kinematics
    from ctr_sim.ros_common.ros_conversions import joint_names

    g = policy_graph(sim=False, control_rate_hz=2000.0, **STAND_IN)
    tubes = g.policy.tubes
    rotation, extension = kinematics.sample_joints(tubes, np.random.default_rng(4), 3)
    goal = kinematics.tip_positions(tubes, rotation[2], extension[2])  # reached by neither state below
    g.publish_goal(tuple(goal))
    assert g.client.spin_until(lambda: g.policy.task is not None, 10.0), g.policy.last_refusal

    def messages(k, sec):
        joints = JointState(name=joint_names(tubes.n_tubes), position=[*rotation[k], *extension[k]])
        tip = PoseStamped()
        tip.header.frame_id = "ctr_base"
        tip.pose.position.x, tip.pose.position.y, tip.pose.position.z = (float(v) for v in kinematics.tip_positions(tubes, rotation[k], extension[k]))
        joints.header.stamp.sec = tip.header.stamp.sec = sec
        return joints, tip

    joints, tip = messages(0, 10)
    g.policy._on_joint_states(joints)
    g.policy._on_tip_pose(tip)
    assert g.policy.commands_sent == 1  # joints then tip: sent on the tip
    joints, tip = messages(1, 11)  # the next state (other joints), its tip first
    g.policy._on_tip_pose(tip)
    assert g.policy.commands_sent == 1  # the joints of this state are not here yet
    g.policy._on_joint_states(joints)
    assert g.policy.commands_sent == 2  # sent on the joints that completed it


def test_goal_topic_is_reached_and_then_the_node_is_quiet(graph):
    goal = graph.client.sample_goal().goal.point
    graph.publish_goal((goal.x, goal.y, goal.z), frame="")  # empty frame = ctr_base
    assert graph.client.spin_until(lambda: graph.policy.commands_sent > 0 and graph.policy.task is None, 30.0)
    assert graph.policy.last_outcome.startswith("reached")
    sent = len(graph.deltas)
    graph.client.spin_for(0.3)  # a window under test: nothing may arrive in it
    assert len(graph.deltas) == sent  # goal done: no more commands


def test_the_command_timer_ticks_at_the_control_rate_only_while_a_goal_is_active(stand_in_policy, policy_graph):
    """The timer's ticks are the command slots, at control_rate_hz also at 1 kHz (it ran at 100 Hz
    there before, so a 1 kHz loop sent bursts on state arrival), and an idle node has no ticks at all:
    cancelled between goals, also across a control_rate_hz change."""
    g = policy_graph(control_rate_hz=1000.0, **STAND_IN)
    timer = g.policy._timer
    assert timer.is_canceled()  # idle from the start
    goal = g.client.sample_goal().goal.point
    g.policy.set_parameters(params(goal_tolerance_m=1e-7))  # never reached: the goal stays active
    g.publish_goal((goal.x, goal.y, goal.z))
    assert g.client.spin_until(lambda: g.policy.commands_sent > 5, 10.0), g.policy.last_refusal
    assert not g.policy._timer.is_canceled() and g.policy._timer.timer_period_ns == 1_000_000
    assert g.policy.set_parameters(params(control_rate_hz=500.0))[0].successful  # while active: a new timer, running
    assert not g.policy._timer.is_canceled() and g.policy._timer.timer_period_ns == 2_000_000
    refused = g.policy.refusals
    g.publish_goal((math.nan, 0.0, 0.1))  # refused: the active goal and its ticks go on
    assert g.client.spin_until(lambda: g.policy.refusals > refused, 10.0)
    assert g.policy.task is not None and not g.policy._timer.is_canceled()
    g.policy._finish(False, "ended by the test")
    assert g.policy._timer.is_canceled()
    assert g.policy.set_parameters(params(control_rate_hz=1000.0))[0].successful  # while idle: stays cancelled
    assert g.policy._timer.is_canceled()
    sent = g.policy.commands_sent
    g.publish_goal((goal.x, goal.y, goal.z))
    assert g.client.spin_until(lambda: g.policy.commands_sent > sent + 5, 10.0)
    assert not g.policy._timer.is_canceled() and g.policy._timer.timer_period_ns == 1_000_000


@pytest.mark.parametrize("xyz,frame,field", [
    ((math.nan, 0.0, 0.1), "ctr_base", "goal.point.x"),
    ((0.01, 0.0, 0.1), "map", "goal.header.frame_id"),
    ((0.0, 0.0, 0.4), "ctr_base", "outside the workspace"),
])
def test_invalid_goals_are_refused_and_nothing_is_applied(graph, xyz, frame, field):
    before = graph.sim.rotation_rad.copy(), graph.sim.extension_m.copy()
    graph.publish_goal(xyz, frame)
    assert graph.client.spin_until(lambda: field in graph.policy.last_refusal, 5.0)
    status, result = graph.client.reach(xyz, frame_id=frame, timeout_s=5.0)
    assert status == "aborted" and not result.success and field in result.message
    graph.client.spin_for(0.2)  # a window under test: nothing may be applied in it
    assert graph.sim.commands_applied == 0 and not graph.deltas
    np.testing.assert_array_equal(graph.sim.rotation_rad, before[0])
    np.testing.assert_array_equal(graph.sim.extension_m, before[1])


def test_follow_path_action_reports_per_waypoint_errors(graph):
    waypoints = circle((0.0, 0.0), 0.025, 0.125, 40)
    feedback = []
    status, result = graph.client.follow(waypoints, timeout_s=60.0, on_feedback=feedback.append)
    assert len(result.followed_tips) == 40, result.message
    followed = np.array([[p.x, p.y, p.z] for p in result.followed_tips])
    errors = np.linalg.norm(followed - waypoints, axis=1)
    assert result.mean_error_m == pytest.approx(errors.mean()) and result.max_error_m == pytest.approx(errors.max())
    assert result.std_error_m == pytest.approx(errors.std())
    # followed to the end: the action succeeds; result.success says whether every waypoint was within tolerance
    assert status == "succeeded" and result.success == bool(errors.max() <= 1e-3), result.message
    assert errors.mean() < 1.5e-3
    assert {fb.waypoint_index for fb in feedback} >= set(range(40))


def test_no_commands_without_fresh_state(stand_in_policy, policy_graph):
    g = policy_graph(sim=False, **STAND_IN)
    g.publish_goal((0.02, 0.0, 0.125))
    g.client.spin_for(0.5)  # a window under test: no command may be sent in it
    assert not g.deltas and g.policy.commands_sent == 0
    assert g.policy.gate.ready(0.0)[1] == "no_state"


def test_stale_state_stops_the_commands(graph):
    goal = graph.client.sample_goal().goal.point
    graph.policy.set_parameters(params(goal_tolerance_m=1e-7, state_timeout_s=0.2))  # never reached
    graph.publish_goal((goal.x, goal.y, goal.z))
    assert graph.client.spin_until(lambda: len(graph.deltas) > 5, 10.0)
    graph.client.executor.remove_node(graph.sim)  # sim_node goes silent (its state stops)
    # wait for the event (the state older than state_timeout_s), then a window under test: no command in it
    assert graph.client.spin_until(lambda: not graph.policy.gate.fresh(time.monotonic()), 5.0)
    sent = graph.policy.commands_sent
    graph.client.spin_for(0.5)
    assert graph.policy.commands_sent == sent
    graph.client.executor.add_node(graph.sim)
    assert graph.client.spin_until(lambda: graph.policy.commands_sent > sent, 5.0)  # fresh again: resumes


def test_goal_tolerance_changes_at_run_time_and_is_validated(graph):
    for bad in (-0.001, 0.0, math.nan, 1.0):
        result = graph.policy.set_parameters(params(goal_tolerance_m=bad))[0]
        assert not result.successful and "goal_tolerance_m" in result.reason
    assert graph.policy.set_parameters(params(goal_tolerance_m=0.004))[0].successful
    results = graph.client.set_parameters("policy_node", {"control_rate_hz": 50.0, "workspace_margin_m": -1.0})
    assert [r.successful for r in results] == [True, False]
    goal = graph.client.sample_goal().goal.point
    status, result = graph.client.reach((goal.x, goal.y, goal.z), timeout_s=20.0)
    assert status == "succeeded" and result.success and result.final_error_m <= 4e-3  # the new default applies


def test_a_policy_for_another_tube_set_is_refused(stand_in_policy, ros_context):
    stand_in_policy.n_tubes = 2
    with pytest.raises(ValueError, match="trained on 2 tubes, the robot has 3"):
        PolicyNode(context=ros_context, parameter_overrides=params(tubes="paper3", policy_path="stand-in"))


def test_the_shipped_policy_runs_as_a_numpy_mlp(ros_context):
    from ctr_policy.deploy.numpy_policy import NumpyPolicy

    node = PolicyNode(context=ros_context, parameter_overrides=params(tubes="paper3"))
    assert isinstance(node.policy, NumpyPolicy) and node.policy.n_tubes == 3
    node.destroy_node()
