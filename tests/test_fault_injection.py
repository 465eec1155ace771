"""Issue #34's fault-injection suite, process level: freeze and restart of each node, with the
expectations of docs/faults.md. (Duplicate nodes, bursts, oversized messages and a full disk have
their own tests: ctr_policy's test_robot_match.py and test_disk_full.py, ctr_sim's
test_service_burst.py, tests/test_fault_memory.py.)

sim_node and policy_node run as their installed executables on a domain of their own (paper2, the
shipped policy); the client is :class:`ctr_policy.nodes.graph_client.GraphClient`, whose calls all
have time limits. Every goal must end with an answer the caller sees: a freeze of either node
(SIGSTOP ... SIGCONT) or a crash and restart of either node may cost the goal in progress, never
the goals after it.

A burst of action goals (``benchmarks/action_burst.py``): every goal answered and every result delivered.

The last test is a short run of the soak with random faults (``benchmarks/soak.py --faults``,
docs/soak.md): every fault's calls and the goals around it answered, the refusals as documented,
both nodes alive at the end.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("rclpy")

from ctr_policy.testing.processes import NodeProcess  # noqa: E402
from ctr_sim.testing import python_env, wait_until  # noqa: E402

pytestmark = pytest.mark.timeout(420)
ROOT = Path(__file__).resolve().parents[1]
ANSWER_S = 20.0  # the measure: two goals after a freeze got no answer for 20 s (once in 21 tries)


def _freeze(proc: NodeProcess, seconds: float) -> None:
    os.killpg(proc.pid, signal.SIGSTOP)
    try:
        time.sleep(seconds)  # the freeze itself is the input under test
    finally:
        os.killpg(proc.pid, signal.SIGCONT)


def test_freeze_and_restart_of_each_node_costs_at_most_the_goal_in_progress(domain_id, tmp_path):
    from ctr_policy.nodes.graph_client import GraphClient

    nodes = {}

    def start(name: str) -> NodeProcess:
        package = "ctr_sim" if name == "sim_node" else "ctr_policy"
        nodes[name] = NodeProcess(package, name, {"tubes": "paper2"}, domain_id=domain_id,
                                  log_path=tmp_path / f"{name}-{time.monotonic_ns()}.log")
        return nodes[name]

    def sampled() -> tuple:
        p = client.sample_goal(timeout_s=30.0).goal.point
        return (p.x, p.y, p.z)

    start("sim_node"), start("policy_node")
    client = GraphClient("fault_client", domain_id=domain_id)
    try:
        assert client.wait_for_server("reach_goal", 120.0) and client.wait_for_server("follow_path", 30.0)
        status, result = client.reach(sampled(), timeout_s=20.0)
        assert status == "succeeded", result.message

        # 1. sim_node frozen mid-goal: the goal ends with an answer, the next one succeeds
        frozen = []
        status, result = client.reach(sampled(), timeout_s=10.0, on_feedback=lambda fb: frozen or (
            frozen.append(1), _freeze(nodes["sim_node"], 1.5)))
        assert frozen and status in ("succeeded", "aborted") and result.message, (status, result)
        status, result = client.reach(sampled(), timeout_s=20.0)
        assert status == "succeeded", result.message

        # 2. policy_node frozen as a path finishes: the next two goals are answered within ANSWER_S
        waypoints = np.array([sampled() for _ in range(4)])
        frozen.clear()
        status, result = client.follow(waypoints, timeout_s=60.0, on_feedback=lambda fb: (
            fb.waypoint_index >= len(waypoints) - 1 and not frozen) and (frozen.append(1), _freeze(nodes["policy_node"], 1.0)))
        assert status in ("succeeded", "aborted") and result.message, (status, result)
        for _ in range(2):
            t0 = time.monotonic()
            status, result = client.reach(sampled(), timeout_s=ANSWER_S - 5.0, wait_s=ANSWER_S)
            assert status in ("succeeded", "aborted") and time.monotonic() - t0 < ANSWER_S + 10.0, (status, result)

        # 3. sim_node killed mid-goal and restarted: the goal ends (no fresh state), the next succeeds
        killed = []
        status, result = client.reach(sampled(), timeout_s=6.0, on_feedback=lambda fb: killed or (
            killed.append(1), nodes["sim_node"].kill9()))
        assert killed and status == "aborted" and "no fresh robot state" in result.message, (status, result)
        fresh = start("sim_node")
        wait_until(lambda: "tubes (paper2)" in fresh.log_text(), 60.0, "the restarted sim_node", procs=[fresh])
        status, result = client.reach(sampled(), timeout_s=20.0)  # sample_goal resends while unanswered
        assert status == "succeeded", result.message

        # 4. policy_node killed and restarted: served again once its action servers are back
        nodes["policy_node"].kill9()
        fresh = start("policy_node")
        wait_until(lambda: "control at" in fresh.log_text(), 120.0, "the restarted policy_node", procs=[fresh])
        assert client.wait_for_server("reach_goal", 30.0)
        status, result = client.reach(sampled(), timeout_s=20.0)
        assert status == "succeeded", result.message
    finally:
        client.close()
        for proc in nodes.values():
            proc.stop()


def test_a_burst_of_goals_beyond_the_old_action_queue_is_answered_in_full(domain_id, tmp_path):
    """1500 reach_goal goals written at once (each preempting the one before), beyond the keep-last 1000
    that policy_node's action servers had before 2026-12-25 (there 1101 of 3000 were answered, the rest lost
    without a word): with keep-all queues (``action_queue_depth`` 0) every goal is answered and accepted
    and every result comes, all but the last preempted."""
    from ctr_sim.testing import import_script

    bench = import_script(ROOT / "benchmarks" / "action_burst.py")
    out = bench.burst(1500, 120.0, domain_id, log_dir=tmp_path)
    assert out["policy_node_running"], out
    assert out["goals_answered"] == out["accepted"] == out["results"] == 1500, out


def test_a_short_soak_with_random_faults_answers_every_goal_and_keeps_both_nodes(domain_id, tmp_path):
    """One minute of ``soak.py --faults`` at a fault every 5 s on average (about 2 min here).

    Seed 206 draws kill_sim, duplicate_sim, param_storm, service_burst, freeze_policy, freeze_sim
    in that order (the kinds come from an RNG of their own, so the order depends on the seed alone)."""
    out = tmp_path / "soak.json"
    command = [sys.executable, str(ROOT / "benchmarks" / "soak.py"), "--minutes", "1", "--rate-hz", "100",
               "--faults", "--fault-seed", "206", "--fault-every-s", "5", "--warmup-s", "10",
               "--out", str(out), "--log-dir", str(tmp_path)]
    with open(tmp_path / "stderr.log", "wb") as err:
        proc = subprocess.run(command, env=python_env(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"),
                              stdout=subprocess.DEVNULL, stderr=err, timeout=300, cwd=ROOT)
    assert proc.returncode == 0, (tmp_path / "stderr.log").read_text(errors="replace")[-3000:]
    result = json.loads(out.read_text())
    faults = result["faults"]["faults"]
    assert {"kill_sim", "duplicate_sim", "param_storm", "service_burst"} <= {f["kind"] for f in faults}, faults
    assert result["no_answer"] == {"stream_goals": 0, "fault_calls": 0, "fault_errors": []}, result["no_answer"]
    for fault in faults:
        assert fault["all_answered"], fault
        assert fault.get("as_expected", 0) == fault.get("checked", 0), fault  # refusals and acceptances as documented
    for fault in faults[:-1]:  # the last one may end with the soak
        assert fault["recovery_s"] is not None, fault  # a later goal succeeded
    assert result["sim_node_restarts"] == sum(f["kind"] == "kill_sim" for f in faults)
    assert result["sim_node_running"] and result["policy_node_running"]
    assert result["outcomes"].get("succeeded", 0) >= len(faults)
