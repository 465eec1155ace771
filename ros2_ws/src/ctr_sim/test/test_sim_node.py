"""sim_node on a real ROS graph: in-process nodes on a fresh Context, and the installed executable."""

from __future__ import annotations

import math
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import rclpy
from ctr_interfaces.msg import JointDelta, RobotState
from ctr_interfaces.srv import ResetRobot, SampleGoal, SetJoints
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Path as PathMsg
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState

from ctr_sim.core import kinematics
from ctr_sim.ros_common.ros_conversions import joints_from_joint_state
from ctr_sim.driver.sim_node import SimNode
from ctr_sim.testing import installed_executable, ros_env, spin_for, spin_until

pytestmark = pytest.mark.timeout(60)
TUBES = kinematics.paper_tubes(3)
STEP_ROT = math.radians(5.0)


class Harness:
    """sim_node plus a client node that records what sim_node publishes."""

    def __init__(self, context, **parameters):
        overrides = [Parameter(k, value=v) for k, v in parameters.items()]
        self.sim = SimNode(context=context, parameter_overrides=overrides)
        self.client = Node("test_client", context=context)
        self.joint_states: list[JointState] = []
        self.tips: list[PoseStamped] = []
        self.client.create_subscription(JointState, "joint_states", self.joint_states.append, 10)
        self.client.create_subscription(PoseStamped, "tip_pose", self.tips.append, 10)
        self.pub = self.client.create_publisher(JointDelta, "joint_delta", 10)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.sim)
        self.executor.add_node(self.client)
        assert spin_until(self.executor, lambda: self.pub.get_subscription_count() > 0 and self.tips)

    def send(self, rotation=(), extension=(), stamp=None):
        msg = JointDelta()
        msg.header.stamp = stamp if stamp is not None else self.client.get_clock().now().to_msg()
        msg.rotation_delta_rad = [float(v) for v in rotation]
        msg.extension_delta_m = [float(v) for v in extension]
        handled = self.sim.commands_applied + self.sim.commands_rejected + self.sim.commands_stale
        self.pub.publish(msg)
        assert spin_until(
            self.executor,
            lambda: self.sim.commands_applied + self.sim.commands_rejected + self.sim.commands_stale > handled,
        ), "sim_node did not handle the command"

    def call(self, srv_type, name, request):
        client = self.client.create_client(srv_type, name)
        assert spin_until(self.executor, client.service_is_ready)
        future = client.call_async(request)
        assert spin_until(self.executor, future.done)
        return future.result()

    def close(self):
        self.executor.shutdown()
        self.sim.destroy_node()
        self.client.destroy_node()


@pytest.fixture
def harness(ros_context, request):
    params = getattr(request, "param", {})
    h = Harness(ros_context, **params)
    yield h
    h.close()


def state(h):
    return h.sim.rotation_rad.copy(), h.sim.extension_m.copy()


def test_publishes_named_joint_states_and_the_matching_tip(harness):
    assert spin_until(harness.executor, lambda: harness.joint_states and harness.tips)
    js = harness.joint_states[-1]
    assert list(js.name) == ["tube_1_rotation", "tube_2_rotation", "tube_3_rotation",
                             "tube_1_extension", "tube_2_extension", "tube_3_extension"]
    rotation, extension = joints_from_joint_state(js, 3)
    np.testing.assert_allclose(rotation, 0.0)
    np.testing.assert_allclose(extension, -0.5 * np.asarray(TUBES.lengths_m))  # documented default
    tip = harness.tips[-1]
    assert tip.header.frame_id == "ctr_base"
    expected = kinematics.tip_positions(TUBES, rotation, extension)
    np.testing.assert_allclose([tip.pose.position.x, tip.pose.position.y, tip.pose.position.z], expected, atol=1e-12)


