"""Service request bursts against sim_node: how many of N calls sent at once are answered.

Issue #34 (class 4): 2000 ``sample_goal`` and 500 ``reset_robot`` calls sent at once got 461 answers
of 2500 after 120 s; the rest were dropped without a word (sim_node's services had rclpy's default
request queue, keep-last 10, so a burst overflowed it), and a caller without a timeout hung. This
script starts a sim_node process, fires the burst from one client node (its response queues deep
enough for every answer, so what is measured is the server's side), spins until every call is
answered or ``--wait-s`` has passed, and prints one JSON line: answered / sent per service and the
time the last answer took.

    python benchmarks/service_burst.py --sample-goal 2000 --reset 500 --wait-s 60

``--depth N`` starts sim_node with ``service_queue_depth:=N`` (0 keep-all, the default; 10, rclpy's default, is the queue of
the old behaviour), for before/after figures from one checkout. Kept as a test too
(ros2_ws/src/ctr_sim/test/test_service_burst.py runs a smaller burst).
"""

from __future__ import annotations

import argparse
import json
import sys
import time


def burst(sample_goal: int, reset: int, wait_s: float, domain_id: int, depth: int | None = None, keep_all_client: bool = False,
          log_lines: list | None = None) -> dict:
    """Start sim_node on ``domain_id``, send the burst, return the counts (see the module docstring).

    ``keep_all_client``: the caller's queues keep all (not GraphClient's QoS, which keeps the last 10 000:
    ctr_sim.ros_common.service_qos) and its executor spins in a thread while it sends, so a send the server is
    too far behind for fails with an error (counted in ``refused_at_send``) instead of being queued."""
    import subprocess
    import tempfile
    import threading

    import rclpy
    from ctr_interfaces.srv import ResetRobot, SampleGoal
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.qos import QoSProfile

    from ctr_sim.testing import python_env, ros_env, stop_processes

    env = ros_env(domain_id)
    env.update({k: v for k, v in python_env().items() if k == "PYTHONPATH"})
    ros_args = [] if depth is None else ["--ros-args", "-p", f"service_queue_depth:={int(depth)}"]
    log = tempfile.TemporaryFile("w+")  # sim_node's log (a pipe nobody reads would stall it once full)
    sim = subprocess.Popen([sys.executable, "-c", "from ctr_sim.driver.sim_node import main; main()", *ros_args], env=env,
                           stdout=subprocess.DEVNULL, stderr=log, text=True)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=domain_id)
    node = Node("burst_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        from ctr_sim.ros_common.service_qos import request_qos

        # every answer fits: the server's side is measured
        deep = request_qos() if keep_all_client else QoSProfile(depth=max(sample_goal, reset, 10) + 10)
        clients = {"sample_goal": (node.create_client(SampleGoal, "sample_goal", qos_profile=deep), SampleGoal.Request(), sample_goal),
                   "reset_robot": (node.create_client(ResetRobot, "reset_robot", qos_profile=deep), ResetRobot.Request(), reset)}
        deadline = time.monotonic() + 60.0
        while not all(c.service_is_ready() for c, _, _ in clients.values()):
            if sim.poll() is not None or time.monotonic() > deadline:
                raise RuntimeError(f"sim_node did not offer its services: {_read(log) if sim.poll() is not None else 'timeout'}")
            executor.spin_once(timeout_sec=0.05)
        futures = {name: [] for name in clients}
        refused_at_send = {name: 0 for name in clients}
        stop = threading.Event()
        def spin():
            while not stop.is_set():
                executor.spin_once(timeout_sec=0.02)

        spinner = threading.Thread(target=spin, daemon=True)
        if keep_all_client:
            spinner.start()
        start = time.monotonic()
        for name, (client, request, count) in clients.items():
            for _ in range(count):
                try:
                    futures[name].append(client.call_async(request))
                except Exception:  # rclpy's RCLError "failed to send request: cannot publish data": refused, and the caller knows
                    if not keep_all_client:
                        raise
                    refused_at_send[name] += 1
        sent_s = time.monotonic() - start
        if keep_all_client:
            stop.set()
            spinner.join(5.0)
        last_answer_s = 0.0
        deadline = start + wait_s
        everything = [f for fs in futures.values() for f in fs]
        while time.monotonic() < deadline:
            if all(f.done() for f in everything):
                break
            executor.spin_once(timeout_sec=0.05)
            last_answer_s = time.monotonic() - start
        answered = {name: sum(f.done() for f in fs) for name, fs in futures.items()}
        refused = {name: sum(1 for f in fs if f.done() and not f.result().success) for name, fs in futures.items()}
        total = sum(len(fs) for fs in futures.values())
        return {"sent": {n: len(fs) for n, fs in futures.items()}, "refused_at_send": refused_at_send, "answered": answered,
                "answered_with_success_false": refused, "keep_all_client": keep_all_client,
                "answered_total": sum(answered.values()), "sent_total": total, "send_s": round(sent_s, 3),
                "last_answer_s": round(last_answer_s, 3), "wait_s": wait_s, "service_queue_depth": depth}
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        stop_processes(sim)
        if log_lines is not None:
            log_lines.extend(_read(log).splitlines())
        log.close()


def _read(log) -> str:
    log.seek(0)
    return log.read()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--sample-goal", type=int, default=2000)
    parser.add_argument("--reset", type=int, default=500)
    parser.add_argument("--wait-s", type=float, default=60.0)
    parser.add_argument("--depth", type=int, default=None, help="sim_node's service_queue_depth (default: its own)")
    parser.add_argument("--keep-all-client", action="store_true",
                        help="a keep-all caller spinning while it sends: each call answered or refused at its send")
    args = parser.parse_args(argv)
    from ctr_sim.testing import allocate_domain_id

    with allocate_domain_id() as domain:
        lines: list[str] = []
        result = burst(args.sample_goal, args.reset, args.wait_s, domain.value, args.depth, args.keep_all_client, lines)
    problems = [line for line in lines if "ERROR" in line or "fail" in line]
    result["sim_node_log_problems"] = len(problems)
    for line in problems[:3]:
        print("sim_node:", line, file=sys.stderr)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
