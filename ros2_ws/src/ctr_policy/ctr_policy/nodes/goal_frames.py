"""Goals in any frame: points and paths transformed into the robot's base frame with tf at their stamp.

policy_node takes goals (``goal``, ``goal_pose``, ``clicked_point``, ``path``, the actions) in any
frame with a transform to its base frame ``<frame_prefix>ctr_base`` on ``/tf`` / ``/tf_static``
(e.g. ``world``, another robot's frames, the goal plane below). Each point is transformed at its
message's stamp (a pose's own header, else the path's; stamp 0 = the latest transform), as
``tf2_ros.Buffer.transform`` does; :class:`ctr_sim.ros_common.tf_buffer.TransformBuffer` is the lookup
(tf2_ros has no wheel here). Without a transform the goal is refused with the field and the reason,
e.g. ``goal.header.frame_id: no transform from 'map' to 'robot1/ctr_base': frame 'map' is unknown
(frames heard: ...)``. An empty frame_id means the base frame.

The 3-D goal convention for RViz and Foxglove: the node publishes a static frame
``<frame_prefix>ctr_goal_plane`` = the base frame shifted ``goal_plane_z_m`` (default 0.07 m, the
median height of the reachable tips of the Table 1 sets) along its z axis. With that frame as RViz's
fixed frame, "2D Goal Pose" (z = 0 in the fixed frame) and "Publish Point" on the grid give points
at that height above the base, inside the workspace; changing ``goal_plane_z_m`` at run time
(``ctr param-set policy_node goal_plane_z_m 0.1``) moves the plane (and the grid drawn in it).
"""

from __future__ import annotations


import numpy as np

from ctr_sim.core.frames import BASE_FRAME, GOAL_PLANE_FRAME, frame_prefix_problem, prefixed
from ctr_sim.ros_common.node_parameters import NodeParameter
from ctr_sim.ros_common.tf_buffer import TfListener, TransformBuffer, TransformError, short_name

DEFAULT_GOAL_PLANE_Z_M = 0.07

PARAMETERS = {
    "frame_prefix": NodeParameter("", "prefix of this robot's frame names, as on sim_node (e.g. 'robot1/': goals are "
                                  "transformed into robot1/ctr_base; read-only)", "str", read_only=True,
                                  check=lambda v: (frame_prefix_problem(v) or "")[len("frame_prefix: "):] or None),
    "goal_plane_z_m": NodeParameter(DEFAULT_GOAL_PLANE_Z_M, "height of the ctr_goal_plane frame above the base (m): RViz's "
                                    "2-D goal tools with that fixed frame give goals at this height", unit="m", low=-1.0, high=1.0),
}


YOUNG_LISTENER_S = 2.0  # a listener this new may not have every latched /tf_static yet


