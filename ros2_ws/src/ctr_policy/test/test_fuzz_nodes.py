"""Fuzz tests (hypothesis) of every input of the running nodes, over DDS, in one process.

sim_node and policy_node (the shipped 3-tube policy) share one graph for the module. Each example
sends one input and checks it against an oracle written here from the documented rules: a bad
input is refused with a message naming the field and changes nothing; a good one is applied (and
the constraints of Eqs. 4 and 5 still hold); every accepted action ends with a result; the nodes
keep serving. 0 crashes (an exception in a callback would surface in spin), 0 hangs (every wait
has a deadline), 0 silent acceptances.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

rclpy = pytest.importorskip("rclpy")

from action_msgs.msg import GoalStatus  # noqa: E402
from builtin_interfaces.msg import Time  # noqa: E402
from ctr_interfaces.action import FollowPath, ReachGoal  # noqa: E402
from ctr_interfaces.msg import JointDelta, RobotState  # noqa: E402
from ctr_interfaces.srv import ResetRobot, SampleGoal, SetJoints  # noqa: E402
from geometry_msgs.msg import PointStamped  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from ctr_policy.deploy import policy_validation as pv  # noqa: E402
from ctr_policy.testing.policy_graph import PolicyGraph  # noqa: E402
from ctr_sim.core import kinematics  # noqa: E402
from ctr_sim.ros_common.ros_conversions import joint_names, path_msg  # noqa: E402
from ctr_sim.testing import open_ros_context  # noqa: E402

pytestmark = pytest.mark.timeout(300)
FUZZ = settings(max_examples=20, deadline=None, suppress_health_check=list(HealthCheck))
N = 3
FRAMES = st.one_of(st.sampled_from(["ctr_base", "", "world", "ctr_goal_plane", "CTR_BASE", "x" * 5000, "\x00", "ctr_base\x00x", "x\x00ctr_base"]),
                   st.text(max_size=12))  # a NUL ends a ROS string in transit: see received_string
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)


@pytest.fixture(scope="module")
def graph():
    with open_ros_context() as context:  # one context and domain id for the module
        g = PolicyGraph(context, sim_seed=3, goal_timeout_s=2.0)
        g.sim_client = {}
        yield g
        g.close()


def call(graph, srv_type, name, request):
    client = graph.sim_client.get(name) or graph.client.node.create_client(srv_type, name)
    graph.sim_client[name] = client
    assert graph.client.spin_until(client.service_is_ready, 10.0)
    future = client.call_async(request)
    assert graph.client.spin_until(future.done, 10.0), f"{name}: no answer (hang)"
    return future.result()


def still_serving(graph):
    response = call(graph, SampleGoal, "sample_goal", SampleGoal.Request())
    assert response.success and all(math.isfinite(v) for v in (response.goal.point.x, response.goal.point.y, response.goal.point.z))
    assert kinematics.extensions_feasible(graph.sim.tubes, graph.sim.extension_m)
    assert np.all(np.abs(graph.sim.rotation_rad) <= math.pi)


def stop_task(graph, release_joint_delta: bool = True):
    """End an active goal (a refused goal never ends one, so the next example starts clean).

    With ``release_joint_delta`` the test's own ``joint_delta`` publisher (made by the joint_delta
    fuzz) is removed first, and this waits until policy_node no longer sees it: while it exists,
    policy_node refuses every goal (one controller at a time, :mod:`ctr_policy.nodes.command_arbiter`).
    """
    from ctr_policy.nodes.command_arbiter import other_publishers

    if release_joint_delta and getattr(graph, "delta_pub", None) is not None:
        graph.client.node.destroy_publisher(graph.delta_pub)
        graph.delta_pub = None
        assert graph.client.spin_until(lambda: not other_publishers(graph.policy), 10.0), other_publishers(graph.policy)
    if graph.policy.task is not None:
        graph.policy._finish(False, "fuzz: next example")
    graph.client.spin_for(0.01)  # a turn of the executor for what the finish sends (nothing is awaited)


# --- joint_delta ------------------------------------------------------------------------------
arrays = lambda scale: st.one_of(  # noqa: E731
    st.lists(st.floats(-scale, scale), min_size=N, max_size=N),
    st.lists(ANY_FLOAT, max_size=5),
    st.just([]),
)
stamps = st.one_of(st.just("now"), st.just("zero"), st.floats(-1e7, 1e7), st.integers(-2**31, -1))


@FUZZ
@given(rotation=arrays(0.2), extension=arrays(0.003), stamp=stamps)
def test_fuzz_joint_delta(graph, rotation, extension, stamp):
    stop_task(graph, release_joint_delta=False)  # this test's publisher is reused across its examples
    sim = graph.sim
    msg = JointDelta(rotation_delta_rad=[float(v) for v in rotation], extension_delta_m=[float(v) for v in extension])
    now = graph.client.node.get_clock().now()
    if stamp == "now":
        msg.header.stamp = now.to_msg()
    elif isinstance(stamp, int):
        msg.header.stamp = Time(sec=stamp, nanosec=0)
    elif isinstance(stamp, float):
        t = now.nanoseconds * 1e-9 + stamp
        msg.header.stamp = Time(sec=int(math.floor(t)), nanosec=int((t - math.floor(t)) * 1e9) % 1_000_000_000) if t >= 0 else Time(sec=-1)
    stamp_s = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    must_drop = (msg.header.stamp.sec < 0 or
                 (stamp_s != 0.0 and abs(now.nanoseconds * 1e-9 - stamp_s) > sim.command_timeout_s + 0.05))
    bad_values = any(not math.isfinite(v) for v in list(rotation) + list(extension))
    bad_length = len(rotation) not in (0, N) or len(extension) not in (0, N)
    before = sim.rotation_rad.copy(), sim.extension_m.copy()
    counts = sim.commands_applied, sim.commands_rejected, sim.commands_stale
    if getattr(graph, "delta_pub", None) is None:
        graph.delta_pub = graph.client.node.create_publisher(JointDelta, "joint_delta", 10)
        assert graph.client.spin_until(lambda: graph.delta_pub.get_subscription_count() > 0, 10.0)
    graph.delta_pub.publish(msg)
    assert graph.client.spin_until(lambda: (sim.commands_applied, sim.commands_rejected, sim.commands_stale) != counts, 10.0)
    applied = sim.commands_applied > counts[0]
    if must_drop or bad_values or bad_length:
        assert not applied, f"silently accepted: {msg}"
        assert any(f in sim.last_problem for f in ("header.stamp", "rotation_delta_rad", "extension_delta_m")), sim.last_problem
        np.testing.assert_array_equal(sim.rotation_rad, before[0])
        np.testing.assert_array_equal(sim.extension_m, before[1])
    assert kinematics.extensions_feasible(sim.tubes, sim.extension_m)
    assert np.all(np.abs(sim.rotation_rad) <= math.pi)


# --- robot_state (policy_node's state_topic:=robot_state) ---------------------------------------
@pytest.fixture(scope="module")
def state_graph():
    """policy_node on robot_state with no sim_node: the states it gets are this test's only."""
    with open_ros_context() as context:
        g = PolicyGraph(context, sim=False, state_topic="robot_state")
        g.state_pub = g.publisher(RobotState, "robot_state")
        yield g
        g.close()


