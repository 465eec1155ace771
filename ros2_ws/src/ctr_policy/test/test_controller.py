"""policy_node's ROS-free control logic: goal checks, action scaling, the state gate, the path schedule."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ctr_policy.control.controller import (
    CommandSchedule,
    PathFollower,
    StateGate,
    check_goal,
    command_moves_joints,
    error_stats_m,
    policy_step_sizes,
    policy_tube_problem,
)
from ctr_policy.control.workspace import Workspace
from ctr_sim.core.kinematics import paper_tubes, project_extensions, sample_joints, tip_positions
from ctr_sim.core.mdp import action_to_joint_delta


@pytest.fixture(scope="module")
def workspace():
    return Workspace("paper2", samples=50_000, margin_m=0.006)


def test_goal_in_the_workspace_is_accepted(workspace):
    alpha, beta = sample_joints(paper_tubes(2), np.random.default_rng(3), 20)
    for goal in tip_positions(paper_tubes(2), alpha, beta):
        for frame in ("ctr_base", ""):
            check = check_goal(goal, frame, workspace)
            assert check.accepted, check.message
            np.testing.assert_allclose(check.goal_m, goal)


@pytest.mark.parametrize("xyz,frame,field", [
    ((math.nan, 0.0, 0.1), "ctr_base", "goal.point.x"),
    ((0.0, math.inf, 0.1), "ctr_base", "goal.point.y"),
    ((0.0, 0.0, -math.inf), "", "goal.point.z"),
    ((0.05, 0.0, 0.1), "world", "goal.header.frame_id"),
    ((0.0, 0.0, 0.3), "ctr_base", "outside the workspace"),
    ((0.0, 0.0, -0.01), "ctr_base", "outside the workspace"),
])
def test_invalid_goals_are_refused_naming_the_field(workspace, xyz, frame, field):
    check = check_goal(xyz, frame, workspace)
    assert not check.accepted and check.goal_m is None
    assert field in check.message


def test_a_refusal_names_the_point_field_it_is_given(workspace):
    # policy_node's goal_pose (a PoseStamped): the point is pose.position, the frame still header.frame_id
    named = dict(field_prefix="goal_pose", point_field="goal_pose.pose.position")
    assert check_goal((math.nan, 0.0, 0.1), "", workspace, **named).message == "goal_pose.pose.position.x: must be finite, got nan"
    assert check_goal((0.0, 0.0, 0.3), "", workspace, **named).message.startswith("goal_pose.pose.position: ")
    assert check_goal((0.0, 0.0, 0.1), "world", workspace, **named).message.startswith("goal_pose.header.frame_id: ")
    assert check_goal((math.nan, 0.0, 0.1), "", workspace, field_prefix="clicked_point").message.startswith("clicked_point.point.x: ")


def test_a_point_just_outside_the_margin_is_refused(workspace):
    # Beyond the longest tube's reach along the axis by more than the margin.
    assert not check_goal((0.0, 0.0, 0.150 + 0.007), "ctr_base", workspace).accepted


def test_action_scaling_follows_eq7_ordering():
    rotation, extension = action_to_joint_delta(np.array([1.0, -0.5, 0.25, 2.0]), math.radians(5.0), 1e-3)
    np.testing.assert_allclose(rotation, [math.radians(5.0), 0.25 * math.radians(5.0)])
    np.testing.assert_allclose(extension, [-0.5e-3, 1e-3])  # 2.0 clipped to 1
    with pytest.raises(ValueError, match="finite"):
        action_to_joint_delta(np.array([math.nan, 0.0]), 0.1, 1e-3)
    with pytest.raises(ValueError, match="2n"):
        action_to_joint_delta(np.zeros(3), 0.1, 1e-3)


_SPECIAL_FLOATS = st.sampled_from([0.0, -0.0, 1.0, -1.0, 1.0 + 1e-16, -1.0 - 2e-16, 5e-324, 1e308, -1e308])
_ACTION_VALUES = st.one_of(st.floats(-3.0, 3.0), _SPECIAL_FLOATS)


@settings(max_examples=300, deadline=None)
@given(st.integers(1, 4).flatmap(lambda n: st.lists(_ACTION_VALUES, min_size=2 * n, max_size=2 * n)),
       st.floats(1e-4, 1.0), st.floats(1e-6, 1e-2))
def test_action_scaling_is_bit_for_bit_the_numpy_formula(values, rotation_step, extension_step):
    """The Python-float path of Eq. 7 gives exactly np.clip's increments (signed zeros included)."""
    action = np.array(values)
    rotation, extension = action_to_joint_delta(action, rotation_step, extension_step)
    clipped = np.clip(action, -1.0, 1.0)
    for got, want in ((rotation, clipped[0::2] * rotation_step), (extension, clipped[1::2] * extension_step)):
        assert got.dtype == np.float64 and got.tobytes() == want.tobytes()


