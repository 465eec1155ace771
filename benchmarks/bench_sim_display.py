"""sim_node's display timer (backbone Path + tube markers, at backbone_rate_hz): its cost per tick on the node's one thread.

The tick runs on the same executor thread as the joint_delta callback, so whatever it costs is a
stall of the control loop: at 1 kHz a 2-4 ms tick drops 1-3 command slots, ten times a second.
Measured in-process (the callbacks called directly, the messages sent on DDS as usual), three cases:

* nobody subscribes (a loop without a display);
* a subscriber to ``backbone`` and ``robot_markers`` in this process (as RViz would be), joints
  changing every tick, the marker throttle cleared so that every tick also builds the markers;
* the kinematics alone: :func:`ctr_sim.core.kinematics.backbone_points` for one robot.

The baseline is the same script run on an earlier commit's nodes (``PYTHONPATH`` of an export), in the
same minutes: ``git archive 644c636 ros2_ws/src | tar -x -C /tmp/ab_head``, then
``PYTHONPATH=/tmp/ab_head/ros2_ws/src/ctr_sim:/tmp/ab_head/ros2_ws/src/ctr_policy:$PYTHONPATH python benchmarks/bench_sim_display.py``.

    source scripts/env.sh && python benchmarks/bench_sim_display.py [--tubes paper3] [--ticks 300] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np


def ticks_us(sim, ticks: int) -> dict:
    """Median / p90 / max wall time (us) of ``sim._publish_backbone`` over ``ticks`` calls, the joints moved before each."""
    def move():
        sim._set_state(sim.rotation_rad + 1e-3, sim.extension_m)
        sim._vis._marker_s = -1e9  # every tick builds the markers too (their 0.5 s throttle cleared)

    return ticks_us_of(sim._publish_backbone, ticks, before=move)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper3")
    parser.add_argument("--ticks", type=int, default=300)
    parser.add_argument("--json", default="")
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 100 + 1))

    import rclpy
    from nav_msgs.msg import Path
    from rclpy.parameter import Parameter
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from visualization_msgs.msg import MarkerArray

    import ctr_sim
    from ctr_sim.core import kinematics
    from ctr_sim.driver.sim_node import BACKBONE_POINTS_PER_SECTION, SimNode

    rclpy.init()
    sim = SimNode(parameter_overrides=[Parameter("tubes", value=args.tubes), Parameter("rate_hz", value=1.0),
                                       Parameter("backbone_rate_hz", value=0.0)])
    figures = {"nodes_from": os.path.dirname(ctr_sim.__file__), "tubes": args.tubes}
    figures["backbone_points_us"] = ticks_us_of(lambda: kinematics.backbone_points(
        sim.tubes, sim.rotation_rad, sim.extension_m, points_per_section=BACKBONE_POINTS_PER_SECTION), args.ticks)
    figures["tick_no_subscriber_us"] = ticks_us(sim, args.ticks)
    viewer = rclpy.create_node("display_viewer")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    received = {"backbone": 0, "robot_markers": 0}
    viewer.create_subscription(Path, "backbone", lambda _m: received.__setitem__("backbone", received["backbone"] + 1), latched, raw=True)
    viewer.create_subscription(MarkerArray, "robot_markers", lambda _m: received.__setitem__("robot_markers", received["robot_markers"] + 1),
                               latched, raw=True)
    publishers = [sim._backbone_pub, sim._vis._marker_pub]
    deadline = time.monotonic() + 10.0
    while any(p.get_subscription_count() == 0 for p in publishers) and time.monotonic() < deadline:
        rclpy.spin_once(viewer, timeout_sec=0.05)  # discovery: an event-driven wait on the viewer's executor
    if any(p.get_subscription_count() == 0 for p in publishers):
        print("bench_sim_display: the viewer was not matched within 10 s", file=sys.stderr)
        return 1
    figures["tick_with_display_us"] = ticks_us(sim, args.ticks)
    for _ in range(3):  # take what arrived (the figure checks that the viewer really received the display)
        rclpy.spin_once(viewer, timeout_sec=0.1)
    figures["display_messages_seen"] = dict(received)
    figures["loadavg"] = os.getloadavg()
    print(f"sim_node display tick ({args.tubes}, nodes from {figures['nodes_from']}), {args.ticks} ticks, load average {figures['loadavg'][0]:.2f}:")
    for key, label in (("backbone_points_us", "backbone_points (kinematics only)"), ("tick_no_subscriber_us", "tick, nobody subscribed"),
                       ("tick_with_display_us", "tick, backbone + markers subscribed")):
        f = figures[key]
        print(f"  {label:38s} median {f['median']:8.1f} us  p90 {f['p90']:8.1f}  max {f['max']:8.1f}")
    if args.json:
        with open(args.json, "w") as out:
            json.dump(figures, out, indent=2)
    viewer.destroy_node()
    sim.destroy_node()
    rclpy.shutdown()
    return 0


def ticks_us_of(fn, ticks: int, before=None) -> dict:
    """Median / p90 / max wall time (us) of ``fn()`` over ``ticks`` calls; ``before()``, untimed, ahead of each."""
    times = []
    for _ in range(ticks):
        if before is not None:
            before()
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    us = np.asarray(times) * 1e6
    return {"median": float(np.median(us)), "p90": float(np.percentile(us, 90)), "max": float(us.max())}


if __name__ == "__main__":
    sys.exit(main())