@FUZZ
@given(rotation=arrays(3.0), extension=arrays(0.1), tip=st.one_of(st.tuples(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT), st.tuples(*[st.floats(-0.2, 0.2)] * 3)))
def test_fuzz_robot_state(state_graph, rotation, extension, tip):
    """A RobotState with the wrong number of joints or a non-finite value is ignored with the field
    named and leaves the node's state as it was; a good one becomes the node's state."""
    g = state_graph
    msg = RobotState(rotation_rad=[float(v) for v in rotation], extension_m=[float(v) for v in extension])
    msg.header.stamp = g.client.node.get_clock().now().to_msg()
    msg.header.frame_id = "ctr_base"
    msg.tip.position.x, msg.tip.position.y, msg.tip.position.z = (float(v) for v in tip)
    bad = len(rotation) != N or len(extension) != N or not all(math.isfinite(v) for v in [*rotation, *extension, *tip])
    before, ignored = g.policy.gate.state(), g.policy.states_ignored
    g.state_pub.publish(msg)
    if bad:
        assert g.client.spin_until(lambda: g.policy.states_ignored > ignored, 10.0), f"silently accepted: {msg}"
        after = g.policy.gate.state()
        assert (after is None) if before is None else (
            np.array_equal(after.rotation_rad, before.rotation_rad) and np.array_equal(after.extension_m, before.extension_m)
            and np.array_equal(after.tip_m, before.tip_m))
    else:
        def taken():
            state = g.policy.gate.state()
            return state is not None and np.array_equal(state.rotation_rad, rotation) and np.array_equal(state.extension_m, extension) \
                and np.array_equal(state.tip_m, tip)
        assert g.client.spin_until(taken, 10.0), "a good robot_state was not taken"
        assert g.policy.states_ignored == ignored