@pytest.mark.parametrize("harness", [{"rate_hz": 1.0}], indirect=True)
def test_robot_state_is_joint_states_and_tip_pose_in_one_message_and_sent_only_to_a_subscriber(harness):
    sim = harness.sim
    sent = []
    real_publish = sim._robot_state_pub.publish
    sim._robot_state_pub.publish = lambda msg: (sent.append(msg), real_publish(msg))
    sim._publish_state()  # nobody subscribes robot_state yet: nothing is sent
    assert sent == []
    states: list[RobotState] = []
    harness.client.create_subscription(RobotState, "robot_state", states.append, 10)
    assert spin_until(harness.executor, lambda: sim._robot_state_pub.get_subscription_count() > 0)
    harness.joint_states.clear()
    harness.tips.clear()
    harness.send([0.02, -0.01, 0.03], [5e-4, 0.0, -2e-4])
    assert spin_until(harness.executor, lambda: states and harness.joint_states and harness.tips, timeout_s=5.0)
    assert len(sent) == 1  # the command's own publication
    state, joints, tip = states[-1], harness.joint_states[-1], harness.tips[-1]
    assert state.header.stamp == joints.header.stamp == tip.header.stamp  # one state, one stamp
    assert state.header.frame_id == tip.header.frame_id == "ctr_base"
    rotation, extension = joints_from_joint_state(joints, 3)
    np.testing.assert_array_equal(state.rotation_rad, rotation)
    np.testing.assert_array_equal(state.extension_m, extension)
    np.testing.assert_array_equal(state.rotation_rad, sim.rotation_rad)
    assert state.tip == tip.pose  # position and orientation, field by field
    np.testing.assert_allclose([state.tip.position.x, state.tip.position.y, state.tip.position.z],
                               kinematics.tip_positions(TUBES, rotation, extension), rtol=0, atol=1e-12)


def test_state_topics_without_a_subscriber_are_not_sent(harness):
    """joint_states and tip_pose go out while subscribed (the harness is), and stop when nobody listens."""
    sim = harness.sim
    sent = []
    for publisher in (sim._joint_pub, sim._tip_pub):
        real_publish = publisher.publish
        publisher.publish = lambda msg, real=real_publish: (sent.append(type(msg).__name__), real(msg))
    sim._publish_state()
    assert sorted(sent) == ["JointState", "PoseStamped"]
    for subscription in list(harness.client.subscriptions):
        harness.client.destroy_subscription(subscription)
    assert spin_until(harness.executor, lambda: sim._joint_pub.get_subscription_count() == 0 == sim._tip_pub.get_subscription_count())
    sent.clear()
    sim._publish_state()
    assert sent == []


@pytest.mark.parametrize("harness", [{"rate_hz": 1.0}], indirect=True)
def test_a_delta_is_applied_once_and_published_at_once(harness):
    rotation0, extension0 = state(harness)
    harness.joint_states.clear()
    harness.tips.clear()
    harness.send([0.02, -0.01, 0.03], [5e-4, 0.0, -2e-4])
    # The timer runs at 1 Hz: these state messages are the event-driven ones.
    assert spin_until(harness.executor, lambda: harness.joint_states and harness.tips, timeout_s=0.5)
    rotation, extension = joints_from_joint_state(harness.joint_states[-1], 3)
    np.testing.assert_allclose(rotation, rotation0 + [0.02, -0.01, 0.03], atol=1e-12)
    np.testing.assert_allclose(extension, extension0 + [5e-4, 0.0, -2e-4], atol=1e-12)
    tip = harness.tips[-1].pose.position
    np.testing.assert_allclose([tip.x, tip.y, tip.z], kinematics.tip_positions(TUBES, rotation, extension), atol=1e-12)
    harness.executor.spin_once(timeout_sec=0.2)
    np.testing.assert_allclose(harness.sim.rotation_rad, rotation)  # applied once, not integrated over time


@pytest.mark.parametrize("harness", [{"rate_hz": 0.5}], indirect=True)
def test_the_timer_is_quiet_within_two_periods_of_a_commands_state(harness):
    """While commands arrive at least every two rate_hz periods, the states go out on the commands only
    (a closed loop near rate_hz gets one state per command, not the timer's as well); two periods after
    the last command's state the ticks publish again, and without commands every tick does."""
    sim = harness.sim
    sim._state_timer.cancel()  # the ticks are this test's calls only (a period is 2 s here)
    published = []
    original = sim._publish_state
    sim._publish_state = lambda command=False: (published.append(command), original(command))
    sim._publish_state_tick()
    assert published == [False]  # idle: every tick publishes
    harness.send([0.01, 0.0, 0.0], [0.0, 0.0, 0.0])
    assert published == [False, True]  # the command's own publication
    sim._publish_state_tick()
    sim._publish_state_tick()
    assert published == [False, True]  # within two periods of it: quiet
    sim._command_state_ns -= int(2 * 2e9)  # as if two periods had passed since that state
    sim._publish_state_tick()
    sim._publish_state_tick()
    assert published == [False, True, False, False]  # no command for two periods: every tick again