@settings(max_examples=300, deadline=None)
@given(st.sampled_from([2, 3, 4]), st.integers(0, 2**32 - 1),
       st.lists(st.one_of(st.floats(-0.2, 0.2), st.sampled_from([0.0, -0.0, math.nan, math.inf, 1e-18])), min_size=8, max_size=8))
def test_command_moves_joints_matches_array_equal(n, seed, deltas):
    """The list comparison decides exactly as np.array_equal of the wrapped and projected joints does."""
    from ctr_sim.core import kinematics

    tubes = paper_tubes(n)
    rotation, extension = sample_joints(tubes, np.random.default_rng(seed))
    d_rotation, d_extension = np.array(deltas[:n]), np.array(deltas[4:4 + n]) * 0.01
    new_rotation = kinematics.wrap_angle_rad(rotation + d_rotation)
    new_extension = kinematics.project_extensions(tubes, extension + d_extension)
    expected = not (np.array_equal(new_rotation, rotation) and np.array_equal(new_extension, extension))
    assert command_moves_joints(tubes, rotation, extension, d_rotation, d_extension) == expected


class FakePolicy:
    def __init__(self, tubes, env=None, n=None):
        self.tubes = tubes
        self.env = env or {}
        self.source = "'fake.pt'"
        self.n_tubes = n if n is not None else len(tubes.get("tubes", []))


def test_policy_tube_check():
    assert policy_tube_problem(FakePolicy(paper_tubes(3).to_dict()), paper_tubes(3)) is None
    assert "3 tubes, the robot has 2" in policy_tube_problem(FakePolicy(paper_tubes(3).to_dict()), paper_tubes(2))
    other = paper_tubes(2).to_dict()
    other["tubes"][0]["curvature_per_m"] = 10.0
    assert "trained on tubes" in policy_tube_problem(FakePolicy(other), paper_tubes(2))


def test_step_sizes_from_the_policy_env():
    assert policy_step_sizes(FakePolicy({}, {"step_preset": "paper"})) == pytest.approx((math.radians(5.0), 1e-4))
    assert policy_step_sizes(FakePolicy({}, {"rotation_step_rad": 0.05, "extension_step_m": 5e-4})) == (0.05, 5e-4)


def feed(gate, rotation, t, stamp, tip=(0.0, 0.0, 0.1)):
    gate.on_joints([rotation, 0.0], [-0.05, -0.02], stamp, t)
    gate.on_tip(tip, stamp, t)


def test_gate_needs_fresh_paired_state():
    gate = StateGate(state_timeout_s=0.5, settle_s=0.02)
    assert gate.ready(0.0) == (False, "no_state")
    gate.on_joints([0.0, 0.0], [-0.05, -0.02], 1.0, 0.0)
    assert gate.ready(0.0) == (False, "unpaired")
    gate.on_tip((0, 0, 0.1), 0.9, 0.0)  # older than the joints
    assert gate.ready(0.0) == (False, "unpaired")
    gate.on_tip((0, 0, 0.1), 1.0, 0.0)
    assert gate.ready(0.1) == (True, "")
    assert gate.ready(0.6) == (False, "stale")  # no joint_states for longer than the timeout


