"""The garbage collector's full pass in a node process, without and with ``gc.freeze`` (ctr_sim.ros_common.executors.spin_node).

    python benchmarks/gc_pause.py [--repeats 5]

Imports what sim_node and policy_node import and builds both nodes (as their processes do before
spinning), then times ``gc.collect()`` (a full, generation-2 pass: what the collector runs from
time to time on its own) before and after ``gc.freeze()``. Prints the tracked object count, the
milliseconds of each pass, the ratio, and the load average.
"""

from __future__ import annotations

import argparse
import gc
import os
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    import rclpy

    from ctr_policy.nodes.policy_node import PolicyNode
    from ctr_sim.driver.sim_node import SimNode

    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(os.environ.get("ROS_DOMAIN_ID") or os.getpid() % 100 + 1))
    nodes = []
    try:
        nodes.append(SimNode(context=context))
        nodes.append(PolicyNode(context=context))
        def passes_ms() -> list[float]:
            out = []
            for _ in range(args.repeats):
                t = time.perf_counter()
                gc.collect()
                out.append((time.perf_counter() - t) * 1e3)
            return out

        tracked = len(gc.get_objects())
        before = passes_ms()
        gc.freeze()
        after = passes_ms()
        print(f"tracked objects {tracked}, frozen {gc.get_freeze_count()}; load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
        print(f"full gc pass without freeze: median {sorted(before)[len(before) // 2]:.2f} ms (min {min(before):.2f}, max {max(before):.2f})")
        print(f"full gc pass after freeze:   median {sorted(after)[len(after) // 2]:.3f} ms (min {min(after):.3f}, max {max(after):.3f})")
        print(f"ratio after / before: {sorted(after)[len(after) // 2] / sorted(before)[len(before) // 2]:.4f}")
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown(context=context)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