# --- joint_states (policy_node's default state_topic) -------------------------------------------
JOINT_NAMES = joint_names(N)  # rotations, then extensions


@pytest.fixture(scope="module")
def joints_graph():
    """policy_node on joint_states + tip_pose with no sim_node: the states it gets are this test's only."""
    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    with open_ros_context() as context:
        g = PolicyGraph(context, sim=False)
        g.joint_pub = g.publisher(JointState, "joint_states")
        tip = PoseStamped()
        tip.pose.position.x, tip.pose.position.z = 0.01, 0.1
        g.publisher(PoseStamped, "tip_pose").publish(tip)
        assert g.client.spin_until(lambda: g.policy.gate._tip is not None, 10.0)
        yield g
        g.close()


@FUZZ
@given(names=st.one_of(st.permutations(JOINT_NAMES),
                       st.lists(st.sampled_from(JOINT_NAMES + ["tube_4_rotation", "", "x" * 300]), max_size=9)),
       values=st.lists(st.one_of(ANY_FLOAT, st.floats(-0.05, 0.05)), max_size=9), pad=st.booleans())
def test_fuzz_joint_states(joints_graph, names, values, pad):
    """A JointState that lacks a joint, whose position list does not match its names, or with a
    non-finite value of a joint is ignored and counted, with the field named in the log, and the
    node's joints stay as they were; a good one (names in any order, extra names allowed) becomes
    the node's joints."""
    from sensor_msgs.msg import JointState

    g = joints_graph
    names = list(names)
    position = [float(v) for v in values]
    if pad:  # mostly a position per name, so that good messages are frequent
        position = (position + [0.01] * len(names))[:len(names)]
    msg = JointState(name=names, position=position)
    msg.header.stamp = g.client.node.get_clock().now().to_msg()
    index = {name: i for i, name in enumerate(names)}  # a repeated name: its last entry, as a dict would
    bad = len(position) != len(names) or any(n not in index for n in JOINT_NAMES) or not all(
        math.isfinite(position[index[n]]) for n in JOINT_NAMES)
    before, ignored = g.policy.gate._joints, g.policy.states_ignored
    g.joint_pub.publish(msg)
    if bad:
        assert g.client.spin_until(lambda: g.policy.states_ignored > ignored, 10.0), f"silently accepted: {msg}"
        after = g.policy.gate._joints
        assert (after is None) if before is None else all(np.array_equal(a, b) for a, b in zip(after, before))
    else:
        expected = np.array([position[index[n]] for n in JOINT_NAMES])

        def taken():
            joints = g.policy.gate._joints
            return joints is not None and np.array_equal(np.concatenate(joints), expected)
        assert g.client.spin_until(taken, 10.0), "a good joint_states was not taken"
        assert g.policy.states_ignored == ignored


# --- goal topic and reach_goal ------------------------------------------------------------------
def point_strategy(graph_tips):
    return st.one_of(
        st.tuples(ANY_FLOAT, ANY_FLOAT, ANY_FLOAT),
        st.tuples(*[st.floats(-0.2, 0.2)] * 3),
        st.integers(0, len(graph_tips) - 1).map(lambda i: tuple(float(v) for v in graph_tips[i])),
    )


TIPS = kinematics.tip_positions(kinematics.paper_tubes(3), *kinematics.sample_joints(kinematics.paper_tubes(3), np.random.default_rng(5), 500))


def received_string(text: str) -> str:
    """What a node receives of a string field: ROS strings are C strings, so a NUL ends them in
    transit ('ctr_base\\x00x' arrives as 'ctr_base', '\\x00' as '')."""
    return text.split("\x00", 1)[0]