def test_gate_never_acts_twice_on_the_same_or_a_pre_command_state():
    gate = StateGate(state_timeout_s=0.5, settle_s=0.02)
    feed(gate, 0.0, 0.000, 1.000)
    assert gate.ready(0.000)[0]
    gate.on_command(0.000)
    assert gate.ready(0.001) == (False, "waiting")  # nothing new since the command
    # A timer message published before the command was applied: same joints, newer stamp.
    feed(gate, 0.0, 0.002, 1.002)
    assert gate.ready(0.003) == (False, "waiting")
    # The state that reflects the command.
    gate.on_joints([0.01, 0.0], [-0.05, -0.02], 1.003, 0.004)
    assert gate.ready(0.004) == (False, "unpaired")  # its tip has not arrived yet
    gate.on_tip((0.0, 0.001, 0.1), 1.003, 0.004)
    assert gate.ready(0.004) == (True, "")


def test_gate_accepts_an_unchanged_state_after_settle_s():
    """A command that moved nothing (e.g. at a joint limit) must not stall the loop."""
    gate = StateGate(state_timeout_s=0.5, settle_s=0.02)
    feed(gate, 0.0, 0.0, 1.0)
    gate.on_command(0.0)
    feed(gate, 0.0, 0.01, 1.01)
    assert not gate.ready(0.01)[0]
    assert gate.ready(0.025) == (True, "")


def test_gate_waits_for_a_lagging_sim_when_the_command_moves_joints():
    """sim_node slower than settle_s (a loaded machine): a republished pre-command state must not
    be acted on when the command is known to move the joints; it is once the joints change."""
    gate = StateGate(state_timeout_s=0.5, settle_s=0.02)
    feed(gate, 0.0, 0.0, 1.0)
    gate.on_command(0.0, moves_joints=True)
    feed(gate, 0.0, 0.03, 1.03)  # timer republication 30 ms later, command not applied yet
    assert gate.ready(0.035) == (False, "waiting")
    gate.on_joints([0.01, 0.0], [-0.05, -0.02], 1.04, 0.04)
    gate.on_tip((0.0, 0.001, 0.1), 1.04, 0.04)
    assert gate.ready(0.04) == (True, "")
    # a command predicted to move nothing keeps the settle rule
    gate.on_command(0.04, moves_joints=False)
    gate.on_joints([0.01, 0.0], [-0.05, -0.02], 1.05, 0.05)
    gate.on_tip((0.0, 0.001, 0.1), 1.05, 0.05)
    assert gate.ready(0.065) == (True, "")


def test_command_moves_joints_as_sim_node_applies_it():
    tubes = paper_tubes(2)
    rotation, extension = np.zeros(2), np.array([-0.05, -0.02])
    assert command_moves_joints(tubes, rotation, extension, [0.01, 0.0], [0.0, 0.0])
    assert not command_moves_joints(tubes, rotation, extension, [0.0, 0.0], [0.0, 0.0])
    # the same arithmetic as sim_node: an extension beyond 0 is projected back (to within rounding)
    at_limit = np.array([-0.05, 0.0])
    moved = command_moves_joints(tubes, np.zeros(2), at_limit, [0.0, 0.0], [0.0, 0.001])
    assert moved == (not np.array_equal(project_extensions(tubes, at_limit + [0.0, 0.001]), at_limit))


def test_gate_without_stamps_uses_receipt_order():
    gate = StateGate()
    gate.on_tip((0, 0, 0.1), 0.0, 0.0)
    gate.on_joints([0.0], [-0.05], 0.0, 0.0)
    assert gate.ready(0.0) == (False, "unpaired")
    gate.on_tip((0, 0, 0.1), 0.0, 0.0)
    assert gate.ready(0.0)[0]


def _commands_in_a_burst(schedule: CommandSchedule, now_s: float) -> int:
    """Commands sent back to back at ``now_s`` (a caller as fast as fresh states allow)."""
    sent = 0
    while schedule.due(now_s) and sent < 1000:
        schedule.sent(now_s)
        sent += 1
    return sent


