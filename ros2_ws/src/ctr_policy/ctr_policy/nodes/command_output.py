"""Where policy_node's commands go: ``joint_delta`` (ctr_interfaces/JointDelta) or ``joint_commands`` (ros2_control).

``command_interface`` parameter:
    ``joint_delta`` (default): one increment per message (sim_node, or a driver that takes JointDelta).
    ``joint_commands``: sensor_msgs/JointState with the absolute position targets of every joint
        (``tube_<i>_rotation`` rad, ``tube_<i>_extension`` m), the state the command was computed
        from plus its increment (rotation wrapped to (-pi, pi]): topic_based_ros2_control's command
        topic, so policy_node can drive a robot behind a ros2_control hardware interface (or sim_node,
        which takes both; :mod:`ctr_sim.driver.joint_commands`). The increments are within the step limits,
        so a driver that limits per step moves exactly as with JointDelta.
Each message is stamped with the node clock. The one-controller-at-a-time check
(:mod:`ctr_policy.nodes.command_arbiter`) watches the topic in use.
"""

from __future__ import annotations

from rclpy.qos import QoSProfile

from ctr_sim.driver.joint_commands import command_positions
from ctr_sim.ros_common.node_parameters import NodeParameter
from ctr_sim.ros_common.ros_conversions import joint_names

INTERFACES = ("joint_delta", "joint_commands")
PARAMETER = NodeParameter("joint_delta", "where commands go: joint_delta (ctr_interfaces/JointDelta increments) or joint_commands "
                          "(sensor_msgs/JointState absolute positions, topic_based_ros2_control; read-only)", "str",
                          choices=INTERFACES, read_only=True)


class CommandOutput:
    """One publisher of commands in the chosen interface; :meth:`send` publishes one step."""

    def __init__(self, node, interface: str, n_tubes: int, frame_id: str):
        self.node, self.interface, self.topic = node, interface, interface
        if interface == "joint_commands":
            from sensor_msgs.msg import JointState

            self._msg = JointState()
            self._msg.name = joint_names(n_tubes)
            self._msg.header.frame_id = frame_id
            self._pub = node.create_publisher(JointState, "joint_commands", QoSProfile(depth=10))
        else:
            from ctr_interfaces.msg import JointDelta

            self._msg = JointDelta()
            self._pub = node.create_publisher(JointDelta, "joint_delta", QoSProfile(depth=10))

    def send(self, stamp, rotation_rad, extension_m, rotation_delta, extension_delta) -> None:
        """Publish the step ``(rotation_delta, extension_delta)`` computed from joints ``(rotation_rad, extension_m)``."""
        msg = self._msg  # one message updated in place: publish() has converted it when it returns
        msg.header.stamp = stamp
        if self.interface == "joint_commands":
            msg.position = command_positions(rotation_rad, extension_m, rotation_delta, extension_delta)
        else:
            msg.rotation_delta_rad = rotation_delta.tolist()
            msg.extension_delta_m = extension_delta.tolist()
        self._pub.publish(msg)