@pytest.mark.parametrize("bad", [math.nan, math.inf])
def test_non_finite_command_is_rejected_and_state_unchanged(harness, bad):
    before = state(harness)
    harness.send([0.0, bad, 0.0], [0.0, 0.0, 0.0])
    assert harness.sim.commands_rejected == 1 and harness.sim.commands_applied == 0
    assert "rotation_delta_rad[1]" in harness.sim.last_problem
    np.testing.assert_array_equal(state(harness)[0], before[0])
    np.testing.assert_array_equal(state(harness)[1], before[1])
    harness.send([0.01, 0.0, 0.0])  # and the node still works
    assert harness.sim.commands_applied == 1


def test_wrong_number_of_tubes_is_rejected(harness):
    before = state(harness)
    harness.send([0.01, 0.01], [0.0, 0.0, 0.0, 0.0])
    assert harness.sim.commands_rejected == 1
    assert "rotation_delta_rad" in harness.sim.last_problem
    np.testing.assert_array_equal(state(harness)[0], before[0])


def test_beyond_limit_is_clipped(harness):
    rotation0, extension0 = state(harness)
    harness.send([1.0, 0.0, -1.0], [0.0, 0.05, 0.0])
    assert harness.sim.commands_applied == 1 and "clipped" in harness.sim.last_problem
    np.testing.assert_allclose(harness.sim.rotation_rad, rotation0 + [STEP_ROT, 0.0, -STEP_ROT], atol=1e-12)
    np.testing.assert_allclose(harness.sim.extension_m, extension0 + [0.0, 1e-3, 0.0], atol=1e-12)


@pytest.mark.parametrize("harness", [{"over_limit_policy": "reject"}], indirect=True)
def test_beyond_limit_is_rejected_under_the_reject_policy(harness):
    before = state(harness)
    harness.send([0.0, 0.0, 0.0], [0.0, 0.05, 0.0])
    assert harness.sim.commands_rejected == 1 and "extension_delta_m[1]" in harness.sim.last_problem
    np.testing.assert_array_equal(state(harness)[1], before[1])


def test_stale_command_is_dropped(harness):
    before = state(harness)
    old = harness.client.get_clock().now() - rclpy.duration.Duration(seconds=2.0)
    harness.send([0.01, 0.0, 0.0], stamp=old.to_msg())
    assert harness.sim.commands_stale == 1 and harness.sim.commands_applied == 0
    np.testing.assert_array_equal(state(harness)[0], before[0])


def test_constraints_hold_after_a_random_command_sequence(harness):
    rng = np.random.default_rng(3)
    for _ in range(60):
        harness.send(rng.uniform(-0.2, 0.2, 3), rng.uniform(-4e-3, 4e-3, 3))
        assert kinematics.extensions_feasible(TUBES, harness.sim.extension_m)
        assert np.all(np.abs(harness.sim.rotation_rad) <= math.pi)
    assert harness.sim.commands_applied == 60
    for js in harness.joint_states:
        _, extension = joints_from_joint_state(js, 3)
        assert kinematics.extensions_feasible(TUBES, extension)


