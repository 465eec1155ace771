"""What one robot state costs to convert, on the two-topic path (JointState + PoseStamped) and on robot_state.

Every state a controller acts on is converted twice per hop: rclpy builds the C message from the
Python object and serialises it in the publisher (``serialize_message`` does both), and the
subscriber deserialises it and builds the Python object (``deserialize_message``: the same
``convert_to_py`` a subscription's take calls). policy_node's default ``state_topic`` takes two
messages per state (``joint_states`` and ``tip_pose``); ``state_topic:=robot_state`` takes one
``ctr_interfaces/RobotState``. This prints microseconds per state for each path (median of
repeats, the two paths alternating within each repeat) and their ratio. Neither DDS nor the
executor is in it: ``bench_control_loop.py`` measures the loop with both.

    source scripts/env.sh && python benchmarks/bench_state_messages.py [--tubes paper3] [--states 20000] [--repeats 5]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper3")
    parser.add_argument("--states", type=int, default=20000, help="states converted per path and repeat")
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", default="", help="also write the figures to this JSON file")
    args = parser.parse_args()

    import numpy as np
    from ctr_interfaces.msg import RobotState
    from rclpy.serialization import deserialize_message, serialize_message

    from ctr_sim.core import kinematics
    from ctr_sim.ros_common.ros_conversions import joint_names, joint_state_msg, pose_stamped_msg

    tubes = kinematics.resolve_tubes(args.tubes)
    rotation, extension = kinematics.sample_joints(tubes, np.random.default_rng(0), 1)
    rotation, extension = rotation[0], extension[0]
    tip = kinematics.tip_positions(tubes, rotation, extension)
    joints = joint_state_msg(None, rotation, extension, joint_names(tubes.n_tubes))
    pose = pose_stamped_msg(None, tip)
    state = RobotState(rotation_rad=rotation.tolist(), extension_m=extension.tolist())
    state.header.frame_id = pose.header.frame_id
    state.tip = pose.pose

    def two_topics():
        a, b = serialize_message(joints), serialize_message(pose)
        return deserialize_message(a, type(joints)), deserialize_message(b, type(pose))

    def one_message():
        return deserialize_message(serialize_message(state), RobotState)

    def us_per_state(path) -> float:
        t0 = time.perf_counter()
        for _ in range(args.states):
            path()
        return (time.perf_counter() - t0) / args.states * 1e6

    for path in (two_topics, one_message):  # warm-up
        us_per_state(path)
    two, one = [], []
    for _ in range(args.repeats):
        two.append(us_per_state(two_topics))
        one.append(us_per_state(one_message))
    t, o = statistics.median(two), statistics.median(one)
    print(f"one robot state ({args.tubes}), serialise + deserialise, {args.states} states x {args.repeats} (median), "
          f"load average {os.getloadavg()[0]:.2f}:")
    print(f"  joint_states + tip_pose: {t:.1f} us  ({len(serialize_message(joints)) + len(serialize_message(pose))} bytes)")
    print(f"  robot_state:             {o:.1f} us  ({len(serialize_message(state))} bytes)")
    print(f"  ratio robot_state / two topics: {o / t:.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"tubes": args.tubes, "two_topics_us": two, "robot_state_us": one, "ratio": o / t}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