def expected_goal_field(graph, frame, xyz) -> str | None:
    """The field a refusal must name, or None. Frames: ctr_base / empty as they are; any other is
    transformed with the transform the graph publishes (sim_node's world -> ctr_base, policy_node's
    goal plane), looked up in the tf buffer (ctr_sim.ros_common.tf_buffer, tested on its own); none: refused."""
    from ctr_sim.ros_common.tf_buffer import TransformError

    frame = received_string(frame)
    matrix = None
    if frame not in ("ctr_base", ""):
        try:
            matrix = graph.policy.goal_frames.buffer.lookup("ctr_base", frame, 0.0)
        except TransformError:
            return "header.frame_id"
    for axis, v in zip("xyz", xyz):
        if not math.isfinite(v):
            return f"point.{axis}"
    point = np.asarray(xyz, dtype=float) if matrix is None else matrix[:3, :3] @ np.asarray(xyz, dtype=float) + matrix[:3, 3]
    if not graph.policy.workspace.contains(point[None])[0]:
        return "outside the workspace"
    return None


@FUZZ
@given(frame=FRAMES, xyz=point_strategy(TIPS))
@example(frame="\x00", xyz=(0.0, 0.0, 1.0))  # arrives as '': refused for the workspace, not the frame
@example(frame="ctr_base\x00x", xyz=tuple(float(v) for v in TIPS[0]))  # arrives as 'ctr_base': accepted
def test_fuzz_goal_topic(graph, frame, xyz):
    stop_task(graph)
    msg = PointStamped()
    msg.header.frame_id = frame
    msg.point.x, msg.point.y, msg.point.z = xyz
    refusals = graph.policy.refusals
    graph.goal_pub.publish(msg)
    assert graph.client.spin_until(lambda: graph.policy.refusals > refusals or graph.policy.task is not None
                                   or graph.policy.last_outcome.startswith("reached"), 10.0)
    field = expected_goal_field(graph, frame, xyz)
    if field:
        assert graph.policy.refusals == refusals + 1 and graph.policy.task is None, "silently accepted"
        assert field in graph.policy.last_refusal and len(graph.policy.last_refusal) < 400
    else:
        assert graph.policy.refusals == refusals
    stop_task(graph)
    still_serving(graph)


tolerances = st.one_of(st.just(0.0), st.floats(1e-6, 0.02), ANY_FLOAT)
timeouts = st.one_of(st.just(0.0), st.floats(0.1, 5.0), ANY_FLOAT)


@FUZZ
@given(frame=FRAMES, xyz=point_strategy(TIPS), tolerance_m=tolerances, timeout_s=timeouts)
def test_fuzz_reach_goal_requests(graph, frame, xyz, tolerance_m, timeout_s):
    stop_task(graph)
    goal = graph.reach_goal(xyz, tolerance_m, timeout_s)
    goal.goal.header.frame_id = frame
    handle = graph.send(ReachGoal, "reach_goal", goal)
    assert handle.accepted
    field = (expected_goal_field(graph, frame, xyz) or (pv.tolerance_problem(tolerance_m) and "tolerance_m")
             or (pv.timeout_problem(timeout_s, 3600.0) and "timeout_s"))
    if not field:
        handle.cancel_goal_async()
    response = graph.result(handle, 30.0)  # every accepted action ends with a result
    if field:
        assert response.status == GoalStatus.STATUS_ABORTED and field in response.result.message, response.result.message
        assert response.result.steps == 0
    else:
        assert response.status in (GoalStatus.STATUS_CANCELED, GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED)
        assert "must" not in response.result.message, f"a valid request was refused: {response.result.message}"
    still_serving(graph)