def test_services(harness):
    harness.send([0.05, 0.05, 0.05], [1e-3, 1e-3, 1e-3])
    reset = harness.call(ResetRobot, "reset_robot", ResetRobot.Request(randomize=False))
    assert reset.success
    np.testing.assert_allclose(reset.rotation_rad, 0.0)
    np.testing.assert_allclose(reset.extension_m, -0.5 * np.asarray(TUBES.lengths_m))

    random_reset = harness.call(ResetRobot, "reset_robot", ResetRobot.Request(randomize=True))
    assert random_reset.success and kinematics.extensions_feasible(TUBES, np.array(random_reset.extension_m))
    # random joints, not the initial ones, and the sim's state is what the response says
    assert not np.allclose(random_reset.extension_m, reset.extension_m)
    np.testing.assert_array_equal(harness.sim.extension_m, random_reset.extension_m)
    np.testing.assert_array_equal(harness.sim.rotation_rad, random_reset.rotation_rad)

    good = harness.call(SetJoints, "set_joints", SetJoints.Request(rotation_rad=[0.1, 0.2, 0.3], extension_m=[-0.05, -0.03, -0.01]))
    assert good.success and good.message == "applied"
    np.testing.assert_allclose(harness.sim.extension_m, [-0.05, -0.03, -0.01])
    tip = kinematics.tip_positions(TUBES, np.array([0.1, 0.2, 0.3]), np.array([-0.05, -0.03, -0.01]))
    np.testing.assert_allclose([good.tip.x, good.tip.y, good.tip.z], tip, atol=1e-12)

    nan = harness.call(SetJoints, "set_joints", SetJoints.Request(rotation_rad=[0.0, math.nan, 0.0], extension_m=[0.0] * 3))
    assert not nan.success and "rotation_rad[1]" in nan.message
    np.testing.assert_allclose(harness.sim.extension_m, [-0.05, -0.03, -0.01])  # unchanged

    clipped = harness.call(SetJoints, "set_joints", SetJoints.Request(rotation_rad=[0.0] * 3, extension_m=[0.1, -0.5, 0.0]))
    assert clipped.success and "extension_m" in clipped.message
    assert kinematics.extensions_feasible(TUBES, np.array(clipped.extension_m))

    goal = harness.call(SampleGoal, "sample_goal", SampleGoal.Request())
    assert goal.success and goal.goal.header.frame_id == "ctr_base"
    reached = kinematics.tip_positions(TUBES, np.array(goal.rotation_rad), np.array(goal.extension_m))
    np.testing.assert_allclose([goal.goal.point.x, goal.goal.point.y, goal.goal.point.z], reached, atol=1e-12)
    assert kinematics.extensions_feasible(TUBES, np.array(goal.extension_m))


def test_bad_parameter_changes_are_rejected_with_the_field_named(harness):
    sim = harness.sim
    for name, value in [("rate_hz", -1.0), ("rate_hz", "fast"), ("over_limit_policy", "ignore"),
                        ("max_extension_step_m", 0.0), ("command_timeout_s", -1.0),
                        ("initial_extension_m", [0.01, 0.0, 0.0]), ("initial_rotation_rad", [0.0])]:
        result = sim.set_parameters([Parameter(name, value=value)])[0]
        assert not result.successful, name
        assert name in result.reason, result.reason
    assert not sim.set_parameters([Parameter("tubes", value="paper4")])[0].successful  # read-only
    assert sim.get_parameter("rate_hz").value == 100.0
    assert sim.set_parameters([Parameter("max_extension_step_m", value=1e-4)])[0].successful
    before = state(harness)
    harness.send([], [0.0, 0.0, 5e-4])
    np.testing.assert_allclose(harness.sim.extension_m - before[1], [0.0, 0.0, 1e-4], atol=1e-12)


def test_rate_parameter_change_takes_effect(harness):
    assert harness.sim.set_parameters([Parameter("rate_hz", value=200)])[0].successful  # an int is accepted
    # The rate is what is measured: time windows (0.3 s for the new timer to run, then a 1 s count), not waits.
    spin_for(harness.executor, 0.3)
    harness.tips.clear()
    spin_for(harness.executor, 1.0)
    assert len(harness.tips) > 100, len(harness.tips)


@pytest.mark.parametrize("overrides,field", [({"tubes": "paper7"}, "tubes"), ({"rate_hz": 0.0}, "rate_hz"),
                                             ({"initial_extension_m": [0.1, 0.0, 0.0]}, "initial_extension_m")])
def test_bad_start_configuration_names_the_field(ros_context, overrides, field):
    with pytest.raises(ValueError, match=field):
        SimNode(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])


@pytest.mark.parametrize("harness", [{"tubes": "paper4", "initial_rotation_rad": [0.1, 0.2, 0.3, 0.4],
                                      "initial_extension_m": [-0.1, -0.06, -0.04, -0.01]}], indirect=True)
def test_tube_preset_and_initial_joints(harness):
    assert harness.sim.n_tubes == 4
    np.testing.assert_allclose(harness.sim.rotation_rad, [0.1, 0.2, 0.3, 0.4])
    np.testing.assert_allclose(harness.sim.extension_m, [-0.1, -0.06, -0.04, -0.01])


