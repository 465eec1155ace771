"""Drive the installed sim_node through a scripted joint-delta sequence and print the tips it reports.

Starts ``ros2_ws/install/ctr_sim/lib/ctr_sim/sim_node`` (what ``ros2 run ctr_sim sim_node`` runs) as
its own process, sends JointDelta commands on ``joint_delta`` over DDS, and prints the tip that
sim_node publishes on ``tip_pose`` after each segment, next to the tip the kinematics predicts
for the joints it reports on ``joint_states``. Exits non-zero when they disagree or sim_node
does not answer. Run through ``make demo`` or ``scripts/demo.sh``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np
import rclpy
from ctr_interfaces.msg import JointDelta
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState

from ctr_policy.testing.processes import NodeProcess
from ctr_sim.core import kinematics
from ctr_sim.ros_common.ros_conversions import joints_from_joint_state

STEP_ROT = math.radians(5.0)
STEP_EXT = 1e-3
# (label, steps, rotation delta per step (rad), extension delta per step (m)), tube 1 innermost.
SEQUENCE = [
    ("retract all tubes 20 x 1 mm", 20, [0.0, 0.0, 0.0], [-STEP_EXT, -STEP_EXT, -STEP_EXT]),
    ("extend tube 1 by 30 x 1 mm", 30, [0.0, 0.0, 0.0], [STEP_EXT, 0.0, 0.0]),
    ("rotate tube 1 by 18 x +5 deg", 18, [STEP_ROT, 0.0, 0.0], [0.0, 0.0, 0.0]),
    ("rotate tube 2 by 12 x -5 deg", 12, [0.0, -STEP_ROT, 0.0], [0.0, 0.0, 0.0]),
    ("extend tubes 2, 3 by 15 x 1 mm", 15, [0.0, 0.0, 0.0], [0.0, STEP_EXT, STEP_EXT]),
    ("rotate all tubes by 24 x +5 deg", 24, [STEP_ROT, STEP_ROT, STEP_ROT], [0.0, 0.0, 0.0]),
]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timeout-s", type=float, default=30.0, help="wait this long for sim_node (s)")
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain_id = int(os.environ.get("ROS_DOMAIN_ID") or (os.getpid() % 100 + 1))
    print(f"starting sim_node (ROS_DOMAIN_ID={domain_id}, tubes paper3)", flush=True)
    sim = NodeProcess("ctr_sim", "sim_node", {"tubes": "paper3"}, domain_id=domain_id)
    rclpy.init(domain_id=domain_id)
    node = Node("sim_demo")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    latest: dict[str, object] = {}
    node.create_subscription(JointState, "joint_states", lambda m: latest.__setitem__("js", m), 10)
    node.create_subscription(PoseStamped, "tip_pose", lambda m: latest.__setitem__("tip", m), 10)
    pub = node.create_publisher(JointDelta, "joint_delta", 10)
    tubes = kinematics.paper_tubes(3)

    def spin_until(predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and not predicate():
            executor.spin_once(timeout_sec=0.01)
        return predicate()

    worst = 0.0
    try:
        if not spin_until(lambda: "tip" in latest and pub.get_subscription_count() > 0, args.timeout_s):
            print("sim_demo: sim_node did not come up", file=sys.stderr)
            return 1
        print(f"{'segment':36s} {'tip x (mm)':>11s} {'tip y (mm)':>11s} {'tip z (mm)':>11s}  |model - reported| (mm)")
        for label, steps, rotation, extension in SEQUENCE:
            for _ in range(steps):
                latest.pop("js", None)
                latest.pop("tip", None)
                msg = JointDelta(rotation_delta_rad=rotation, extension_delta_m=extension)
                msg.header.stamp = node.get_clock().now().to_msg()
                pub.publish(msg)
                if not spin_until(lambda: "js" in latest and "tip" in latest, 5.0):
                    print("sim_demo: no state after a command", file=sys.stderr)
                    return 1
            spin_until(lambda: False, 0.05)  # let the last event-driven messages of this segment land
            rotation_rad, extension_m = joints_from_joint_state(latest["js"], 3)
            p = latest["tip"].pose.position
            reported = np.array([p.x, p.y, p.z])
            model = kinematics.tip_positions(tubes, rotation_rad, extension_m)
            error = float(np.linalg.norm(model - reported))
            worst = max(worst, error)
            print(f"{label:36s} {reported[0] * 1e3:11.3f} {reported[1] * 1e3:11.3f} {reported[2] * 1e3:11.3f}  {error * 1e3:.2e}")
        print(f"sim_demo: {sum(s[1] for s in SEQUENCE)} commands sent; largest model/report mismatch {worst * 1e3:.2e} mm")
        return 0 if worst < 1e-9 else 1
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        sim.stop()


if __name__ == "__main__":
    sys.exit(main())
