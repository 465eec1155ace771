"""policy_node's task state machine (ctr_policy.control.reach_task), in plain pytest: success,
settle / dwell on an unapplied command, goal and path timeouts, feedback pacing, cancel, robot problems."""

import math

import numpy as np
import pytest

from ctr_policy.control.controller import RobotState, StateGate
from ctr_policy.control.reach_task import ReachTask

GOAL = np.array([0.0, 0.01, 0.1])
JOINTS = (np.zeros(2), np.array([-0.05, -0.03]))


def state(tip_m) -> RobotState:
    return RobotState(JOINTS[0], JOINTS[1], np.asarray(tip_m, dtype=float))


def far() -> RobotState:
    return state(GOAL + [0.0, 0.0, 0.01])  # 10 mm from the goal


class Handle:
    """Stands in for an action goal handle (only identity matters to the task)."""


def test_a_reach_goal_within_tolerance_succeeds_without_a_command():
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0)
    step = task.step(1.0, "", state(GOAL + [0.0, 0.0, 5e-4]))
    assert step.outcome is not None and step.outcome.success and not step.outcome.canceled
    assert step.outcome.message == "reached: error 0.500 mm <= 1.000 mm"
    assert step.goal_m is None and task.steps == 0


def test_a_reach_goal_outside_tolerance_asks_for_a_command_and_counts_it():
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0)
    step = task.step(1.0, "", far())
    assert step.outcome is None and step.feedback is None  # no handle: a topic goal gets no feedback
    np.testing.assert_array_equal(step.goal_m, GOAL)
    task.sent()
    assert task.steps == 1
    assert task.final_error_m(far().tip_m) == pytest.approx(0.01)
    assert math.isnan(task.final_error_m(None))


def test_the_goal_times_out_at_its_deadline():
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0)
    assert task.step(10.0, "", far()).goal_m is not None  # not past it yet
    task.sent()
    step = task.step(10.001, "", far())
    assert not step.outcome.success and step.outcome.message == "timed out after 1 commands" and step.goal_m is None
    # success on the same slot wins over the deadline
    assert ReachTask.reach(GOAL, 1e-3, deadline_s=10.0).step(11.0, "", state(GOAL)).outcome.success


@pytest.mark.parametrize("reason,suffix,stale", [("stale", " (no fresh robot state)", True), ("no_state", " (no fresh robot state)", True),
                                                 ("waiting", "", False), ("unpaired", "", False)])
def test_without_a_state_to_act_on_nothing_is_sent_until_the_deadline(reason, suffix, stale):
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0)
    step = task.step(5.0, reason, None)
    assert step.outcome is None and step.goal_m is None and step.stale == stale
    step = task.step(10.5, reason, None)
    assert step.outcome.message == "timed out after 0 commands" + suffix and step.stale == stale


def test_a_command_that_moved_nothing_is_waited_on_for_settle_s_then_the_goal_goes_on():
    # the dwell after a command: StateGate says "waiting" until the joints change or settle_s passes
    gate = StateGate(state_timeout_s=0.5, settle_s=0.02)
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0)
    gate.on_joints(*JOINTS, stamp_s=1.0, now_s=1.0)
    gate.on_tip(far().tip_m, stamp_s=1.0, now_s=1.0)
    ready, why = gate.ready(1.0)
    assert ready and task.step(1.0, why, gate.state()).goal_m is not None
    task.sent()
    gate.on_command(1.0, moves_joints=False)
    gate.on_joints(*JOINTS, stamp_s=1.01, now_s=1.01)  # the same joints: not yet applied
    gate.on_tip(far().tip_m, stamp_s=1.01, now_s=1.01)
    ready, why = gate.ready(1.01)
    assert not ready and why == "waiting"
    step = task.step(1.01, why, None)
    assert step.outcome is None and step.goal_m is None and not step.stale
    ready, why = gate.ready(1.03)  # settle_s passed: the unchanged state is the command's result
    assert ready and task.step(1.03, why, gate.state()).goal_m is not None


