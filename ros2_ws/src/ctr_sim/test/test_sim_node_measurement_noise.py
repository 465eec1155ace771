"""sim_node's simulated sensors (issue #31, rung 4 over the graph): measured topics carry tracker and
encoder noise of the set size, the robot moves from its true joints, ``true_tip_pose`` is the truth."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ctr_interfaces.srv import SetJoints
from geometry_msgs.msg import PoseStamped
from rclpy.exceptions import InvalidParameterValueException
from rclpy.parameter import Parameter

from ctr_sim.core import kinematics
from ctr_sim.driver.measurement_noise import MeasurementNoise
from ctr_sim.driver.sim_node import SimNode
from ctr_sim.ros_common.ros_conversions import joints_from_joint_state
from ctr_sim.testing import spin_until

from test_sim_node import Harness

TIP_NOISE_M = 0.0008  # rung 4: the tracker noise of the authors' sim-to-real study
JOINT_NOISE_RAD = math.radians(1.0)


def _xyz(msg: PoseStamped) -> np.ndarray:
    return np.array([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])


# ----------------------------------------------------------------------------- ROS-free
def test_readings_have_the_set_spread_and_none_without_noise():
    rotation, extension, tip = np.array([3.1, -0.2]), np.array([-0.05, -0.02]), np.array([0.01, -0.02, 0.1])
    noise = MeasurementNoise(TIP_NOISE_M, JOINT_NOISE_RAD, seed=4)
    readings = [noise.measure(rotation, extension, tip) for _ in range(4000)]
    tips = np.array([r[2] for r in readings])
    np.testing.assert_allclose(tips.std(axis=0), TIP_NOISE_M, rtol=0.06)
    np.testing.assert_allclose(tips.mean(axis=0), tip, atol=4 * TIP_NOISE_M / math.sqrt(4000))
    rotations = np.array([r[0] for r in readings])
    offsets = kinematics.wrap_angle_rad(rotations - rotation)  # tube 1 sits near pi: readings wrap into (-pi, pi]
    np.testing.assert_allclose(offsets.std(axis=0), JOINT_NOISE_RAD, rtol=0.06)
    assert np.all(rotations <= math.pi) and np.all(rotations > -math.pi) and np.any(rotations[:, 0] < 0.0)
    assert all(np.array_equal(r[1], extension) for r in readings)  # extensions are not disturbed
    # the same seed gives the same readings; no noise gives the truth
    again = MeasurementNoise(TIP_NOISE_M, JOINT_NOISE_RAD, seed=4).measure(rotation, extension, tip)
    assert all(np.array_equal(a, b) for a, b in zip(again, readings[0]))
    quiet = MeasurementNoise()
    assert not quiet.active and all(np.array_equal(a, b) for a, b in zip(quiet.measure(rotation, extension, tip), (rotation, extension, tip)))


@pytest.mark.parametrize("field, value", [("tip_noise_m", -1e-3), ("tip_noise_m", float("nan")), ("joint_noise_rad", float("inf"))])
def test_a_bad_spread_is_refused_naming_it(field, value):
    with pytest.raises(ValueError, match=field):
        MeasurementNoise(**{field: value})


# ----------------------------------------------------------------------------- over DDS
@pytest.fixture
def noisy(ros_context):
    h = Harness(ros_context, tubes="paper2", tip_noise_m=TIP_NOISE_M, joint_noise_rad=JOINT_NOISE_RAD, noise_seed=3, rate_hz=500.0)
    h.true_tips = []
    h.client.create_subscription(PoseStamped, "true_tip_pose", h.true_tips.append, 10)
    yield h
    h.close()


def test_measured_topics_are_noisy_the_true_tip_is_the_robots_and_commands_move_the_true_joints(noisy):
    h = noisy
    tubes = kinematics.paper_tubes(2)
    rotation0, extension0 = h.sim.rotation_rad.copy(), h.sim.extension_m.copy()
    for _ in range(3):
        h.send(rotation=[math.radians(2.0), -math.radians(1.0)], extension=[0.0005, 0.0])
    # the robot moved from its true joints by exactly the three increments, whatever the readings said
    np.testing.assert_allclose(h.sim.rotation_rad, kinematics.wrap_angle_rad(rotation0 + np.radians([6.0, -3.0])), atol=1e-12)
    np.testing.assert_allclose(h.sim.extension_m, extension0 + [0.0015, 0.0], atol=1e-12)
    true_tip = kinematics.tip_positions(tubes, h.sim.rotation_rad, h.sim.extension_m)
    after_ns = h.sim.get_clock().now().nanoseconds  # states queued before the last command are left out by their stamps

    def later(msgs):
        return [m for m in msgs if m.header.stamp.sec * 10**9 + m.header.stamp.nanosec >= after_ns]

    assert spin_until(h.executor, lambda: min(len(later(x)) for x in (h.tips, h.joint_states, h.true_tips)) >= 300, 20.0)
    h.tips[:], h.joint_states[:], h.true_tips[:] = later(h.tips), later(h.joint_states), later(h.true_tips)
    tips = np.array([_xyz(m) for m in h.tips[:300]])
    np.testing.assert_allclose(tips.std(axis=0), TIP_NOISE_M, rtol=0.2)
    np.testing.assert_allclose(tips.mean(axis=0), true_tip, atol=4 * TIP_NOISE_M / math.sqrt(300))
    for msg in h.true_tips[:300]:  # the truth, under the same stamps as the readings
        np.testing.assert_allclose(_xyz(msg), true_tip, atol=1e-12)
    assert {m.header.stamp.nanosec for m in h.true_tips[:50]} & {m.header.stamp.nanosec for m in h.tips[:60]}
    joints = [joints_from_joint_state(m, 2) for m in h.joint_states[:300]]
    offsets = kinematics.wrap_angle_rad(np.array([r for r, _ in joints]) - h.sim.rotation_rad)
    np.testing.assert_allclose(offsets.std(axis=0), JOINT_NOISE_RAD, rtol=0.2)
    assert all(np.array_equal(e, h.sim.extension_m) for _, e in joints)


def test_a_service_answer_is_measured_and_the_noise_can_be_turned_off_at_run_time(noisy):
    h = noisy
    request = SetJoints.Request(rotation_rad=[0.3, -0.4], extension_m=[-0.05, -0.02])
    answer = h.call(SetJoints, "set_joints", request)
    assert answer.success
    np.testing.assert_allclose(h.sim.rotation_rad, [0.3, -0.4], atol=1e-12)  # the robot is where it was sent
    assert not np.allclose(answer.rotation_rad, [0.3, -0.4], atol=1e-9)  # ... and the answer is a reading
    assert abs(answer.tip.x - h.sim.tip_m[0]) < 6 * TIP_NOISE_M
    h.sim.set_parameters([Parameter("tip_noise_m", value=0.0), Parameter("joint_noise_rad", value=0.0)])
    after_ns = h.sim.get_clock().now().nanoseconds

    def later():
        return [m for m in h.tips if m.header.stamp.sec * 10**9 + m.header.stamp.nanosec >= after_ns]

    assert spin_until(h.executor, lambda: len(later()) >= 3)
    for msg in later():
        np.testing.assert_allclose(_xyz(msg), h.sim.tip_m, atol=0.0)


def test_an_out_of_range_spread_is_refused_naming_the_parameter(ros_context, noisy):
    result = noisy.sim.set_parameters([Parameter("tip_noise_m", value=0.5)])[0]
    assert not result.successful and "tip_noise_m" in result.reason
    assert noisy.sim.noise.tip_noise_m == TIP_NOISE_M  # nothing applied
    with pytest.raises(InvalidParameterValueException, match="joint_noise_rad"):
        SimNode(context=ros_context, parameter_overrides=[Parameter("joint_noise_rad", value=-0.1)])
