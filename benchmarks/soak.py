"""Soak: sim_node at 1 kHz and policy_node driving goals for N minutes; rates, gaps and memory.

    python benchmarks/soak.py --minutes 30 [--tubes paper3] [--rate-hz 1000] [--out soak.json]

Starts the installed ``sim_node`` (``rate_hz``, default 1000) and ``policy_node`` (the shipped
policy of ``--tubes``) as two processes, and from this process sends one ``reach_goal`` after the
other, each to a goal from ``sample_goal`` (every ``--path-every``-th request is a short circle
through ``follow_path``), until the time is up. Meanwhile it records:

* the command rate: ``joint_delta`` messages per second while a goal is active, and their gaps,
  both as this client receives them (its own share of the cores shows in them) and between the
  header stamps policy_node sends them with (the node's own timing); a command stamped before the
  current goal began belongs to the goal before it and is only counted (``late_commands_of_a_previous_goal``);
* the state stream: ``joint_states`` inter-arrival gaps (median, p99, p99.9, max, count > 10 ms);
* each node's resident memory (RSS of its process tree, from /proc) every ``--sample-s`` seconds:
  first and last sample after a warm-up of ``--warmup-s``, and the least-squares growth in kB per
  minute and per goal over the samples after the warm-up;
* goal outcomes (succeeded / aborted / other) and that both nodes are still running at the end.

With ``--faults`` (issue #34, docs/soak.md) a thread of ``benchmarks/soak_faults.py`` injects random
faults meanwhile (freezes, a sim_node crash and restart, a duplicate sim_node, service bursts, refused
goals, parameter storms; seeded by ``--fault-seed``, one every ``--fault-every-s`` on average), and
the JSON gets ``faults`` (each fault, the stream goals around it, recovery times, a table per kind)
and ``no_answer`` (stream goals and fault calls that ran out of time). Every goal of the stream is
written to ``<log-dir>/goals.json``.

Prints a JSON object (also written to ``--out``). Needs ``source scripts/env.sh``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from array import array
from pathlib import Path

import numpy as np


def tree_rss_kb(pid: int) -> int:
    """Resident set size (kB) of ``pid`` and its descendants (the wheels' bootstrapper may fork)."""
    total, stack = 0, [pid]
    while stack:
        p = stack.pop()
        try:
            with open(f"/proc/{p}/status") as f:
                for line in f:
                    if line.startswith("VmRSS:"):
                        total += int(line.split()[1])
                        break
            with open(f"/proc/{p}/task/{p}/children") as f:
                stack += [int(c) for c in f.read().split()]
        except (FileNotFoundError, ProcessLookupError):
            continue
    return total


def gap_stats_ms(gaps_ms) -> dict:
    """Median, tail and maximum of inter-arrival gaps (ms), and how many exceed 10 and 100 ms."""
    gaps = np.asarray(gaps_ms, dtype=float)
    if gaps.size == 0:
        return {"count": 0}
    return {
        "count": int(gaps.size),
        "median_ms": float(np.median(gaps)),
        "p99_ms": float(np.percentile(gaps, 99)),
        "p999_ms": float(np.percentile(gaps, 99.9)),
        "max_ms": float(gaps.max()),
        "over_10ms": int((gaps > 10.0).sum()),
        "over_100ms": int((gaps > 100.0).sum()),
    }


def growth(samples: list[tuple[float, int, int]], warmup_s: float) -> dict:
    """Memory after the warm-up: first, last, max (kB) and the fitted slope per minute and per goal."""
    kept = [s for s in samples if s[0] >= warmup_s] or samples[-2:]
    t = np.array([s[0] for s in kept])
    rss = np.array([s[1] for s in kept], dtype=float)
    goals = np.array([s[2] for s in kept], dtype=float)
    out = {"first_kb": int(rss[0]), "last_kb": int(rss[-1]), "max_kb": int(rss.max()), "samples": int(len(kept))}
    out["kb_per_min"] = float(np.polyfit(t / 60.0, rss, 1)[0]) if len(kept) > 2 and np.ptp(t) > 0 else 0.0
    out["kb_per_goal"] = float(np.polyfit(goals, rss, 1)[0]) if len(kept) > 2 and np.ptp(goals) > 0 else 0.0
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, required=True, help="soak duration (min)")
    parser.add_argument("--tubes", default="paper3")
    parser.add_argument("--rate-hz", type=float, default=1000.0, help="sim_node rate_hz (state publication rate)")
    parser.add_argument("--path-every", type=int, default=10, help="every k-th request is a follow_path circle (0: never)")
    parser.add_argument("--sample-s", type=float, default=10.0, help="memory sampling period (s)")
    parser.add_argument("--warmup-s", type=float, default=120.0, help="memory samples before this are not fitted (s)")
    parser.add_argument("--realtime-priority", type=int, default=0,
                        help="realtime_priority of both nodes (SCHED_FIFO 1-99, ctr_sim.ros_common.realtime; 0 = normal scheduling)")
    parser.add_argument("--control-rate-hz", type=float, default=0.0, help="policy_node control_rate_hz (0: its default)")
    parser.add_argument("--executor", default="", help="executor parameter of both nodes (empty: their default)")
    parser.add_argument("--out", type=Path, default=None, help="also write the JSON here")
    parser.add_argument("--log-dir", type=Path, default=Path("runs/soak"), help="node logs")
    parser.add_argument("--faults", action="store_true", help="inject random faults meanwhile (benchmarks/soak_faults.py)")
    parser.add_argument("--fault-seed", type=int, default=0, help="seed of the fault schedule")
    parser.add_argument("--fault-every-s", type=float, default=20.0, help="mean time between faults (s, exponential)")
    parser.add_argument("--fault-kinds", default="", help="comma-separated subset of soak_faults.KINDS (empty: all)")
    args = parser.parse_args(argv)

    from ctr_interfaces.msg import JointDelta
    from rclpy.qos import qos_profile_sensor_data
    from sensor_msgs.msg import JointState

    from ctr_policy.nodes.graph_client import GraphClient
    from ctr_policy.testing.processes import NodeProcess
    from ctr_policy.control.trajectories import circle
    from ctr_sim.ros_common.ros_conversions import stamp_to_s

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain_id = int(os.environ.get("ROS_DOMAIN_ID") or (os.getpid() % 100 + 1))
    duration_s = args.minutes * 60.0
    args.log_dir.mkdir(parents=True, exist_ok=True)
    both = {**({"realtime_priority": args.realtime_priority} if args.realtime_priority else {}),
            **({"executor": args.executor} if args.executor else {})}
    sim_params = {"tubes": args.tubes, "rate_hz": args.rate_hz, "seed": 5, **both}

    def start_sim(_name: str = "sim_node", duplicate: bool = False) -> NodeProcess:
        """sim_node with the soak's parameters (also the restart and the duplicate of --faults)."""
        return NodeProcess("ctr_sim", "sim_node", sim_params, domain_id=domain_id,
                           log_path=args.log_dir / (f"sim_node_duplicate_{time.monotonic_ns()}.log" if duplicate else "sim_node.log"),
                           log_level="info" if duplicate else "warn")

    sim = start_sim()
    policy_params = {"tubes": args.tubes, **both, **({"control_rate_hz": args.control_rate_hz} if args.control_rate_hz else {})}
    policy = NodeProcess("ctr_policy", "policy_node", policy_params, domain_id=domain_id,
                         log_path=args.log_dir / "policy_node.log", log_level="warn")
    nodes = {"sim_node": sim, "policy_node": policy}  # --faults replaces sim_node on a restart
    client = GraphClient("soak_client", domain_id=domain_id)
    goal_log: list[dict] = []
    injector = None
    state_gaps_ms = array("d")  # 8 bytes a gap: 14 MB for 30 min at 1 kHz
    last_state = {"t": None}
    goal_commands: list[float] = []
    command_gaps_ms: list[float] = []
    command_stamp_gaps_ms: list[float] = []  # between the header stamps policy_node gave them (its send times)
    last_command_stamp = {"s": None}
    goal_start = {"wall_s": 0.0, "late": 0}  # system time of the current goal's start; commands stamped before it
    active = {"on": False}

    def on_state(_msg) -> None:
        now = time.monotonic()
        if last_state["t"] is not None:
            state_gaps_ms.append((now - last_state["t"]) * 1e3)
        last_state["t"] = now

    def on_delta(msg) -> None:
        now = time.monotonic()
        stamp_s = stamp_to_s(msg.header.stamp)
        if stamp_s < goal_start["wall_s"]:  # sent for the goal before, received after it ended (this client fell behind)
            goal_start["late"] += 1
            return
        if active["on"] and goal_commands:
            command_gaps_ms.append((now - goal_commands[-1]) * 1e3)
            command_stamp_gaps_ms.append((stamp_s - last_command_stamp["s"]) * 1e3)
        goal_commands.append(now)
        last_command_stamp["s"] = stamp_s

    client.node.create_subscription(JointState, "joint_states", on_state, qos_profile_sensor_data)
    client.node.create_subscription(JointDelta, "joint_delta", on_delta, 100)
    outcomes: dict[str, int] = {}
    memory = {"sim_node": [], "policy_node": []}
    goals_done = 0
    commands_total = 0
    active_time_s = 0.0
    try:
        if not client.wait_for_server("reach_goal", 120.0):
            raise RuntimeError("policy_node's reach_goal server did not come up: " + policy.log_text()[-2000:])
        client.sample_goal(timeout_s=60.0)
        start = time.monotonic()
        next_sample = start
        del state_gaps_ms[:]
        request = 0
        unanswered_in_a_row = 0
        if args.faults:
            from soak_faults import KINDS, FaultInjector

            kinds = [k for k in args.fault_kinds.split(",") if k] or KINDS
            injector = FaultInjector(nodes, start_sim, domain_id, args.fault_seed, args.fault_every_s, start, kinds)
            injector.start()
        message = ""
        while time.monotonic() - start < duration_s:
            now = time.monotonic()
            if now >= next_sample:
                for name, proc in list(nodes.items()):
                    rss = tree_rss_kb(proc.pid)
                    if rss:  # 0: killed a moment ago
                        memory[name].append((now - start, rss, goals_done, proc.pid))
                next_sample += args.sample_s
            request += 1
            goal_commands.clear()
            goal_start["wall_s"] = time.time()  # the nodes stamp with system time, on this machine
            active["on"] = True
            t0 = time.monotonic()
            try:
                kind = "path" if args.path_every and request % args.path_every == 0 else "reach"
                if kind == "path":
                    status, res = client.follow(circle((0.0, 0.0), 0.02, 0.125, 20) if args.tubes == "paper3" else
                                              circle((0.0, 0.0), 0.02, 0.10, 20), timeout_s=60.0)
                else:
                    goal = client.sample_goal(timeout_s=30.0 if args.faults else 10.0).goal.point
                    status, res = client.reach((goal.x, goal.y, goal.z), timeout_s=20.0)
                message = "" if res is None else res.message
                unanswered_in_a_row = 0
            except TimeoutError as exc:  # recorded, not fatal: a soak reports what happened
                status = f"no answer: {exc}"
                message = str(exc)
                unanswered_in_a_row += 1
                if unanswered_in_a_row >= 5:
                    outcomes[status] = outcomes.get(status, 0) + 1
                    break
            client.spin_for(0.02)  # the last commands of this goal
            active["on"] = False
            active_time_s += time.monotonic() - t0
            commands_total += len(goal_commands)
            outcomes[status] = outcomes.get(status, 0) + 1
            goal_log.append({"t0": round(t0 - start, 3), "t1": round(time.monotonic() - start, 3), "kind": kind,
                             "status": status.split(":")[0], **({"message": message[:160]} if status != "succeeded" else {})})
            goals_done += 1
            if not args.faults and not (sim.running() and policy.running()):
                break  # (under --faults a node may be down for a moment; checked at the end)
        if injector is not None:
            injector.stop()
        elapsed_s = time.monotonic() - start
        result = {
            "command": "python benchmarks/soak.py " + " ".join(argv if argv is not None else sys.argv[1:]),
            "tubes": args.tubes, "rate_hz": args.rate_hz, "minutes_requested": args.minutes, "policy_node_parameters": policy_params,
            "elapsed_s": elapsed_s, "goals": goals_done, "outcomes": outcomes,
            "commands": commands_total, "command_rate_hz_while_active": commands_total / max(active_time_s, 1e-9),
            "command_gaps_within_goals": gap_stats_ms(command_gaps_ms),  # as this client received them
            "command_stamp_gaps_within_goals": gap_stats_ms(command_stamp_gaps_ms),  # as policy_node sent them
            "late_commands_of_a_previous_goal": goal_start["late"],
            "joint_states_gaps": gap_stats_ms(state_gaps_ms),
            "joint_states_rate_hz": len(state_gaps_ms) / elapsed_s,
            "memory": {name: growth(samples, args.warmup_s) for name, samples in memory.items()},
            "memory_samples": memory,
            "sim_node_running": nodes["sim_node"].running(), "policy_node_running": nodes["policy_node"].running(),
        }
        if injector is not None:
            from soak_faults import summarize

            result["faults"] = summarize(injector.records, goal_log)
            result["fault_options"] = {"seed": args.fault_seed, "every_s": args.fault_every_s, "kinds": list(injector.kinds)}
            result["sim_node_restarts"] = injector.restarts
            result["fault_injector_alive_after_stop"] = injector.is_alive()
            no_answer_faults = sum(f.get("sent", 0) - f.get("answered", 0) for f in injector.records)
            result["no_answer"] = {"stream_goals": sum(g["status"] == "no answer" for g in goal_log),
                                   "fault_calls": no_answer_faults, "fault_errors": injector.errors}
            result["memory_last_process"] = {  # growth within the last process of each node (sim_node restarts)
                name: growth([s for s in samples if s[3] == samples[-1][3]], args.warmup_s) for name, samples in memory.items() if samples}
            (args.log_dir / "goals.json").write_text(json.dumps(goal_log) + "\n")
    finally:
        try:
            if injector is not None and injector.is_alive():
                injector.stop()
        finally:
            client.close()
            for proc in nodes.values():
                proc.stop()
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
