"""TF frames and markers of the robot for RViz and Foxglove (the geometry is ROS-free; :class:`SimVisualization` publishes it).

Frames
    With ``frame_prefix`` (e.g. ``robot1/``) every frame below but ``world_frame`` carries it
    (``robot1/ctr_base``, ``robot1/ctr_tip``): several robots share one ``/tf`` with their trees apart.
    ``world -> ctr_base`` (static, on ``/tf_static``, transient local): where the base plate is,
        from the parameters ``world_frame`` (default ``world``; empty = no static transform),
        ``base_xyz_m`` and ``base_rpy_rad`` (roll, pitch, yaw about fixed x, y, z).
    ``ctr_base -> ctr_tip`` (on ``/tf`` with every state, while /tf has a subscriber): the tip
        frame of the kinematics, the product of the section transforms of Eq. 10 from the base to
        the tip (Eq. 11 is its translation; z is the backbone tangent at the tip).
Markers (``robot_markers``, visualization_msgs/MarkerArray, frame ``ctr_base``, with the backbone
when the joints changed, at most every 0.5 s, and only while the topic has a subscriber)
    one LINE_STRIP per tube (namespace ``tubes``, id i = tube i + 1 innermost first) over the part
    in front of the base plate, in its own colour, ``scale.x`` = the tube's ``outer_diameter_m``
    from the tube set. Table 1 of the paper gives no diameters: where the set has none, the
    markers use a display width of 1 mm for tube 1 plus 0.5 mm per tube outwards (display only;
    the kinematics has no diameter). A sphere marks the tip (namespace ``tip``).
Goal and path markers (:func:`goal_markers`) come from policy_node (``goal_markers``).

The transforms are plain 4x4 NumPy arrays; :func:`transform_msg` and :func:`quaternion_xyzw`
convert them. tf2_msgs has no wheel here: scripts/setup.sh builds ``vendor/tf2_msgs`` (the same
TFMessage definition); where tf2_msgs cannot be imported the node publishes no TF and says so.
"""

from __future__ import annotations

import math

import numpy as np

from ctr_sim.core import kinematics
from ctr_sim.core.frames import BASE_FRAME, TIP_FRAME, frame_prefix_problem, prefixed  # noqa: F401 - TIP_FRAME re-exported for the nodes
from ctr_sim.core.tubes import TubeSet

TUBE_COLOURS_RGBA = (  # innermost first (matplotlib's tab10: blue, orange, green, red, purple)
    (0.122, 0.467, 0.706, 1.0), (1.0, 0.498, 0.055, 1.0), (0.173, 0.627, 0.173, 1.0),
    (0.839, 0.153, 0.157, 1.0), (0.580, 0.404, 0.741, 1.0),
)
GOAL_RGBA = (0.0, 0.8, 0.0, 0.9)
PATH_RGBA = (0.0, 0.6, 0.0, 0.6)


# ----------------------------------------------------------------------------- geometry (ROS-free)
def tip_transform(tubes: TubeSet, rotation_rad, extension_m) -> np.ndarray:
    """4x4 pose of the tip frame in ``ctr_base``: the section transforms of Eq. 10 chained base to tip.

    Its translation is the tip position of Eq. 11 (:func:`ctr_sim.core.kinematics.tip_positions`); the
    extensions are projected onto Eqs. 4 and 5 first (:func:`ctr_sim.core.kinematics.tip_frame`).
    """
    beta = kinematics.project_extensions(tubes, np.asarray(extension_m, dtype=float))
    return kinematics.tip_frame(tubes, np.asarray(rotation_rad, dtype=float), beta)


def quaternion_xyzw(matrix: np.ndarray) -> tuple[float, float, float, float]:
    """Unit quaternion (x, y, z, w) of the rotation part of a 4x4 (or 3x3) matrix, w >= 0."""
    (r00, r01, r02), (r10, r11, r12), (r20, r21, r22) = (row[:3] for row in np.asarray(matrix, dtype=float)[:3].tolist())
    trace = r00 + r11 + r22
    if trace > 0.0:
        s = 2.0 * math.sqrt(trace + 1.0)
        q = ((r21 - r12) / s, (r02 - r20) / s, (r10 - r01) / s, 0.25 * s)
    elif r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        q = (0.25 * s, (r01 + r10) / s, (r02 + r20) / s, (r21 - r12) / s)
    elif r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        q = ((r01 + r10) / s, 0.25 * s, (r12 + r21) / s, (r02 - r20) / s)
    else:
        s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
        q = ((r02 + r20) / s, (r12 + r21) / s, 0.25 * s, (r10 - r01) / s)
    norm = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    sign = -1.0 if q[3] < 0.0 else 1.0
    return tuple(sign * v / norm for v in q)


