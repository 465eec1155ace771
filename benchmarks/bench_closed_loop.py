"""Closed loop between sim_node and policy_node as separate processes: latency and sustained rate.

    python benchmarks/bench_closed_loop.py [--policy PATH --tubes paper3] [--goals 30] [--seconds 5]
                                           [--write docs/benchmarks.md]

1. Goal-to-first-command latency: the node is idled (a goal at the current tip ends the active
   goal without a command), then a reachable goal from sim_node's ``sample_goal`` is published on
   ``goal``; the latency is the time from that publication to the receipt of the first
   ``joint_delta`` by this (third) process. It covers DDS both ways, the goal checks (frame,
   finite, workspace) and one policy inference. Median and p95 over ``--goals`` goals.
2. Sustained closed-loop command rate: a reach_goal action with a tolerance no step meets
   (1 um), so that policy_node commands for ``--seconds``; the rate is the number of
   ``joint_delta`` messages received per second in the middle of that window, with the
   inter-command gaps. Each command is computed from the state that reflects the previous one,
   so this is the rate of the whole loop (policy -> DDS -> sim step -> DDS -> policy). Measured
   at the default ``control_rate_hz`` (100) and with the cap raised to 1000 Hz (the loop's own
   ceiling).

Needs ``source scripts/env.sh`` and a built workspace (``make setup``).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

from ctr_policy.nodes.graph_client import GraphClient
from ctr_policy.deploy.policy_paths import default_policy_for
from ctr_policy.testing.processes import NodeProcess

SECTION = "## Closed loop"


def percentile_ms(values_s, q) -> float:
    return float(np.percentile(np.asarray(values_s) * 1e3, q))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper3")
    parser.add_argument("--policy", default="", help="policy file (default: the shipped policy for --tubes)")
    parser.add_argument("--goals", type=int, default=30)
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--seed", type=int, default=424242, help="sim_node seed of the sampled goals")
    parser.add_argument("--write", default="", help="append/replace the 'Closed loop' section of this markdown file")
    parser.add_argument("--log-dir", default="/tmp/bench_closed_loop")
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain_id = int(os.environ.get("ROS_DOMAIN_ID") or (os.getpid() % 100 + 1))
    policy = args.policy or str(default_policy_for(args.tubes))
    if not Path(policy).exists():
        print(f"bench_closed_loop: policy {policy} not found", file=sys.stderr)
        return 2

    from ctr_interfaces.msg import JointDelta
    from geometry_msgs.msg import PointStamped, PoseStamped
    from rclpy.qos import QoSProfile

    sim = NodeProcess("ctr_sim", "sim_node", {"tubes": args.tubes, "seed": args.seed}, domain_id, Path(args.log_dir) / "sim_node.log", "warn")
    pol = NodeProcess("ctr_policy", "policy_node", {"tubes": args.tubes, "policy_path": policy}, domain_id,
                      Path(args.log_dir) / "policy_node.log", "warn")
    client = GraphClient("bench_closed_loop", domain_id=domain_id)
    received: list[tuple[float, object]] = []
    tip = [None]
    try:
        node = client.node
        node.create_subscription(JointDelta, "joint_delta", lambda m: received.append((time.perf_counter(), m)), QoSProfile(depth=1000))
        node.create_subscription(PoseStamped, "tip_pose", lambda m: tip.__setitem__(0, m.pose.position), 10)
        goal_pub = node.create_publisher(PointStamped, "goal", QoSProfile(depth=10))
        if not client.wait_for_server("reach_goal", 60.0) or not client.spin_until(
                lambda: tip[0] is not None and goal_pub.get_subscription_count() > 0, 30.0):
            print("bench_closed_loop: nodes did not come up; see", args.log_dir, file=sys.stderr)
            return 1

        def publish_goal(xyz) -> float:
            msg = PointStamped()
            msg.header.frame_id = "ctr_base"
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
            t = time.perf_counter()
            goal_pub.publish(msg)
            return t

        latencies = []
        for _ in range(args.goals):
            client.spin_for(0.05)
            publish_goal((tip[0].x, tip[0].y, tip[0].z))  # idle: reached at once, no command
            client.spin_for(0.1)
            quiet_since = time.perf_counter()
            client.spin_until(lambda: not received or received[-1][0] < quiet_since - 0.05, 1.0)
            goal = client.sample_goal().goal.point
            count = len(received)
            sent = publish_goal((goal.x, goal.y, goal.z))
            if client.spin_until(lambda: len(received) > count, 2.0):
                latencies.append(received[count][0] - sent)
        publish_goal((tip[0].x, tip[0].y, tip[0].z))

        rates = {}
        for cap in (100.0, 1000.0):
            if cap != 100.0:
                client.set_parameters("policy_node", {"control_rate_hz": cap})
            goal = client.sample_goal().goal.point
            start = len(received)
            client.reach((goal.x, goal.y, goal.z), tolerance_m=1e-6, timeout_s=args.seconds, wait_s=args.seconds)
            times = np.array([t for t, _ in received[start:]])
            window = times[(times > times[0] + 0.5) & (times < times[-1] - 0.5)] if len(times) > 10 else times
            gaps = np.diff(window)
            rates[cap] = {
                "rate_hz": float((len(window) - 1) / (window[-1] - window[0])) if len(window) > 1 else 0.0,
                "gap_median_ms": percentile_ms(gaps, 50), "gap_p95_ms": percentile_ms(gaps, 95), "gap_max_ms": float(gaps.max() * 1e3),
                "commands": int(len(times)),
            }
    finally:
        client.close()
        pol.stop()
        sim.stop()

    lat = {"median_ms": percentile_ms(latencies, 50), "p95_ms": percentile_ms(latencies, 95), "max_ms": float(np.max(latencies) * 1e3),
           "goals": len(latencies)}
    print(f"goal-to-first-command latency over {lat['goals']} goals: median {lat['median_ms']:.2f} ms, "
          f"p95 {lat['p95_ms']:.2f} ms, max {lat['max_ms']:.2f} ms")
    for cap, r in rates.items():
        print(f"sustained closed-loop command rate (control_rate_hz {cap:g}): {r['rate_hz']:.1f} Hz "
              f"(gaps median {r['gap_median_ms']:.2f} ms, p95 {r['gap_p95_ms']:.2f} ms, max {r['gap_max_ms']:.2f} ms; {r['commands']} commands)")
    if args.write:
        write_section(Path(args.write), lat, rates, args, policy)
    return 0


TABLE_HEADER = "| run (date, load, policy) | latency median / p95 | rate, control_rate_hz 100 | rate, control_rate_hz 1000 |"


def write_section(path: Path, lat: dict, rates: dict, args, policy: str) -> None:
    """Add this run as a row of the 'Closed loop' section of ``path`` (created if missing; earlier
    rows are kept, the last 6); other sections stay as they are."""
    load = os.getloadavg()[0]
    r100, r1000 = rates.get(100.0), rates.get(1000.0)
    row = (f"| {time.strftime('%Y-%m-%d')}, load {load:.1f}, `{Path(policy).name}` | {lat['median_ms']:.2f} / {lat['p95_ms']:.2f} ms "
           f"({lat['goals']} goals) | {r100['rate_hz']:.1f} Hz (gap p95 {r100['gap_p95_ms']:.1f} ms) | "
           f"{r1000['rate_hz']:.1f} Hz (gap p95 {r1000['gap_p95_ms']:.1f} ms) |")
    text = path.read_text() if path.exists() else "# Benchmarks\n\n"
    start = text.find(SECTION)
    end = -1
    rows = []
    if start >= 0:
        end = text.find("\n## ", start + len(SECTION))
        old = text[start:end if end >= 0 else len(text)]
        if TABLE_HEADER in old:
            rows = [line for line in old.split(TABLE_HEADER, 1)[1].splitlines()[2:] if line.startswith("| ")]
    rows = (rows + [row])[-6:]
    lines = [
        SECTION, "",
        "sim_node and policy_node as separate processes (installed executables, tubes `" + args.tubes + "`), a third",
        f"process measuring, on {os.cpu_count()} CPU cores; the load average is `uptime`'s at the end of the run.",
        "", "```bash", f"source scripts/env.sh && python benchmarks/bench_closed_loop.py --tubes {args.tubes} --goals {args.goals} "
        f"--seconds {args.seconds:g} [--policy PATH] --write docs/benchmarks.md", "```", "",
        TABLE_HEADER, "| --- | --- | --- | --- |", *rows, "",
        "Latency: from the publication of a `goal` to the receipt of the first `joint_delta` by the measuring",
        "process (DDS both ways, the goal checks including the workspace lookup, one policy forward pass).",
        "Rate: `joint_delta` messages per second during a reach_goal that never meets its tolerance; each",
        "command is computed from the state that reflects the previous one. Target: at least 100 Hz (the MLP",
        "approach the paper cites ran at 50 Hz). At the default cap of 100 Hz the fixed command schedule",
        "holds the rate; 1000 Hz shows the loop's own ceiling on this machine. Timings depend on the network's",
        "shape (one forward pass per command), not on its weights.", "",
    ]
    section = "\n".join(lines)
    if start >= 0:
        text = text[:start] + section + (text[end + 1:] if end >= 0 else "")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    print(f"wrote a row of the '{SECTION[3:]}' section of {path}")


if __name__ == "__main__":
    sys.exit(main())
