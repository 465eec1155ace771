"""policy_node frozen (SIGSTOP 1 s, SIGCONT) as a path reaches its last waypoint, N times: how long
the next two reach goals wait for their answers (issue #34: once in 21 tries they got none for 20 s).

Starts sim_node and policy_node (installed executables, paper2, a domain id of their own), then per
try: a follow_path through 3 sampled goals, the freeze at the last waypoint's feedback, two reach
goals (15 s limit each). Prints one line per try: the path's status, and (seconds, status) of the
two goals. docs/faults.md, section 6.

    python benchmarks/freeze_policy_at_path_end.py 12
"""

from __future__ import annotations

import os
import signal
import sys
import time

import numpy as np


def main(argv=None) -> int:
    from ctr_policy.nodes.graph_client import GraphClient
    from ctr_policy.testing.processes import NodeProcess
    from ctr_sim.testing import allocate_domain_id

    tries = int((argv or sys.argv[1:] or ["12"])[0])
    with allocate_domain_id() as domain:
        sim = NodeProcess("ctr_sim", "sim_node", {"tubes": "paper2"}, domain_id=domain.value)
        policy = NodeProcess("ctr_policy", "policy_node", {"tubes": "paper2"}, domain_id=domain.value)
        client = GraphClient("freeze_bench", domain_id=domain.value)
        try:
            if not (client.wait_for_server("reach_goal", 120) and client.wait_for_server("follow_path", 30)):
                raise RuntimeError("policy_node's actions never came up")

            def sampled():
                p = client.sample_goal(timeout_s=30).goal.point
                return (p.x, p.y, p.z)

            for k in range(tries):
                waypoints = np.array([sampled() for _ in range(3)])
                frozen = []

                def on_feedback(feedback):
                    if feedback.waypoint_index >= len(waypoints) - 1 and not frozen:
                        frozen.append(1)
                        os.killpg(policy.pid, signal.SIGSTOP)
                        time.sleep(1.0)  # the freeze itself
                        os.killpg(policy.pid, signal.SIGCONT)

                status, _ = client.follow(waypoints, timeout_s=60, on_feedback=on_feedback)
                times = []
                for _ in range(2):
                    t0 = time.monotonic()
                    try:
                        answer, _ = client.reach(sampled(), timeout_s=15, wait_s=20)
                    except TimeoutError as exc:
                        answer = f"no answer: {exc}"
                    times.append((round(time.monotonic() - t0, 2), answer))
                print(k, status, "frozen" if frozen else "not frozen", times, flush=True)
        finally:
            client.close()
            sim.stop()
            policy.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