def rpy_matrix(xyz_m, rpy_rad) -> np.ndarray:
    """4x4 transform from a translation (m) and roll, pitch, yaw (rad; R = Rz(yaw) Ry(pitch) Rx(roll))."""
    roll, pitch, yaw = (float(v) for v in rpy_rad)
    cr, sr, cp, sp, cy, sy = math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch), math.cos(yaw), math.sin(yaw)
    t = np.eye(4)
    t[:3, :3] = [[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                 [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                 [-sp, cp * sr, cp * cr]]
    t[:3, 3] = [float(v) for v in xyz_m]
    return t


def tube_diameters_m(tubes: TubeSet) -> list[float]:
    """Drawn diameter (m) of each tube: its ``outer_diameter_m`` or the display default (see the module docstring)."""
    return [t.outer_diameter_m or (1.0e-3 + 0.5e-3 * i) for i, t in enumerate(tubes.tubes)]


def tube_polylines_m(tubes: TubeSet, rotation_rad, extension_m, points_per_section: int = 10,
                     backbone_m: np.ndarray | None = None) -> list[np.ndarray]:
    """For each tube (innermost first) its backbone points (m, (k, 3)) from the base plate to its tip.

    Tube i (0-based) runs through the sections n..i+1 of the backbone (the outermost tube ends first).
    ``backbone_m``: :func:`ctr_sim.core.kinematics.backbone_points` of these joints at ``points_per_section``,
    where the caller has it already.
    """
    points = backbone_m if backbone_m is not None else kinematics.backbone_points(
        tubes, np.asarray(rotation_rad, float), np.asarray(extension_m, float), points_per_section=points_per_section)
    n = tubes.n_tubes
    return [points[: (n - i) * points_per_section + 1] for i in range(n)]


# ----------------------------------------------------------------------------- messages
def transform_msg(stamp, parent: str, child: str, matrix: np.ndarray):
    """geometry_msgs/TransformStamped of ``matrix`` (child frame expressed in parent)."""
    from geometry_msgs.msg import TransformStamped

    msg = TransformStamped()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = parent
    msg.child_frame_id = child
    set_transform(msg, matrix)
    return msg


def set_transform(msg, matrix: np.ndarray, quaternion=None) -> None:
    """Write ``matrix`` (and its :func:`quaternion_xyzw`, unless given) into a TransformStamped in place."""
    t = msg.transform.translation
    t.x, t.y, t.z = np.asarray(matrix, dtype=float)[:3, 3].tolist()
    r = msg.transform.rotation
    r.x, r.y, r.z, r.w = quaternion if quaternion is not None else quaternion_xyzw(matrix)


def _colour(rgba):
    from std_msgs.msg import ColorRGBA

    return ColorRGBA(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))


def _point(xyz):
    from geometry_msgs.msg import Point

    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def tube_markers(stamp, tubes: TubeSet, rotation_rad, extension_m, frame_id: str = BASE_FRAME, lines=None):
    """visualization_msgs/MarkerArray: a LINE_STRIP per tube (own colour and diameter) and a tip sphere.

    ``lines``: :func:`tube_polylines_m` of these joints, where the caller has them already.
    """
    from visualization_msgs.msg import Marker, MarkerArray

    array = MarkerArray()
    lines = lines if lines is not None else tube_polylines_m(tubes, rotation_rad, extension_m)
    for i, (line, diameter) in enumerate(zip(lines, tube_diameters_m(tubes))):
        m = Marker()
        m.header.frame_id = frame_id
        if stamp is not None:
            m.header.stamp = stamp
        m.ns, m.id, m.type, m.action = "tubes", i + 1, Marker.LINE_STRIP, Marker.ADD
        m.pose.orientation.w = 1.0
        m.scale.x = diameter
        m.color = _colour(TUBE_COLOURS_RGBA[i % len(TUBE_COLOURS_RGBA)])
        m.points = [_point(p) for p in line]
        m.text = tubes.tubes[i].name or f"tube_{i + 1}"
        array.markers.append(m)
    tip = Marker()
    tip.header.frame_id = frame_id
    if stamp is not None:
        tip.header.stamp = stamp
    tip.ns, tip.id, tip.type, tip.action = "tip", 0, Marker.SPHERE, Marker.ADD
    tip.pose.position = _point(lines[0][-1])
    tip.pose.orientation.w = 1.0
    tip.scale.x = tip.scale.y = tip.scale.z = 1.5 * tube_diameters_m(tubes)[0]
    tip.color = _colour((0.1, 0.1, 0.1, 1.0))
    array.markers.append(tip)
    return array


def set_tube_marker_points(array, stamp, lines) -> None:
    """Update a :func:`tube_markers` array in place to new ``lines`` (same point counts) and ``stamp``.

    Setting the floats of the existing Points costs a fraction of building the array anew.
    """
    *tube_markers_, tip = array.markers
    for marker, line in zip(tube_markers_, lines):
        marker.header.stamp = stamp
        for point, (x, y, z) in zip(marker.points, np.asarray(line, dtype=float).tolist()):
            point.x, point.y, point.z = x, y, z
    tip.header.stamp = stamp
    p = tip.pose.position
    p.x, p.y, p.z = (float(v) for v in lines[0][-1])


def goal_markers(stamp, goal_m=None, path_m=None, frame_id: str = BASE_FRAME, goal_diameter_m: float = 0.003):
    """MarkerArray of the current goal (sphere, ns ``goal``) and path (LINE_STRIP, ns ``path``); absent ones are deleted."""
    from visualization_msgs.msg import Marker, MarkerArray

    array = MarkerArray()
    for ns, points in (("goal", None if goal_m is None else np.asarray(goal_m, float).reshape(1, 3)),
                       ("path", None if path_m is None else np.asarray(path_m, float).reshape(-1, 3))):
        m = Marker()
        m.header.frame_id = frame_id
        if stamp is not None:
            m.header.stamp = stamp
        m.ns, m.id = ns, 0
        m.pose.orientation.w = 1.0
        if points is None:
            m.action = Marker.DELETE
        elif ns == "goal":
            m.type, m.action = Marker.SPHERE, Marker.ADD
            m.pose.position = _point(points[0])
            m.scale.x = m.scale.y = m.scale.z = goal_diameter_m
            m.color = _colour(GOAL_RGBA)
        else:
            m.type, m.action = Marker.LINE_STRIP, Marker.ADD
            m.scale.x = 0.0005
            m.color = _colour(PATH_RGBA)
            m.points = [_point(p) for p in points]
        array.markers.append(m)
    return array


# ----------------------------------------------------------------------------- the node side
VIS_PARAMETERS = {
    # name: (default, description); all read-only
    "frame_prefix": ("", "prefix of this robot's frame names (robot_state_publisher's convention, e.g. 'robot1/': "
                         "robot1/ctr_base, robot1/ctr_tip); empty = ctr_base, ctr_tip (read-only)"),
    "world_frame": ("world", "parent frame of the static transform to ctr_base; empty = publish none (read-only)"),
    "base_xyz_m": ([0.0, 0.0, 0.0], "position of ctr_base in world_frame (m) (read-only)"),
    "base_rpy_rad": ([0.0, 0.0, 0.0], "roll, pitch, yaw of ctr_base in world_frame (rad) (read-only)"),
}


def vis_parameter_problem(name: str, value) -> str | None:
    """Why ``value`` is not acceptable for a :data:`VIS_PARAMETERS` entry, or None."""
    if name == "frame_prefix":
        return frame_prefix_problem(value)
    if name in ("base_xyz_m", "base_rpy_rad"):
        if len(value) != 3 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in value):
            return f"{name}: must be three finite numbers, got {list(value)!r}"
    return None


