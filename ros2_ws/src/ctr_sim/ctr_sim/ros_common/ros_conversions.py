"""Conversions between the kinematics' NumPy arrays and ROS messages (thin; no node state).

Joint names: ``tube_<i>_rotation`` (rad) and ``tube_<i>_extension`` (m), i = 1 innermost, in
the order rotation_1..rotation_n, extension_1..extension_n.
"""

from __future__ import annotations

import functools
import re
from typing import Sequence

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Path
from sensor_msgs.msg import JointState

from ctr_sim.core.frames import BASE_FRAME  # noqa: F401 - re-exported for the nodes


def rotation_joint_names(n_tubes: int) -> list[str]:
    """``tube_<i>_rotation`` for i = 1..n (innermost first)."""
    return [f"tube_{i + 1}_rotation" for i in range(n_tubes)]


def extension_joint_names(n_tubes: int) -> list[str]:
    """``tube_<i>_extension`` for i = 1..n (innermost first)."""
    return [f"tube_{i + 1}_extension" for i in range(n_tubes)]


def joint_names(n_tubes: int) -> list[str]:
    """All 2n joint names in the order of :func:`joint_state_msg`."""
    return rotation_joint_names(n_tubes) + extension_joint_names(n_tubes)


def joint_state_msg(stamp, rotation_rad: Sequence[float], extension_m: Sequence[float], names=None) -> JointState:
    """A JointState with positions [rotation (rad)..., extension (m)...]; ``stamp`` a builtin Time or None."""
    msg = JointState()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = BASE_FRAME
    msg.name = names if names is not None else joint_names(len(rotation_rad))
    msg.position = [float(v) for v in rotation_rad] + [float(v) for v in extension_m]
    return msg


class JointSetMismatch(ValueError):
    """A JointState that names the joints of another tube count than the reader's: the robot and
    the reader (a policy for another tube set) do not match. Not a bad message that the next one may
    fix: a controller refuses to drive such a robot (policy_node names both sides)."""

    def __init__(self, message: str, state_tubes: int, expected_tubes: int):
        super().__init__(message)
        self.state_tubes, self.expected_tubes = state_tubes, expected_tubes


def tube_count_of_names(names) -> int:
    """The largest i of the ``tube_<i>_rotation`` / ``tube_<i>_extension`` joints in ``names`` (0: none)."""
    count = 0
    for name in names:
        match = _TUBE_JOINT.fullmatch(name)
        if match:
            count = max(count, int(match.group(1)))
    return count


_TUBE_JOINT = re.compile(r"tube_(\d{1,4})_(?:rotation|extension)")


def joints_from_joint_state(msg: JointState, n_tubes: int) -> tuple[np.ndarray, np.ndarray]:
    """(rotation_rad, extension_m) arrays of shape (n,) read by joint name from ``msg``.

    Raises :class:`JointSetMismatch` when ``msg`` names the joints of another tube count (its largest
    ``tube_<i>_*`` is not tube n: a 4-tube robot read as a 2-tube one would otherwise pass), ValueError
    when a joint is missing otherwise or the positions do not match the names. Other joints are ignored.
    """
    names = tuple(msg.name)
    position = msg.position
    if len(position) != len(names):
        raise ValueError(f"position: {len(position)} entries for {len(names)} names")
    arr = np.array([position[i] for i in _joint_order(names, n_tubes)], dtype=float)
    return arr[:n_tubes], arr[n_tubes:]


@functools.lru_cache(maxsize=64)  # a publisher sends the same name list every time; bounded for one that does not
def _joint_order(names: tuple[str, ...], n_tubes: int) -> tuple[int, ...]:
    """The index in ``names`` of each joint of :func:`joint_names`; JointSetMismatch naming both tube counts."""
    index = {name: i for i, name in enumerate(names)}
    missing = [name for name in joint_names(n_tubes) if name not in index]
    state_tubes = tube_count_of_names(names)
    if state_tubes and state_tubes != n_tubes:  # no tube joint at all: another device's joint_states (ignored)
        what = f"joint {missing[0]!r} missing" if missing else f"joint 'tube_{state_tubes}_*' beyond tube {n_tubes}"
        raise JointSetMismatch(
            f"name: {what}: joint_states names the joints of {state_tubes} tubes, expected {n_tubes}", state_tubes, n_tubes)
    if missing:  # the right tube count with a joint left out: a malformed message, not another robot
        raise ValueError(f"name: joint {missing[0]!r} missing from joint_states")
    return tuple(index[name] for name in joint_names(n_tubes))


def point_msg(xyz: Sequence[float]) -> Point:
    """A geometry_msgs/Point from a 3-vector in metres."""
    return Point(x=float(xyz[0]), y=float(xyz[1]), z=float(xyz[2]))


def pose_stamped_msg(stamp, tip_xyz: Sequence[float], frame_id: str = BASE_FRAME) -> PoseStamped:
    """The tip as a PoseStamped (identity orientation), position in metres."""
    msg = PoseStamped()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.pose.position = point_msg(tip_xyz)
    msg.pose.orientation.w = 1.0
    return msg


def path_msg(stamp, points_xyz: np.ndarray, frame_id: str = BASE_FRAME) -> Path:
    """A nav_msgs/Path through ``points_xyz`` (shape (m, 3), metres), identity orientations."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    for xyz in np.asarray(points_xyz, dtype=float):
        pose = PoseStamped()
        pose.header = msg.header
        pose.pose.position = point_msg(xyz)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def set_path_points(msg: Path, stamp, points_xyz: np.ndarray) -> Path:
    """Update a :func:`path_msg` in place to ``points_xyz`` (shape (m, 3), metres) and ``stamp``; returns it.

    Setting the floats of existing poses costs a fraction of building new ones (a PoseStamped,
    Pose, Point and Quaternion object per point), which matters to a node whose single thread
    also runs a 1 kHz loop. A path of another length is rebuilt.
    """
    points = np.asarray(points_xyz, dtype=float).tolist()
    if len(msg.poses) != len(points):
        fresh = path_msg(stamp, np.asarray(points_xyz, dtype=float), msg.header.frame_id)
        msg.poses = fresh.poses
        msg.header = fresh.header
        return msg
    msg.header.stamp = stamp  # path_msg's poses share the path's header
    for pose, (x, y, z) in zip(msg.poses, points):
        position = pose.pose.position
        position.x, position.y, position.z = x, y, z
    return msg


def stamp_to_s(stamp) -> float:
    """A builtin_interfaces/Time as seconds (float)."""
    return stamp.sec + stamp.nanosec * 1e-9
