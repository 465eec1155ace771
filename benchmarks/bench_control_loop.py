"""The 1 kHz closed loop: policy_node at control_rate_hz against sim_node at rate_hz, two processes.

    python benchmarks/bench_control_loop.py [--tubes paper3] [--rate-hz 1000] [--seconds 5] [--json FILE]

Starts the installed ``sim_node`` (``rate_hz``) and ``policy_node`` (``control_rate_hz``, the
shipped policy) as their own processes, sends one reach_goal with a tolerance no step meets
(1 um) so that the policy commands for ``--seconds``, and records, in this third process, every
``joint_states`` message (serialised, deserialised only afterwards) and every ``joint_delta``;
with ``--state-topic robot_state`` policy_node takes joints and tip from sim_node's one
``robot_state`` message instead, and that is what this process records.
Nothing in the nodes is instrumented; everything is derived from the messages:

* **which state each command was computed from**: the policy is deterministic, so each command
  is matched to the joint state (and its tip, recomputed with the sim's kinematics) that
  reproduces it through :func:`ctr_policy.control.controller.policy_increments` with the same NumPy
  policy (bit-identical for policy_node's NumPy policy; within 1e-4 of a step, for a node from
  ``--node-source`` that still runs the float32 torch policy). A command is *stale* when that state is not newer than the state of the previous
  command (the same state acted on twice, or an older one); *unmatched* when no recent state
  reproduces it.
* **latency**, state stamp -> command receipt at sim_node: from the header stamp of the
  ``joint_states`` message the command was computed from (the latest one of that state published
  before the command's own stamp) to the stamp of the ``joint_states`` that sim_node publishes on
  applying that command (checked: those joints equal the matched state plus the command, wrapped
  and projected as sim_node does). That stamp is taken right after the command is applied, so it
  bounds the receipt time from above by the apply cost (one kinematics evaluation). p50 / p90 / p99.
  The policy-side part (state stamp -> command stamp) is printed too.
* **achieved rate**: commands per second between the first and last command of the window
  (the first and last 0.5 s dropped), with the gaps between command stamps.
* **under load**: ``--cpu-hogs N`` runs N busy Python processes (normal priority) for the whole
  goal, as a training run or a build beside the loop would; ``--realtime-priority P`` starts both
  nodes with ``realtime_priority:=P`` (SCHED_FIFO, :mod:`ctr_sim.ros_common.realtime`).
* **load**: ``os.getloadavg()`` before and after and the CPU count, and the CPU time each node
  process used per command in the window (from /proc), which shows what limits the rate, and the
  share of a core this recording process used (it shares the machine with the nodes).

All stamps are the nodes' clocks (system time on one machine), so no cross-clock offsets enter.
Needs ``source scripts/env.sh`` and a built workspace.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ctr_policy.nodes.graph_client import GraphClient
from ctr_policy.control.controller import policy_increments, policy_step_sizes
from ctr_policy.deploy.numpy_policy import load_numpy_policy
from ctr_policy.deploy.policy_paths import default_policy_for
from ctr_policy.testing.processes import NodeProcess
from ctr_sim.core import kinematics
from ctr_sim.driver.command_validation import validate_joint_delta
from ctr_sim.ros_common.ros_conversions import joints_from_joint_state, stamp_to_s
from ctr_sim.ros_common.realtime import thread_policies
from ctr_sim.core.tubes import resolve_tubes

CLK_TCK = os.sysconf("SC_CLK_TCK")


def group_stats(pgid: int) -> dict[int, list[str]]:
    """``{pid: fields of /proc/<pid>/stat after the name}`` of every process in process group ``pgid``
    (the node and its re-exec); a process that ends meanwhile is left out."""
    stats = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            fields = Path(f"/proc/{entry}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[2]) == pgid:  # fields after the name: state ppid pgrp ...
            stats[int(entry)] = fields
    return stats


def group_cpu_s(pgid: int) -> float:
    """User + system CPU seconds of every process in process group ``pgid``."""
    return sum(int(fields[11]) + int(fields[12]) for fields in group_stats(pgid).values()) / CLK_TCK


def group_fifo_threads(pgid: int) -> tuple[int, int]:
    """(threads on SCHED_FIFO, all threads) of the processes in process group ``pgid``: did realtime_priority take?"""
    policies = {}
    for pid in group_stats(pgid):
        try:
            policies.update(thread_policies([int(tid) for tid in os.listdir(f"/proc/{pid}/task")]))
        except OSError:  # the process ended meanwhile
            continue
    return sum(policy == os.SCHED_FIFO for policy, _ in policies.values()), len(policies)


def percentiles_ms(values_s) -> dict:
    v = np.asarray(values_s, dtype=float) * 1e3
    if v.size == 0:
        return {"p50": float("nan"), "p90": float("nan"), "p99": float("nan"), "max": float("nan"), "n": 0}
    return {"p50": float(np.percentile(v, 50)), "p90": float(np.percentile(v, 90)), "p99": float(np.percentile(v, 99)),
            "max": float(v.max()), "n": int(v.size)}


def analyse(states, commands, policy, tubes, goal_m, window_s: tuple[float, float], search: int = 40) -> dict:
    """Match commands to states (see the module docstring). ``states``: [(stamp_s, rot, ext[, tip])] in
    arrival order (a state's tip as published, or None: recomputed with the dominant-stiffness model, which
    is sim_node's unless ``model:=cosserat``; use ``--state-topic robot_state`` there); ``commands``:
    [(stamp_s, rot_delta, ext_delta)] in arrival order."""
    steps = policy_step_sizes(policy)
    # distinct states: consecutive messages with equal joints are one state (timer republications)
    distinct: list[dict] = []
    for stamp, rot, ext, *tip in sorted(states, key=lambda s: s[0]):
        if distinct and np.array_equal(distinct[-1]["rot"], rot) and np.array_equal(distinct[-1]["ext"], ext):
            distinct[-1]["stamps"].append(stamp)
        else:
            distinct.append({"rot": rot, "ext": ext, "tip": tip[0] if tip else None, "stamps": [stamp], "action": None})
    firsts = np.array([d["stamps"][0] for d in distinct])

    def increments(i):
        d = distinct[i]
        if d["action"] is None:
            tip = d["tip"] if d["tip"] is not None else kinematics.tip_positions(tubes, d["rot"][None], d["ext"][None])[0]
            d["action"] = policy_increments(policy, d["rot"], d["ext"], tip, goal_m, steps)
        return d["action"]

    previous = None
    stale = unmatched = applied_checked = 0
    latency, policy_part, gaps, stamps, stale_gaps, command_to_state = [], [], [], [], [], []
    previous_stamp = 0.0
    for stamp, rot_delta, ext_delta in commands:
        if not window_s[0] <= stamp <= window_s[1]:
            continue
        stamps.append(stamp)
        last = int(np.searchsorted(firsts, stamp, side="right")) - 1
        match = None
        for i in range(last, max(last - search, -1), -1):
            rot, ext = increments(i)
            # 1e-4 of a step: exact for the NumPy policy (bit-identical), and room for a float32 torch node
            if np.allclose(rot, rot_delta, rtol=0, atol=1e-4 * steps[0]) and np.allclose(ext, ext_delta, rtol=0, atol=1e-4 * steps[1]):
                match = i
                break
        if match is None:
            unmatched += 1
            previous = None
            continue
        if previous is not None and match <= previous:
            stale += 1
            stale_gaps.append(stamp - previous_stamp)
        previous, previous_stamp = match, stamp
        state_stamp = max(s for s in distinct[match]["stamps"] if s <= stamp)
        policy_part.append(stamp - state_stamp)
        if match + 1 < len(distinct):
            d = distinct[match]
            check = validate_joint_delta(rot_delta, ext_delta, tubes.n_tubes)
            rot_next = kinematics.wrap_angle_rad(d["rot"] + check.rotation_rad)
            ext_next = kinematics.project_extensions(tubes, d["ext"] + check.extension_m)
            nxt = distinct[match + 1]
            if np.allclose(nxt["rot"], rot_next, atol=1e-12) and np.allclose(nxt["ext"], ext_next, atol=1e-12):
                applied_checked += 1
                latency.append(nxt["stamps"][0] - state_stamp)
                command_to_state.append(nxt["stamps"][0] - stamp)  # the command's stamp -> the state that answers it
    stamps = np.asarray(stamps)
    gaps = np.diff(stamps)
    rate = float((len(stamps) - 1) / (stamps[-1] - stamps[0])) if len(stamps) > 1 else 0.0
    return {
        "commands": int(len(stamps)), "rate_hz": rate, "stale": stale, "unmatched": unmatched,
        "stale_gap_to_previous_command_ms": percentiles_ms(stale_gaps),
        "latency_checked": applied_checked,
        "latency_state_to_sim_ms": percentiles_ms(latency),
        "latency_command_to_state_ms": percentiles_ms(command_to_state),
        "latency_state_to_command_stamp_ms": percentiles_ms(policy_part),
        "gap_ms": percentiles_ms(gaps),
        "distinct_states": len(distinct),
        "joint_states_messages": len(states),
    }


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper3")
    parser.add_argument("--policy", default="", help="policy file (default: the shipped policy for --tubes)")
    parser.add_argument("--rate-hz", type=float, default=1000.0, help="sim_node rate_hz and policy_node control_rate_hz")
    parser.add_argument("--seconds", type=float, default=5.0)
    parser.add_argument("--seed", type=int, default=424242, help="sim_node seed (the sampled goal)")
    parser.add_argument("--policy-param", action="append", default=[], metavar="NAME=VALUE",
                        help="extra policy_node parameter (repeatable)")
    parser.add_argument("--sim-param", action="append", default=[], metavar="NAME=VALUE",
                        help="extra sim_node parameter (repeatable), e.g. state_qos=sensor_data")
    parser.add_argument("--executor", choices=("single_threaded", "events"), default="single_threaded",
                        help="the executor parameter of sim_node and policy_node (ctr_sim.ros_common.executors)")
    parser.add_argument("--measure-executor", choices=("events", "single_threaded"), default="events",
                        help="executor of this recording process")
    parser.add_argument("--node-source", default="",
                        help="run the nodes' Python packages (ctr_policy, ctr_sim) from this source tree (e.g. an export of an earlier commit)")
    parser.add_argument("--display", action="store_true",
                        help="this process also subscribes to what RViz shows (backbone, robot_markers, /tf), so sim_node "
                             "builds and sends them as with a display open (without it nobody listens and sim_node skips "
                             "the backbone and the markers)")
    parser.add_argument("--state-topic", choices=("joint_states", "robot_state"), default="joint_states",
                        help="policy_node's state_topic: joint_states + tip_pose, or both in one robot_state message "
                             "(this process then records robot_state instead of joint_states)")
    parser.add_argument("--recorder-nice", type=int, default=0,
                        help="niceness of this recording process once the nodes are started (they keep theirs), so that it "
                             "takes the cores from them less often")
    parser.add_argument("--realtime-priority", type=int, default=0,
                        help="realtime_priority of both nodes (SCHED_FIFO 1-99; 0 = the default, normal scheduling)")
    parser.add_argument("--cpu-hogs", type=int, default=0,
                        help="this many busy processes (normal priority) compete for the cores during the goal")
    parser.add_argument("--json", default="", help="also write the figures to this JSON file")
    parser.add_argument("--log-dir", default="/tmp/bench_control_loop")
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain_id = int(os.environ.get("ROS_DOMAIN_ID") or (os.getpid() % 100 + 1))
    policy_path = args.policy or str(default_policy_for(args.tubes))
    tubes = resolve_tubes(args.tubes)
    policy = load_numpy_policy(policy_path)

    from ctr_interfaces.msg import JointDelta, RobotState
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    if args.node_source:  # the nodes (only) run from another source tree: a before/after comparison
        os.environ["PYTHONPATH"] = os.pathsep.join([str(Path(args.node_source) / "ros2_ws/src" / package) for package in ("ctr_policy", "ctr_sim")]
                                                   + [os.environ.get("PYTHONPATH", "")])
    load_before = os.getloadavg()
    extra = dict(p.split("=", 1) for p in args.policy_param)
    sim_extra = dict(p.split("=", 1) for p in args.sim_param)
    if args.realtime_priority:
        extra["realtime_priority"] = sim_extra["realtime_priority"] = args.realtime_priority
    sim = NodeProcess("ctr_sim", "sim_node", {"tubes": args.tubes, "seed": args.seed, "rate_hz": args.rate_hz, "executor": args.executor, **sim_extra}, domain_id,
                      Path(args.log_dir) / "sim_node.log", "warn")
    pol = NodeProcess("ctr_policy", "policy_node", {"tubes": args.tubes, "policy_path": policy_path, "control_rate_hz": args.rate_hz, "executor": args.executor,
                                                    **({"state_topic": args.state_topic} if args.state_topic != "joint_states" else {}), **extra},
                      domain_id, Path(args.log_dir) / "policy_node.log", "warn")
    if args.recorder_nice:
        os.nice(args.recorder_nice)  # this process only: the node processes are already started
    client = GraphClient("bench_control_loop", domain_id=domain_id)
    if args.measure_executor == "events":  # this recording process must keep up with ~3 kHz of messages
        from rclpy.experimental import EventsExecutor

        client.executor.remove_node(client.node)
        client.executor = EventsExecutor(context=client.context)
        client.executor.add_node(client.node)
    raw_states: list[bytes] = []
    raw_commands: list[bytes] = []
    try:
        node = client.node
        state_type = RobotState if args.state_topic == "robot_state" else JointState  # the topic policy_node acts on
        # best effort, as policy_node subscribes: matches sim_node's reliable (default) and best-effort (state_qos:=sensor_data) states
        node.create_subscription(state_type, args.state_topic, raw_states.append,
                                 QoSProfile(depth=5000, reliability=ReliabilityPolicy.BEST_EFFORT), raw=True)
        node.create_subscription(JointDelta, "joint_delta", raw_commands.append, QoSProfile(depth=5000), raw=True)
        display_counts = {}
        if args.display:  # as RViz would: the latched backbone and markers, and the tip frame on /tf (kept raw, counted only)
            from nav_msgs.msg import Path as PathMsg
            from rclpy.qos import DurabilityPolicy
            from tf2_msgs.msg import TFMessage
            from visualization_msgs.msg import MarkerArray

            latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            for msg_type, topic, qos in ((PathMsg, "backbone", latched), (MarkerArray, "robot_markers", latched), (TFMessage, "/tf", QoSProfile(depth=100))):
                display_counts[topic] = 0
                node.create_subscription(msg_type, topic, lambda _raw, t=topic: display_counts.__setitem__(t, display_counts[t] + 1), qos, raw=True)
        if not client.wait_for_server("reach_goal", 60.0) or not client.spin_until(lambda: len(raw_states) > 10, 30.0):
            print("bench_control_loop: nodes did not come up; see", args.log_dir, file=sys.stderr)
            return 1
        try:
            goal = client.sample_goal().goal.point
        except TimeoutError:  # a response lost at start-up (seen once in ~100 runs here): ask once more
            goal = client.sample_goal().goal.point
        goal_m = np.array([goal.x, goal.y, goal.z])
        raw_states.clear()
        raw_commands.clear()
        display_counts.update({topic: 0 for topic in display_counts})
        hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(args.cpu_hogs)]
        cpu_before = {"sim_node": group_cpu_s(sim.pid), "policy_node": group_cpu_s(pol.pid), "recorder": time.process_time()}
        t0 = time.time()
        try:
            _status, result = client.reach(goal_m, tolerance_m=1e-6, timeout_s=args.seconds, wait_s=args.seconds)
        finally:
            for hog in hogs:
                hog.kill()
                hog.wait()
        t1 = time.time()
        cpu_after = {"sim_node": group_cpu_s(sim.pid), "policy_node": group_cpu_s(pol.pid), "recorder": time.process_time()}
        fifo_threads = {"sim_node": group_fifo_threads(sim.pid), "policy_node": group_fifo_threads(pol.pid)}
        client.spin_for(0.2)
    finally:
        client.close()
        pol.stop()
        sim.stop()
    load_after = os.getloadavg()

    states = []
    for raw in raw_states:
        msg = deserialize_message(raw, state_type)
        tip = None  # joint_states: the tip is recomputed with the dominant-stiffness model (analyse)
        if state_type is RobotState:
            rot, ext = np.asarray(msg.rotation_rad), np.asarray(msg.extension_m)
            tip = np.array([msg.tip.position.x, msg.tip.position.y, msg.tip.position.z])  # the plant's own tip (any model)
        else:
            rot, ext = joints_from_joint_state(msg, tubes.n_tubes)
        states.append((stamp_to_s(msg.header.stamp), rot, ext, tip))
    commands = []
    for raw in raw_commands:
        msg = deserialize_message(raw, JointDelta)
        commands.append((stamp_to_s(msg.header.stamp), np.asarray(msg.rotation_delta_rad), np.asarray(msg.extension_delta_m)))
    if not commands:
        print(f"bench_control_loop: no commands (reach result: {result.message if result else None}); see {args.log_dir}", file=sys.stderr)
        return 1
    first, last = commands[0][0], commands[-1][0]
    window = (first + 0.5, last - 0.5) if last - first > 2.0 else (first, last)
    figures = analyse(states, commands, policy, tubes, goal_m, window)
    duration = t1 - t0
    total = len(commands)
    cpu_per_command_us = {k: (cpu_after[k] - cpu_before[k]) / max(total, 1) * 1e6 for k in cpu_before}
    report = {
        "tubes": args.tubes, "policy": policy_path, "rate_hz_setting": args.rate_hz, "seconds": args.seconds,
        "cpu_count": os.cpu_count(), "loadavg_before": load_before, "loadavg_after": load_after,
        "cpu_per_command_us": cpu_per_command_us, "cpu_share_of_one_core": {k: (cpu_after[k] - cpu_before[k]) / duration for k in cpu_before},
        "executor": args.executor, "state_topic": args.state_topic, "recorder_nice": args.recorder_nice,
        "realtime_priority": args.realtime_priority, "cpu_hogs": args.cpu_hogs,
        "fifo_threads_of_all": fifo_threads, "policy_params": extra, "sim_params": sim_extra, "display_messages_received": display_counts, **figures,
    }
    lat, pol_lat, gap = figures["latency_state_to_sim_ms"], figures["latency_state_to_command_stamp_ms"], figures["gap_ms"]
    print(f"closed loop sim_node rate_hz {args.rate_hz:g} <-> policy_node control_rate_hz {args.rate_hz:g} ({args.tubes}, {Path(policy_path).name}, executor {args.executor}, state on {args.state_topic}, "
          f"realtime_priority {args.realtime_priority}, {args.cpu_hogs} CPU hogs), {os.cpu_count()} CPUs, load average {load_before[0]:.2f} before / {load_after[0]:.2f} after")
    print(f"  achieved rate {figures['rate_hz']:.1f} Hz over {figures['commands']} commands "
          f"(gaps p50 {gap['p50']:.3f} / p99 {gap['p99']:.3f} / max {gap['max']:.3f} ms)")
    sg = figures["stale_gap_to_previous_command_ms"]
    print(f"  stale-state commands {figures['stale']}, unmatched {figures['unmatched']} of {figures['commands']}"
          + (f" (stale ones came {sg['p50']:.1f} ms (median) after the command before them)" if sg["n"] else ""))
    print(f"  latency state stamp -> command applied at sim_node: p50 {lat['p50']:.3f} / p90 {lat['p90']:.3f} / "
          f"p99 {lat['p99']:.3f} / max {lat['max']:.3f} ms ({lat['n']} commands checked)")
    print(f"  of which state stamp -> command stamp (policy side): p50 {pol_lat['p50']:.3f} / p90 {pol_lat['p90']:.3f} / p99 {pol_lat['p99']:.3f} ms")
    print(f"  CPU per command: policy_node {cpu_per_command_us['policy_node']:.0f} us, sim_node {cpu_per_command_us['sim_node']:.0f} us "
          f"(share of one core: {report['cpu_share_of_one_core']['policy_node']:.2f} / {report['cpu_share_of_one_core']['sim_node']:.2f}); "
          f"this recording process {report['cpu_share_of_one_core']['recorder']:.2f} of a core")
    print("  threads on SCHED_FIFO: " + ", ".join(f"{k} {f} of {n}" for k, (f, n) in fifo_threads.items()))
    if display_counts:
        print("  display messages received during the goal: " + ", ".join(f"{topic} {n}" for topic, n in display_counts.items()))
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