class SimVisualization:
    """TF and tube markers of one node's robot (see the module docstring); call :meth:`state` and :meth:`markers`."""

    # Markers at most this often (s): building them costs milliseconds of the sim's single thread,
    # which a closed loop at 100 Hz cannot spare (a display needs no more than a few Hz).
    MARKER_PERIOD_S = 0.5

    def __init__(self, node, tubes: TubeSet):
        from rcl_interfaces.msg import ParameterDescriptor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from visualization_msgs.msg import MarkerArray

        self.node, self.tubes = node, tubes
        for name, (default, text) in VIS_PARAMETERS.items():
            node.declare_parameter(name, default, ParameterDescriptor(description=text, read_only=True))
        problems = [p for p in (vis_parameter_problem(n, node.get_parameter(n).value) for n in VIS_PARAMETERS) if p]
        if problems:
            raise ValueError("; ".join(problems))
        prefix = node.get_parameter("frame_prefix").value
        self.base_frame, self.tip_frame = prefixed(prefix, BASE_FRAME), prefixed(prefix, TIP_FRAME)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._marker_pub = node.create_publisher(MarkerArray, "robot_markers", latched)
        try:
            from tf2_msgs.msg import TFMessage
        except ImportError:
            self._tf_pub = None
            node.get_logger().warning("tf2_msgs is not installed: no /tf or /tf_static (run scripts/setup.sh, which builds vendor/tf2_msgs)")
            return
        self._TFMessage = TFMessage
        self._tf_pub = node.create_publisher(TFMessage, "/tf", QoSProfile(depth=100))
        world = node.get_parameter("world_frame").value
        if world:
            self._static_pub = node.create_publisher(TFMessage, "/tf_static", latched)
            base = rpy_matrix(node.get_parameter("base_xyz_m").value, node.get_parameter("base_rpy_rad").value)
            self._static_pub.publish(TFMessage(transforms=[transform_msg(node.get_clock().now().to_msg(), world, self.base_frame, base)]))

    def set_tip(self, tip_matrix: np.ndarray, quaternion=None) -> None:
        """Update the ``ctr_base -> ctr_tip`` message to a new state (once per state, not per publication).

        ``quaternion``: the matrix's :func:`quaternion_xyzw` when the caller has it already.
        """
        if self._tf_pub is None:
            return
        if getattr(self, "_tip_tf", None) is None:
            self._tip_tf = self._TFMessage(transforms=[transform_msg(None, self.base_frame, self.tip_frame, tip_matrix)])
        else:
            set_transform(self._tip_tf.transforms[0], tip_matrix, quaternion)

    def state(self, stamp) -> None:
        """Publish the tip transform of the latest :meth:`set_tip`, stamped ``stamp``, while ``/tf`` has a subscriber.

        /tf is not latched, so a transform sent with no reader is lost anyway; skipping it saves the
        node one publication per state in a loop without a TF listener.
        """
        if (self._tf_pub is not None and getattr(self, "_tip_tf", None) is not None
                and self._tf_pub.get_subscription_count() > 0):
            self._tip_tf.transforms[0].header.stamp = stamp
            self._tf_pub.publish(self._tip_tf)

    def markers_wanted(self) -> bool:
        """Whether ``robot_markers`` has a subscriber (nothing is built or sent while it has none)."""
        return self._marker_pub.get_subscription_count() > 0

    def markers(self, stamp, rotation_rad, extension_m, backbone_m: np.ndarray | None = None, points_per_section: int = 10) -> None:
        """Publish the tube markers of the given joints, only when they changed (the topic is latched).

        Building the message costs milliseconds (a Python Point per backbone point), so an idle
        robot does not republish it at backbone_rate_hz, nothing is built while the topic has no
        subscriber, and after the first array the same one is updated in place. ``backbone_m``:
        the joints' :func:`ctr_sim.core.kinematics.backbone_points` at ``points_per_section``, where the caller has it.
        """
        joints = (tuple(np.asarray(rotation_rad, float)), tuple(np.asarray(extension_m, float)))
        now_s = self.node.get_clock().now().nanoseconds * 1e-9
        if joints == getattr(self, "_marker_joints", None) or now_s - getattr(self, "_marker_s", -1e9) < self.MARKER_PERIOD_S:
            return
        if not self.markers_wanted():
            return  # the joints are not recorded as shown: the first subscriber gets them at the next call
        self._marker_joints, self._marker_s = joints, now_s
        lines = tube_polylines_m(self.tubes, rotation_rad, extension_m, points_per_section, backbone_m)
        array = getattr(self, "_marker_array", None)
        if array is None:
            array = self._marker_array = tube_markers(stamp, self.tubes, rotation_rad, extension_m, self.base_frame, lines)
        else:
            set_tube_marker_points(array, stamp, lines)
        self._marker_pub.publish(array)