def test_cancel_ends_the_task_before_anything_else():
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0, handle=Handle())
    step = task.step(20.0, "stale", None, cancel_requested=True, robot_problem="two publishers")
    assert step.outcome.canceled and not step.outcome.success and step.outcome.message == "canceled"


def test_a_robot_problem_aborts_the_task():
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0)
    step = task.step(1.0, "", state(GOAL), robot_problem="joint_states: 2 tubes, the node has 3")
    assert not step.outcome.success and step.outcome.message == "aborted: joint_states: 2 tubes, the node has 3"


def test_reach_feedback_is_paced_and_only_for_actions():
    task = ReachTask.reach(GOAL, 1e-3, deadline_s=10.0, handle=Handle())
    times = [1.0, 1.01, 1.049, 1.05, 1.2, 1.21]
    sent = []
    for now in times:
        step = task.step(now, "", far())
        if step.feedback is not None:
            sent.append(now)
            assert step.feedback.error_m == pytest.approx(0.01) and step.feedback.steps == task.steps
            np.testing.assert_array_equal(step.feedback.tip_m, far().tip_m)
        task.sent()
    assert sent == [1.0, 1.05, 1.2]  # at most every FEEDBACK_PERIOD_S (0.05 s)
    assert ReachTask.FEEDBACK_PERIOD_S == 0.05


def test_a_path_reports_each_waypoint_left_and_paced_progress_then_succeeds():
    waypoints = np.array([GOAL, GOAL + [0.0, 0.0, 0.002]])
    task = ReachTask.path(waypoints, 1e-3, deadline_s=10.0, steps_per_waypoint=10, approach_steps=300, handle=Handle())
    assert task.kind == "path" and task.path_m.shape == (2, 3)
    np.testing.assert_array_equal(task.target_m, waypoints[0])
    step = task.step(1.0, "", far())  # on its way to waypoint 0: paced feedback
    assert step.feedback.waypoint_index == 0 and step.goal_m is not None and step.show_goal_m is None
    task.sent()
    assert task.step(1.01, "", far()).feedback is None  # within the feedback period
    task.sent()
    step = task.step(1.02, "", state(waypoints[0]))  # waypoint 0 reached: reported at once, the next one shown
    assert step.feedback.waypoint_index == 0 and step.feedback.error_m == 0.0
    np.testing.assert_array_equal(step.show_goal_m, waypoints[1])
    np.testing.assert_array_equal(step.goal_m, waypoints[1])
    task.sent()
    step = task.step(1.03, "", state(waypoints[1]))
    assert step.feedback.waypoint_index == 1 and step.outcome.success and step.goal_m is None and step.show_goal_m is None
    assert step.outcome.message == "followed 2 waypoints: mean error 0.000 mm, max 0.000 mm"
    summary = task.path_summary()
    assert summary["max_m"] == 0.0 and len(summary["followed_m"]) == 2


def test_a_path_that_leaves_waypoints_beyond_tolerance_ends_unsuccessful():
    waypoints = np.array([GOAL])
    task = ReachTask.path(waypoints, 1e-3, deadline_s=10.0, steps_per_waypoint=1, approach_steps=1)
    assert task.step(1.0, "", far()).goal_m is not None
    task.sent()  # the approach budget is spent: the follower moves on
    step = task.step(1.01, "", far())
    assert step.feedback is None  # no handle: no feedback
    assert not step.outcome.success and "1 of 1 waypoints beyond the 1.000 mm tolerance: #0 at 10.000 mm" in step.outcome.message
    assert step.outcome.completed  # followed to the end: the node's action succeeds with success false


def test_a_path_times_out_at_its_deadline():
    task = ReachTask.path(np.array([GOAL, GOAL]), 1e-3, deadline_s=10.0, steps_per_waypoint=10, approach_steps=300)
    step = task.step(10.5, "", far())
    assert not step.outcome.success and step.outcome.message == "timed out after 0 commands"