def test_backbone_ends_at_the_tip(harness):
    paths = []
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    harness.client.create_subscription(PathMsg, "backbone", paths.append, qos)
    assert spin_until(harness.executor, lambda: paths)
    last = paths[-1].poses[-1].pose.position
    np.testing.assert_allclose([last.x, last.y, last.z], harness.sim.tip_m, atol=1e-12)
    assert len(paths[-1].poses) == 1 + 3 * 10 and paths[-1].header.frame_id == "ctr_base"


def test_backbone_and_markers_are_built_only_for_a_subscriber_and_follow_the_joints(harness):
    from visualization_msgs.msg import MarkerArray

    sim = harness.sim
    sim._publish_backbone()  # the timer's callback, nobody subscribed: nothing is built (it would stall a 1 kHz loop)
    assert sim._backbone_msg is None and getattr(sim._vis, "_marker_array", None) is None
    paths, markers = [], []
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    harness.client.create_subscription(PathMsg, "backbone", paths.append, qos)
    harness.client.create_subscription(MarkerArray, "robot_markers", markers.append, qos)
    assert spin_until(harness.executor, lambda: paths and markers)
    harness.send(rotation=[0.05, -0.05, 0.02], extension=[0.0005, 0.0, 0.0])
    expected = kinematics.backbone_points(TUBES, sim.rotation_rad, sim.extension_m, points_per_section=10)

    def shown(path):
        return np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z] for p in path.poses])

    # the next ticks show the new joints (the messages are updated in place, so each must be a fresh copy)
    assert spin_until(harness.executor, lambda: np.allclose(shown(paths[-1]), expected, rtol=0, atol=1e-12))
    np.testing.assert_allclose(shown(paths[-1]), expected, rtol=0, atol=1e-12)
    assert spin_until(harness.executor, lambda: markers[-1].markers[0].points[-1].z == pytest.approx(expected[-1, 2], abs=1e-12), timeout_s=5.0)


# --- the installed executable as its own process (where `ros2 run ctr_sim sim_node` looks) ----------
def test_installed_executable_over_dds(ros_context):
    exe = installed_executable("ctr_sim", "sim_node")
    env = ros_env(ros_context.test_domain_id)
    proc = subprocess.Popen([str(exe), "--ros-args", "-p", "rate_hz:=1000", "-p", "tubes:=paper2"],
                            env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    node = Node("test_remote_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(node)
    try:
        states: list[JointState] = []
        node.create_subscription(JointState, "joint_states", states.append, 100)
        pub = node.create_publisher(JointDelta, "joint_delta", 10)
        assert spin_until(executor, lambda: states and pub.get_subscription_count() > 0, timeout_s=30), "no joint_states"
        rotation0, extension0 = joints_from_joint_state(states[-1], 2)

        states.clear()
        t0 = time.monotonic()
        spin_for(executor, 1.0)  # a measurement window: the rate is what is tested
        rate_hz = len(states) / (time.monotonic() - t0)
        # Lenient: 2 shared cores; benchmarks/bench_sim_node_rate.py measures the real figure.
        assert rate_hz > 200, f"sim_node at rate_hz=1000 delivered only {rate_hz:.0f} Hz"

        msg = JointDelta(rotation_delta_rad=[0.05, 0.0], extension_delta_m=[0.0, -5e-4])
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)

        def moved():
            return states and abs(joints_from_joint_state(states[-1], 2)[0][0] - rotation0[0] - 0.05) < 1e-9

        assert spin_until(executor, moved, timeout_s=5.0)
        _, extension = joints_from_joint_state(states[-1], 2)
        np.testing.assert_allclose(extension, extension0 + [0.0, -5e-4], atol=1e-12)
    finally:
        executor.shutdown()
        node.destroy_node()
        proc.send_signal(signal.SIGINT)
        try:
            out, _ = proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            proc.kill()
            out, _ = proc.communicate()
    assert proc.returncode == 0, out
    assert "2 tubes" in out, out


@pytest.mark.parametrize("setting", ["over_limit_policy:=sometimes", "realtime_priority:=100"])
def test_installed_executable_refuses_a_bad_configuration(domain_id, setting):
    result = subprocess.run([str(installed_executable("ctr_sim", "sim_node")), "--ros-args", "-p", setting],
                            env=ros_env(domain_id), capture_output=True, text=True, timeout=30)
    assert result.returncode == 2
    assert setting.split(":=")[0] in result.stdout + result.stderr


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-v"]))
