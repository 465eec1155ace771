"""What policy_node drives to, for RViz, Foxglove and bags: ``current_goal``, ``current_path``, ``goal_markers``.

All three are transient local (a display or recorder that starts later still gets the latest):
``current_goal`` (geometry_msgs/PointStamped, frame ``ctr_base``) is the point the policy's goal
input holds now: the goal of ``reach_goal`` / ``goal`` / ``goal_pose`` / ``clicked_point``, or the
current waypoint of a path (republished when the follower advances); ``current_path``
(nav_msgs/Path) the active path; ``goal_markers`` both as markers
(:func:`ctr_sim.ros_common.visualization.goal_markers`: a green sphere and a green line).
"""

from __future__ import annotations

import numpy as np
from geometry_msgs.msg import PointStamped
from nav_msgs.msg import Path
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from ctr_sim.ros_common.ros_conversions import BASE_FRAME, path_msg, point_msg


class GoalDisplay:
    """Publishes the current goal and path of ``node`` (see the module docstring)."""

    def __init__(self, node, frame_id: str = BASE_FRAME):
        from visualization_msgs.msg import MarkerArray

        self.node, self.frame_id = node, frame_id  # the robot's base frame (<frame_prefix>ctr_base)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._goal_pub = node.create_publisher(PointStamped, "current_goal", latched)
        self._path_pub = node.create_publisher(Path, "current_path", latched)
        self._marker_pub = node.create_publisher(MarkerArray, "goal_markers", latched)
        self._path_m: np.ndarray | None = None

    def show(self, goal_m, path_m: np.ndarray | None | bool = False) -> None:
        """Publish ``goal_m`` (m); ``path_m`` a new path (k, 3), None for none, False to keep the current one."""
        from ctr_sim.ros_common.visualization import goal_markers

        stamp = self.node.get_clock().now().to_msg()
        if path_m is not False:
            self._path_m = None if path_m is None else np.asarray(path_m, dtype=float)
            if self._path_m is not None:
                self._path_pub.publish(path_msg(stamp, self._path_m, self.frame_id))
        goal = PointStamped()
        goal.header.stamp = stamp
        goal.header.frame_id = self.frame_id
        goal.point = point_msg(goal_m)
        self._goal_pub.publish(goal)
        markers = goal_markers(stamp, goal_m, self._path_m, self.frame_id)
        if path_m is False:  # the path marker is unchanged: only the goal sphere (a path of 100 points costs ms)
            markers.markers = [m for m in markers.markers if m.ns == "goal"]
        self._marker_pub.publish(markers)
