"""sim_node's joint_commands (topic_based_ros2_control's absolute position commands): step-limited and checked."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from ctr_sim.driver.joint_commands import command_positions, increments_towards
from ctr_sim.ros_common.ros_conversions import joint_names

NAMES = joint_names(3)


def test_increments_point_to_the_target_the_short_way_and_unnamed_or_nan_joints_hold():
    rot, ext = np.array([3.0, 0.0, 0.0]), np.array([-0.05, -0.03, -0.01])
    d_rot, d_ext = increments_towards(["tube_1_rotation", "tube_2_extension", "tube_3_extension"], [-3.0, -0.02, math.nan],
                                      NAMES, rot, ext)
    np.testing.assert_allclose(d_rot, [2 * math.pi - 6.0, 0.0, 0.0])  # 3 -> -3 rad: +0.28 rad, not -6 rad
    np.testing.assert_allclose(d_ext, [0.0, 0.01, 0.0])
    assert command_positions(rot, ext, d_rot, d_ext)[0] == pytest.approx(-3.0)


@pytest.mark.parametrize("names,positions,field", [
    (["tube_9_rotation"], [0.0], "joint_commands.name[0]: unknown joint 'tube_9_rotation'"),
    (["tube_1_rotation", "tube_1_rotation"], [0.0, 0.0], "named twice"),
    (["tube_1_rotation"], [], "joint_commands.position: 0 entries for 1 names"),
    (["tube_1_rotation"], [math.inf], "joint_commands.position[0] (tube_1_rotation): must be finite"),
    (["tube_1_rotation"], [math.nan], "no finite target"),
])
def test_bad_commands_name_the_field(names, positions, field):
    with pytest.raises(ValueError, match=field.replace("(", r"\(").replace(")", r"\)").replace("[", r"\[").replace("]", r"\]")):
        increments_towards(names, positions, NAMES, np.zeros(3), np.array([-0.05, -0.03, -0.01]))


rclpy = pytest.importorskip("rclpy")


def test_sim_node_moves_one_limited_step_per_command_towards_a_far_target(ros_context):
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from sensor_msgs.msg import JointState

    from ctr_sim.driver.sim_node import SimNode

    sim = SimNode(context=ros_context, parameter_overrides=[Parameter("tubes", value="paper3")])
    client = Node("joint_commands_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (sim, client):
        executor.add_node(node)
    try:
        pub = client.create_publisher(JointState, "joint_commands", 10)
        def spin(predicate, timeout_s: float = 10.0) -> bool:
            deadline = time.monotonic() + timeout_s
            while not predicate() and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.02)
            return bool(predicate())

        assert spin(lambda: pub.get_subscription_count() > 0)
        start_rot, start_ext = sim.rotation_rad.copy(), sim.extension_m.copy()
        msg = JointState(name=["tube_1_rotation", "tube_3_extension"], position=[start_rot[0] + 1.0, start_ext[2] + 0.005])
        for k in range(3):
            msg.header.stamp = client.get_clock().now().to_msg()
            pub.publish(msg)
            assert spin(lambda: sim.commands_applied == k + 1)
        # three commands, each at most one step (5 deg, 1 mm) towards the target; the other joints held
        np.testing.assert_allclose(sim.rotation_rad[0] - start_rot[0], 3 * sim.limits.rotation_rad, atol=1e-9)
        np.testing.assert_allclose(sim.extension_m[2] - start_ext[2], 3 * sim.limits.extension_m, atol=1e-9)
        np.testing.assert_array_equal(sim.rotation_rad[1:], start_rot[1:])
        pub.publish(JointState(name=["tube_7_rotation"], position=[0.0]))
        assert spin(lambda: sim.commands_rejected == 1 and "unknown joint 'tube_7_rotation'" in sim.last_problem)
        assert sim.commands_applied == 3
    finally:
        executor.shutdown()
        client.destroy_node()
        sim.destroy_node()