@pytest.mark.parametrize("catch_up_periods", [1, 5, 20])
def test_command_schedule_makes_up_for_a_stall_up_to_catch_up_periods(catch_up_periods):
    period = 0.125  # exact in binary, so that slots and times compare exactly
    schedule = CommandSchedule(period, catch_up_periods, slack_s=0.0)
    for k in range(100):  # on schedule: one command per period, never two in a slot
        assert _commands_in_a_burst(schedule, k * period) == 1
    t = 110 * period  # a 10-period stall: slots 100-109 missed
    burst = _commands_in_a_burst(schedule, t)
    # the slot due now plus the missed ones, of which the schedule keeps at most catch_up_periods + 1
    # (the slot is never left more than catch_up_periods periods behind; 1 was the node's rule before)
    assert burst == 1 + min(catch_up_periods + 1, 10)
    assert _commands_in_a_burst(schedule, t) == 0  # and then nothing more until the next slot
    assert _commands_in_a_burst(schedule, t + period) == 1


def test_command_schedule_with_a_whole_period_of_slack_as_policy_node_at_1_khz():
    period = 0.125
    schedule = CommandSchedule(period, 3, slack_s=period)
    for k in range(20):  # the slack lets a command out one slot early, never two commands per slot on average
        _commands_in_a_burst(schedule, k * period)
    assert schedule.next_due_s - 19 * period <= 2 * period
    # after a 10-period stall: the 3 + 1 kept slots, the one due now and one more from the slack
    assert _commands_in_a_burst(schedule, 30 * period) == 3 + 1 + 1 + 1


def test_command_schedule_restarts_and_refuses_bad_settings():
    schedule = CommandSchedule(0.01)
    schedule.sent(5.0)
    assert not schedule.due(5.001)
    schedule.restart()
    assert schedule.due(5.001)
    for period, catch_up, field in ((0.0, 1, "period_s"), (math.nan, 1, "period_s"), (math.inf, 1, "period_s"),
                                    (0.01, 0, "catch_up_periods"), (0.01, 1.5, "catch_up_periods"), (0.01, 2.0, "catch_up_periods"),
                                    (0.01, True, "catch_up_periods"), (0.01, math.inf, "catch_up_periods")):
        with pytest.raises(ValueError, match=field):
            CommandSchedule(period, catch_up)


def test_path_follower_advances_on_tolerance_or_step_budget():
    waypoints = np.array([[0.0, 0.0, 0.1], [0.01, 0.0, 0.1], [0.02, 0.0, 0.1]])
    follower = PathFollower(waypoints, tolerance_m=1e-3, steps_per_waypoint=3, approach_steps=5)
    assert not follower.update([0.0, 0.0, 0.0])  # 100 mm away from the first waypoint
    for _ in range(5):
        follower.count_step()
    assert follower.update([0.0, 0.0, 0.05])  # approach budget spent: leave it with its error
    assert follower.errors_m[-1] == pytest.approx(0.05)
    assert follower.update([0.0105, 0.0, 0.1])  # within tolerance of waypoint 1
    np.testing.assert_allclose(follower.goal_m, waypoints[2])
    for _ in range(3):
        assert not follower.update([0.0, 0.0, 0.1])
        follower.count_step()
    assert follower.update([0.0, 0.0, 0.1]) and follower.done
    assert len(follower.followed_m) == 3 and not follower.reached_all()
    # the result message names the waypoints left beyond tolerance (all were followed)
    assert follower.beyond_tolerance_text() == "2 of 3 waypoints beyond the 1.000 mm tolerance: #0 at 50.000 mm, #2 at 20.000 mm"
    assert follower.beyond_tolerance_text(limit=1).endswith("#0 at 50.000 mm (the 1 worst named)")
    stats = error_stats_m(follower.errors_m)
    assert stats["max_m"] == pytest.approx(0.05) and stats["mean_m"] > 0


def test_path_follower_refuses_an_empty_path():
    with pytest.raises(ValueError, match="no waypoints"):
        PathFollower(np.zeros((0, 3)), 1e-3)


def test_an_undiscovered_publisher_is_not_named_by_the_rmw_placeholder():
    from ctr_policy.nodes.command_arbiter import publisher_name

    assert publisher_name("policy_node", "/robot1") == "/robot1/policy_node"
    assert publisher_name("trainer_node", "/") == "/trainer_node"
    text = publisher_name("_NODE_NAME_UNKNOWN_", "_NODE_NAMESPACE_UNKNOWN_")
    assert "_UNKNOWN_" not in text and "not yet named" in text
