"""Memory of policy_node under refused oversized ``follow_path`` goals (issue #34, class 5).

A goal of 130 000 poses (about 10 MB on the wire) is refused (the limit is
``policy_validation.MAX_PATH_POSES``), yet each one used to add about 80 MB to policy_node: rclpy
deserialises the goal into Python objects before any check can run, and the server goal handle kept
that request for the whole result lifetime. This script starts a policy_node process, sends
``--goals`` such goals one after another (each answered before the next), and prints one JSON line
with policy_node's resident memory (VmRSS, /proc) before, after each goal and ``--settle-s`` later.

    python benchmarks/oversized_goal_memory.py --goals 6 --poses 130000 --settle-s 10

``--at-once`` sends every goal before the first is answered (a burst: they wait in DDS's request
queue, ``action_queue_depth``, which ``--depth N`` sets) and reports the peak RSS while they are
refused as well; ``--bursts K`` sends K such bursts one after another (is what stays held a
high-water mark or a leak?).
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def rss_mb(pid: int) -> float:
    """VmRSS of ``pid`` in MiB (from /proc/<pid>/status)."""
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    raise RuntimeError(f"no VmRSS for {pid}")


def measure(goals: int, poses: int, settle_s: float, domain_id: int, at_once: bool = False, depth: int | None = None,
            bursts: int = 1) -> dict:
    import subprocess

    import rclpy
    from ctr_interfaces.action import FollowPath
    from geometry_msgs.msg import PoseStamped
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from ctr_sim.testing import python_env, ros_env, stop_processes

    env = ros_env(domain_id)
    env["PYTHONPATH"] = python_env()["PYTHONPATH"]
    ros_args = [] if depth is None else ["--ros-args", "-p", f"action_queue_depth:={int(depth)}"]
    policy = subprocess.Popen([sys.executable, "-c", "from ctr_policy.nodes.policy_node import main; main()", *ros_args], env=env,
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node("memory_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_until(predicate, timeout_s):
        deadline = time.monotonic() + timeout_s
        while not predicate() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        return predicate()

    try:
        client = ActionClient(node, FollowPath, "follow_path")
        if not spin_until(client.server_is_ready, 90.0):
            raise RuntimeError("policy_node's follow_path never came up")
        goal = FollowPath.Goal()
        goal.path.header.frame_id = "ctr_base"
        pose = PoseStamped()
        pose.header.frame_id = "ctr_base"
        pose.pose.position.z = 0.1
        goal.path.poses = [pose] * poses  # serialised as `poses` poses; one Python object here
        time.sleep(1.0)
        before = rss_mb(policy.pid)
        after, messages = [], []
        if at_once:
            peak, held, messages = [before], [], []

            def sampled(predicate):
                peak.append(rss_mb(policy.pid))
                return predicate()

            for _ in range(bursts):
                results = []  # each result asked for as its goal is answered (as GraphClient does): results expire after 60 s
                sent = [client.send_goal_async(goal) for _ in range(goals)]
                for future in sent:
                    future.add_done_callback(lambda f: results.append(f.result().get_result_async()))
                if not spin_until(lambda: sampled(lambda: len(results) == goals and all(f.done() for f in results)), 300.0):
                    raise RuntimeError(f"{sum(f.done() for f in sent)} of {goals} goals answered, {sum(f.done() for f in results)} results")
                messages += [f.result().result.message for f in results]
                time.sleep(settle_s)
                held.append(round(rss_mb(policy.pid) - before, 1))
            return {"goals": goals, "bursts": bursts, "poses": poses, "at_once": True, "action_queue_depth": depth,
                    "rss_before_mb": round(before, 1), "rss_peak_mb": round(max(peak), 1), "settle_s": settle_s,
                    "peak_growth_mb": round(max(peak) - before, 1), "held_after_each_burst_mb": held,
                    "refused": sum("poses" in m for m in messages), "messages": sorted({m[:60] for m in messages})}
        for _ in range(goals):
            sent = client.send_goal_async(goal)
            if not spin_until(sent.done, 120.0):
                raise RuntimeError("goal not answered")
            result = sent.result().get_result_async()
            if not spin_until(result.done, 120.0):
                raise RuntimeError("no result")
            messages.append(result.result().result.message)
            after.append(round(rss_mb(policy.pid), 1))
        time.sleep(settle_s)
        settled = rss_mb(policy.pid)
        return {"goals": goals, "poses": poses, "rss_before_mb": round(before, 1), "rss_after_each_mb": after,
                "rss_settled_mb": round(settled, 1), "settle_s": settle_s, "growth_mb": round(after[-1] - before, 1),
                "held_after_settle_mb": round(settled - before, 1), "result_message": messages[-1][:120], "messages": sorted({m[:60] for m in messages})}
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        stop_processes(policy)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--goals", type=int, default=6)
    parser.add_argument("--poses", type=int, default=130_000)
    parser.add_argument("--settle-s", type=float, default=10.0)
    parser.add_argument("--at-once", action="store_true", help="send every goal before the first is answered")
    parser.add_argument("--depth", type=int, default=None, help="policy_node's action_queue_depth (default: its own)")
    parser.add_argument("--bursts", type=int, default=1, help="with --at-once: this many bursts, one after another")
    args = parser.parse_args(argv)
    from ctr_sim.testing import allocate_domain_id

    with allocate_domain_id() as domain:
        print(json.dumps(measure(args.goals, args.poses, args.settle_s, domain.value, args.at_once, args.depth, args.bursts)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
