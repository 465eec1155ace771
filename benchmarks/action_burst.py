"""Action goal bursts against policy_node: how many of N ``reach_goal`` goals sent at once are answered.

Issue #34 (class 4) asks that no service or action request be dropped without an answer or an error
the caller sees. policy_node accepts every goal and each new one preempts the one before, so a burst
of N goals should end with N goal answers (accepted) and N results (N - 1 preempted, the last one
reached or not). This script starts sim_node and policy_node (installed executables, paper2, the
default controller), sends the burst from one action client whose queues keep the last 10 000
(GraphClient's ``caller_qos``: every answer fits, so the server's side is measured) before it spins
once, then spins until every goal is answered and every accepted goal's result has come, or
``--wait-s`` has passed (for the goal answers, then again for the results), and prints one JSON line.

    python benchmarks/action_burst.py --goals 3000 --wait-s 120 [--depth N]

``--depth N`` starts policy_node with ``action_queue_depth:=N`` (0 keeps all, the default; 1000 is
the keep-last queue before 2026-12-25), for before/after figures from one checkout.
docs/faults.md, section 4; the test (a smaller burst) is tests/test_fault_injection.py.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from pathlib import Path


def burst(goals: int, wait_s: float, domain_id: int, depth: int | None = None, log_dir: Path | None = None) -> dict:
    """Start sim_node and policy_node on ``domain_id``, send ``goals`` reach_goal goals at once, count the answers."""
    import rclpy
    from ctr_interfaces.action import ReachGoal
    from ctr_interfaces.srv import SampleGoal
    from rclpy.action import ActionClient
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from ctr_policy.testing.processes import NodeProcess
    from ctr_sim.ros_common.service_qos import caller_qos

    folder = Path(log_dir or tempfile.mkdtemp(prefix="action_burst_"))
    policy_parameters = {"tubes": "paper2", **({} if depth is None else {"action_queue_depth": int(depth)})}
    sim = NodeProcess("ctr_sim", "sim_node", {"tubes": "paper2"}, domain_id, folder / "sim_node.log")
    policy = NodeProcess("ctr_policy", "policy_node", policy_parameters, domain_id, folder / "policy_node.log")
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node("action_burst_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)

    def spin_until(predicate, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            if not (sim.running() and policy.running()):
                raise RuntimeError(f"a node exited: sim_node {sim.poll()}, policy_node {policy.poll()} (logs in {folder})")
            executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    try:
        client = ActionClient(node, ReachGoal, "reach_goal", goal_service_qos_profile=caller_qos,
                              result_service_qos_profile=caller_qos, cancel_service_qos_profile=caller_qos)
        sampler = node.create_client(SampleGoal, "sample_goal", qos_profile=caller_qos)
        if not spin_until(lambda: client.server_is_ready() and sampler.service_is_ready(), 90.0):
            raise RuntimeError(f"policy_node's reach_goal or sim_node's sample_goal did not come up (logs in {folder})")
        drawn = sampler.call_async(SampleGoal.Request())
        spin_until(drawn.done, 30.0)
        goal = ReachGoal.Goal()
        goal.goal.header.frame_id = "ctr_base"
        goal.goal.point = drawn.result().goal.point
        goal.timeout_s = 5.0
        start = time.monotonic()
        answers = [client.send_goal_async(goal) for _ in range(goals)]  # all written before the server takes one
        send_s = time.monotonic() - start
        results = []  # each result asked for as its goal is accepted (as GraphClient does): results expire after 60 s
        for future in answers:
            future.add_done_callback(lambda f: f.result().accepted and results.append(f.result().get_result_async()))
        spin_until(lambda: all(f.done() for f in answers), wait_s)
        goals_answered_s = time.monotonic() - start
        accepted = [f.result() for f in answers if f.done() and f.result().accepted]
        spin_until(lambda: all(f.done() for f in results), wait_s)
        done = [f.result().result for f in results if f.done()]
        return {"goals_sent": goals, "goals_answered": sum(f.done() for f in answers), "accepted": len(accepted),
                "results": len(done), "succeeded": sum(r.success for r in done),
                "last_result_message": done[-1].message if done else "", "send_s": round(send_s, 3),
                "goals_answered_s": round(goals_answered_s, 3), "all_done_s": round(time.monotonic() - start, 3),
                "wait_s": wait_s, "action_queue_depth": depth, "policy_node_running": policy.running()}
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        for process in (policy, sim):
            process.stop()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--goals", type=int, default=3000)
    parser.add_argument("--wait-s", type=float, default=120.0)
    parser.add_argument("--depth", type=int, default=None, help="policy_node's action_queue_depth (default: its own)")
    parser.add_argument("--log-dir", type=Path, default=None, help="where the nodes' logs go (default: a new temporary folder)")
    args = parser.parse_args(argv)
    from ctr_sim.testing import allocate_domain_id

    with allocate_domain_id() as domain:
        print(json.dumps(burst(args.goals, args.wait_s, domain.value, args.depth, args.log_dir)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
