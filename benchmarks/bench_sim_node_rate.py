"""sim_node as its own process: sustained publication rate at rate_hz and closed-loop command rate.

    python benchmarks/bench_sim_node_rate.py [--rate-hz 1000] [--seconds 5] [--commands 1000]

1. Starts the installed sim_node with ``rate_hz`` and counts joint_states and tip_pose messages
   received by another process for ``--seconds``: the sustained rate and the inter-arrival gaps.
2. Closed loop: sends a JointDelta, waits for the joint_states that reflects it (sim_node
   publishes event-driven on every command), repeats: commands per second and round-trip
   latency. Needs ``source scripts/env.sh``.
"""

from __future__ import annotations

import argparse
import math
import os
import time

import numpy as np
import rclpy
from ctr_interfaces.msg import JointDelta
from ctr_policy.testing.processes import NodeProcess
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from sensor_msgs.msg import JointState


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--commands", type=int, default=1000)
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain_id = int(os.environ.get("ROS_DOMAIN_ID") or (os.getpid() % 100 + 1))
    sim = NodeProcess("ctr_sim", "sim_node", {"rate_hz": args.rate_hz, "command_timeout_s": 0.0}, domain_id=domain_id, log_level="warn")
    rclpy.init(domain_id=domain_id)
    node = Node("bench_sim_node_rate")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    arrivals: list[float] = []
    tips = [0]
    last_js: list[JointState] = []

    def on_js(msg):
        arrivals.append(time.perf_counter())
        last_js[:] = [msg]

    node.create_subscription(JointState, "joint_states", on_js, 100)
    node.create_subscription(PoseStamped, "tip_pose", lambda m: tips.__setitem__(0, tips[0] + 1), 100)
    pub = node.create_publisher(JointDelta, "joint_delta", 10)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and not (arrivals and pub.get_subscription_count()):
            executor.spin_once(timeout_sec=0.05)
        t_end = time.perf_counter() + 1.0
        while time.perf_counter() < t_end:  # burn-in
            executor.spin_once(timeout_sec=0.01)
        arrivals.clear()
        tips[0] = 0
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < args.seconds:
            executor.spin_once(timeout_sec=0.01)
        elapsed = time.perf_counter() - t0
        gaps_ms = np.diff(arrivals) * 1e3
        print(f"sim_node at rate_hz={args.rate_hz:g}, {args.seconds:g} s, received in another process:")
        print(f"  joint_states {len(arrivals) / elapsed:8.1f} Hz, tip_pose {tips[0] / elapsed:8.1f} Hz")
        print(f"  joint_states gaps: median {np.median(gaps_ms):.3f} ms, p99 {np.percentile(gaps_ms, 99):.3f} ms, "
              f"max {gaps_ms.max():.3f} ms")

        latencies = []
        expected = last_js[0].position[0]
        t0 = time.perf_counter()
        for i in range(args.commands):
            delta = 0.01 if (i // 10) % 2 == 0 else -0.01
            expected = math.remainder(expected + delta, 2.0 * math.pi)
            sent = time.perf_counter()
            pub.publish(JointDelta(rotation_delta_rad=[delta, 0.0, 0.0]))
            # Timer messages with the old state may arrive first; wait for the one with the new rotation.
            while abs(math.remainder(last_js[0].position[0] - expected, 2.0 * math.pi)) > 1e-9:
                executor.spin_once(timeout_sec=0.01)
                if time.perf_counter() - sent > 2.0:
                    raise RuntimeError("sim_node did not apply a command within 2 s")
            latencies.append(time.perf_counter() - sent)
        elapsed = time.perf_counter() - t0
        lat_ms = np.array(latencies) * 1e3
        print(f"closed loop (send delta, wait for its joint_states), {args.commands} commands:")
        print(f"  {args.commands / elapsed:8.1f} commands/s, round trip median {np.median(lat_ms):.3f} ms, "
              f"p99 {np.percentile(lat_ms, 99):.3f} ms")
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        sim.stop()


if __name__ == "__main__":
    main()