@FUZZ
@given(points=st.lists(point_strategy(TIPS), max_size=12), frame=FRAMES, tolerance_m=tolerances)
def test_fuzz_follow_path_requests(graph, points, frame, tolerance_m):
    stop_task(graph)
    goal = FollowPath.Goal(path=path_msg(Time(), np.asarray(points, dtype=float).reshape(-1, 3), frame_id=frame), tolerance_m=tolerance_m)
    handle = graph.send(FollowPath, "follow_path", goal)
    assert handle.accepted
    found = [f for f in (expected_goal_field(graph, frame, p) for p in points) if f]
    # The node checks every frame first, then every coordinate, then the workspace.
    found.sort(key=lambda f: 0 if "frame" in f else 1 if f.startswith("point.") else 2)
    fields = ["path.poses: the path has no waypoints"] if not points else found
    if not fields and pv.tolerance_problem(tolerance_m):
        fields = ["tolerance_m"]
    if not fields:
        handle.cancel_goal_async()
    response = graph.result(handle, 30.0)
    if fields:
        assert response.status == GoalStatus.STATUS_ABORTED, "silently accepted"
        assert fields[0].replace("point.", "pose.position.") in response.result.message, response.result.message
    else:
        assert "must" not in response.result.message, response.result.message
    still_serving(graph)


# --- services -----------------------------------------------------------------------------------
@FUZZ
@given(rotation=arrays(3.0), extension=st.one_of(arrays(0.15).map(lambda v: [-abs(x) if math.isfinite(x) else x for x in v]), arrays(1.0)),
       randomize=st.booleans())
def test_fuzz_services(graph, rotation, extension, randomize):
    stop_task(graph)
    sim = graph.sim
    before = sim.rotation_rad.copy(), sim.extension_m.copy()
    request = SetJoints.Request(rotation_rad=[float(v) for v in rotation], extension_m=[float(v) for v in extension])
    response = call(graph, SetJoints, "set_joints", request)
    bad = (any(not math.isfinite(v) for v in list(rotation) + list(extension))
           or len(rotation) not in (0, N) or len(extension) not in (0, N))
    if bad:
        assert not response.success, "silently accepted"
        assert "rotation_rad" in response.message or "extension_m" in response.message, response.message
        np.testing.assert_array_equal(sim.rotation_rad, before[0])
        np.testing.assert_array_equal(sim.extension_m, before[1])
    if response.success:
        np.testing.assert_allclose(response.extension_m, sim.extension_m)
    assert kinematics.extensions_feasible(sim.tubes, sim.extension_m)
    reset = call(graph, ResetRobot, "reset_robot", ResetRobot.Request(randomize=randomize))
    assert reset.success and kinematics.extensions_feasible(sim.tubes, np.asarray(reset.extension_m))
    still_serving(graph)


# --- parameters ---------------------------------------------------------------------------------
values = st.one_of(ANY_FLOAT, st.integers(-10**6, 10**6), st.text(max_size=8), st.booleans(),
                   st.lists(st.floats(-1, 1), max_size=3))
SIM_NUMBERS = ("rate_hz", "backbone_rate_hz", "max_rotation_step_rad", "max_extension_step_m", "command_timeout_s")
POLICY_NUMBERS = ("control_rate_hz", "goal_tolerance_m", "state_timeout_s", "workspace_margin_m", "goal_timeout_s",
                  "path_timeout_s", "settle_s")


@FUZZ
@given(which=st.sampled_from(["sim", "policy"]), data=st.data(), value=values)
def test_fuzz_parameters(graph, which, data, value):
    node = graph.sim if which == "sim" else graph.policy
    names = SIM_NUMBERS + ("over_limit_policy", "seed") if which == "sim" else POLICY_NUMBERS + ("path_steps_per_waypoint", "approach_steps", "catch_up_periods")
    name = data.draw(st.sampled_from(names))
    old = node.get_parameter(name).value
    try:
        result = node.set_parameters([Parameter(name, value=value)])[0]
        accepted, reason = result.successful, result.reason
    except Exception as exc:  # noqa: BLE001 - rclpy raises for a value of the wrong type
        accepted, reason = False, f"{name}: {exc}"
    new = node.get_parameter(name).value
    if accepted:
        if name in SIM_NUMBERS + POLICY_NUMBERS:
            assert isinstance(new, (int, float)) and not isinstance(new, bool) and math.isfinite(new) and new >= 0, \
                f"silently accepted {name}={new!r}"
        # Leave the graph as it was for the other examples.
        node.set_parameters([Parameter(name, value=old)])
    else:
        assert new == old or (isinstance(old, float) and math.isnan(old)), "a refused value was applied"
        assert name in reason or "type" in reason.lower(), reason
    still_serving(graph)