class GoalFrames:
    """The goal-frame side of one policy_node: a tf listener, the goal-plane frame, transforms of goals."""

    def __init__(self, node, frame_prefix: str, goal_plane_z_m: float):
        problem = frame_prefix_problem(frame_prefix)
        if problem:
            raise ValueError(problem)
        self.node = node
        self.base_frame = prefixed(frame_prefix, BASE_FRAME)
        self.plane_frame = prefixed(frame_prefix, GOAL_PLANE_FRAME)
        self.buffer = TransformBuffer()
        self.transformed = 0  # goals / paths that came in another frame
        try:
            self.listener = TfListener(node, self.buffer)
        except ImportError:  # tf2_msgs missing: only the base frame is accepted
            self.listener = None
        self._plane_pub = None
        self.set_plane(goal_plane_z_m)

    def set_plane(self, z_m: float) -> None:
        """(Re)publish the static ``base -> goal plane`` transform at ``z_m`` (and know it locally)."""
        self.plane_z_m = float(z_m)
        self.buffer.set_transform(self.base_frame, self.plane_frame, 0.0, (0.0, 0.0, self.plane_z_m), (0, 0, 0, 1), static=True)
        if self.listener is None:
            return
        from geometry_msgs.msg import TransformStamped
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from tf2_msgs.msg import TFMessage

        if self._plane_pub is None:
            latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self._plane_pub = self.node.create_publisher(TFMessage, "/tf_static", latched)
        tr = TransformStamped()
        tr.header.stamp = self.node.get_clock().now().to_msg()
        tr.header.frame_id, tr.child_frame_id = self.base_frame, self.plane_frame
        tr.transform.translation.z = self.plane_z_m
        tr.transform.rotation.w = 1.0
        self._plane_pub.publish(TFMessage(transforms=[tr]))

    def matrix(self, frame_id: str, stamp) -> tuple[np.ndarray | None, str]:
        """4x4 from ``frame_id`` into the base frame at ``stamp`` (builtin Time), or (None, why)."""
        if frame_id in ("", self.base_frame):
            return None, ""
        if self.listener is None:
            return None, f"must be {self.base_frame!r} (or empty): tf2_msgs is not installed, so no other frame can be transformed, got {short_name(frame_id)}"
        stamp_s = stamp.sec + stamp.nanosec * 1e-9
        try:
            return self.buffer.lookup(self.base_frame, frame_id, stamp_s), ""
        except TransformError as exc:
            return None, str(exc)

    def may_still_arrive(self, now_s: float) -> bool:
        """Whether a missing transform may still be on its way: the listener heard nothing yet or
        started less than YOUNG_LISTENER_S ago (the latched /tf_static of the base can come in the same
        executor pass as a first goal). Later a missing transform is refused at once."""
        heard = None if self.listener is None else self.listener.first_heard_s
        return self.listener is not None and (heard is None or now_s - heard < YOUNG_LISTENER_S)

    def point(self, xyz, header, field_prefix: str) -> tuple[np.ndarray | None, str]:
        """``xyz`` (m) of a message with ``header`` in the base frame, or (None, a refusal naming the field)."""
        m, why = self.matrix(header.frame_id, header.stamp)
        xyz = np.asarray([float(v) for v in xyz], dtype=float)
        if why:
            return None, f"{field_prefix}.header.frame_id: {why}"
        if m is None:
            return xyz, ""
        self.transformed += 1
        if not np.all(np.isfinite(xyz)):
            return xyz, ""  # the finiteness check names the field
        return xyz @ m[:3, :3].T + m[:3, 3], ""

    def path(self, path, field_prefix: str = "path"):
        """``path`` (nav_msgs/Path) with every pose in the base frame, or (None, a refusal naming the field).

        Returns the message itself when every pose is in the base frame already (the common case
        costs nothing), else a new Path in the base frame.
        """
        frame = path.header.frame_id
        if all((p.header.frame_id or frame) in ("", self.base_frame) for p in path.poses):
            return path, ""
        from nav_msgs.msg import Path
        from geometry_msgs.msg import PoseStamped

        out = Path()
        out.header.stamp = path.header.stamp
        out.header.frame_id = self.base_frame
        cache: dict = {}
        for i, pose in enumerate(path.poses):
            own = pose.header.frame_id
            header = pose.header if own else path.header
            key = (header.frame_id, header.stamp.sec, header.stamp.nanosec)
            if key not in cache:
                cache[key] = self.matrix(header.frame_id, header.stamp)
            m, why = cache[key]
            if why:
                where = f"{field_prefix}.poses[{i}].header.frame_id" if own else f"{field_prefix}.header.frame_id"
                return None, f"{where}: {why}"
            p = pose.pose.position
            xyz = np.array([p.x, p.y, p.z], dtype=float)
            if m is not None and np.all(np.isfinite(xyz)):
                xyz = m[:3, :3] @ xyz + m[:3, 3]
            q = PoseStamped()
            q.header.stamp = header.stamp
            q.pose.position.x, q.pose.position.y, q.pose.position.z = (float(v) for v in xyz)
            q.pose.orientation.w = 1.0
            out.poses.append(q)
        self.transformed += 1
        return out, ""
