"""Every ctr_interfaces type serialises and deserialises losslessly (CDR, as on the wire and in bags)."""

from __future__ import annotations

import math

import pytest
from geometry_msgs.msg import Point, PointStamped, Pose, PoseStamped, Quaternion
from nav_msgs.msg import Path
from rclpy.serialization import deserialize_message, serialize_message

from ctr_interfaces.action import FollowPath, ReachGoal
from ctr_interfaces.msg import JointDelta, RobotState, TrainingStep
from ctr_interfaces.srv import ResetRobot, SampleGoal, SetJoints


def stamped_point(x, y, z):
    p = PointStamped()
    p.header.stamp.sec, p.header.stamp.nanosec, p.header.frame_id = 12, 345, "ctr_base"
    p.point = Point(x=x, y=y, z=z)
    return p


def path():
    msg = Path()
    msg.header.frame_id = "ctr_base"
    for i in range(3):
        pose = PoseStamped()
        pose.header.frame_id = "ctr_base"
        pose.pose.position = Point(x=0.01 * i, y=-0.002, z=0.08)
        pose.pose.orientation.w = 1.0
        msg.poses.append(pose)
    return msg


def samples():
    delta = JointDelta(rotation_delta_rad=[0.01, -0.02, math.pi], extension_delta_m=[1e-4, 0.0, -1e-3])
    delta.header.stamp.sec = 7
    yield delta
    state = RobotState(rotation_rad=[0.1, -math.pi, 3.0], extension_m=[-0.05, -0.03, -0.01],
                       tip=Pose(position=Point(x=0.01, y=-0.02, z=0.11), orientation=Quaternion(x=0.1, y=0.2, z=0.3, w=0.927)))
    state.header.stamp.sec, state.header.stamp.nanosec, state.header.frame_id = 8, 999, "ctr_base"
    yield state
    yield TrainingStep(episode=3, step=49, reward=-1.0, error_m=0.0042, tolerance_m=0.001, is_success=False)
    yield ResetRobot.Request(randomize=True)
    yield ResetRobot.Response(success=True, message="ok", rotation_rad=[0.1, 0.2], extension_m=[-0.1, -0.05],
                              tip=Point(x=0.01, y=0.02, z=0.03))
    yield SetJoints.Request(rotation_rad=[0.1, 0.2, 0.3], extension_m=[-0.05, -0.03, -0.01])
    yield SetJoints.Response(success=False, message="rotation_rad[1]: must be finite", rotation_rad=[0.0] * 3,
                             extension_m=[-0.075, -0.05, -0.035], tip=Point(x=0.0, y=0.0, z=0.1))
    yield SampleGoal.Request()
    yield SampleGoal.Response(success=True, message="sampled", goal=stamped_point(0.01, 0.02, 0.09),
                              rotation_rad=[1.0, 2.0, 3.0], extension_m=[-0.05, -0.03, -0.01])
    yield ReachGoal.Goal(goal=stamped_point(0.01, 0.0, 0.1), tolerance_m=0.001, timeout_s=5.0)
    yield ReachGoal.Result(success=True, final_error_m=0.0004, steps=37, message="reached")
    yield ReachGoal.Feedback(error_m=0.003, tip=Point(x=0.0, y=0.01, z=0.09), steps=12)
    yield FollowPath.Goal(path=path(), tolerance_m=0.001, timeout_s=30.0)
    yield FollowPath.Result(success=True, mean_error_m=0.0005, std_error_m=0.0002, max_error_m=0.0009,
                            followed_tips=[Point(x=0.0, y=0.0, z=0.1), Point(x=0.01, y=0.0, z=0.1)], message="done")
    yield FollowPath.Feedback(waypoint_index=2, error_m=0.0007)


@pytest.mark.parametrize("msg", list(samples()), ids=lambda m: type(m).__qualname__)
def test_round_trip(msg):
    data = serialize_message(msg)
    assert isinstance(data, bytes) and len(data) > 0
    assert deserialize_message(data, type(msg)) == msg


def test_every_interface_is_covered():
    import ctr_interfaces.action as actions
    import ctr_interfaces.msg as msgs
    import ctr_interfaces.srv as srvs

    covered = {type(m).__qualname__.split("_")[0] for m in samples()}
    declared = {n for module in (msgs, srvs, actions) for n in dir(module) if n[0].isupper() and "_" not in n}
    assert declared == covered, f"add round-trip samples for {sorted(declared - covered)}"


def test_units_are_documented_on_every_field():
    from pathlib import Path as FsPath

    from ament_index_python.packages import get_package_share_directory

    share = FsPath(get_package_share_directory("ctr_interfaces"))
    files = sorted(share.glob("msg/*.msg")) + sorted(share.glob("srv/*.srv")) + sorted(share.glob("action/*.action"))
    assert len(files) == 8
    for f in files:
        lines = f.read_text().splitlines()
        for i, line in enumerate(lines):
            if line.strip() and not line.startswith("#") and line.strip() != "---":
                assert i > 0 and lines[i - 1].startswith("#"), f"{f.name}: field {line!r} has no comment"
