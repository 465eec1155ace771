"""The main job: the shipped policy follows the paper's circle through the ROS graph.

Starts the installed ``sim_node`` and ``policy_node`` (what ``ros2 run ctr_sim sim_node`` and
``ros2 run ctr_policy policy_node`` start) as separate processes on a domain id of their own,
sends the circle of Table 3 (z = 125 mm for 3 tubes, 100 mm for 2) through the ``follow_path``
action, and prints the mean tracking error and, beside it, the settled error: the tip's distance
from the last waypoint after a ``reach_goal`` on it at the node's finest tolerance (1 um) for at most
``--settle-s`` seconds (what a user sees when the robot stops). policy_node runs ``--controller``,
default ``policy+fine`` (the best measured; ``--controller policy`` for the policy alone).
``--sim-param NAME=VALUE`` / ``--policy-param NAME=VALUE`` pass node parameters (a Cosserat plant,
``model=cosserat``; another robot than the policy's tubes, ``tubes=FILE``; measurement noise,
``tip_noise_m=0.0008``; a filter, ``hold_and_average_window=5``): the scores are then also given on the
true tip of each followed tip (sim_node's ``true_tip_pose`` of the same stamp; :class:`TrueTipLog`),
``true_*`` in ``result.json``; ``benchmarks/graph_ladder.py`` runs the sim-to-real ladder that way. Leaves in
``demo_output/``:

* ``circle_<tubes>.png``: desired (green) vs followed (red) path, as Fig. 7;
* ``bag/``: an MCAP bag (rosbag2 layout: ``bag_0.mcap`` + ``metadata.yaml``) of ``joint_states``,
  ``tip_pose``, ``joint_delta``, ``backbone``, ``tf``, ``robot_markers``, the policy's
  ``current_goal`` and ``current_path``, and the requested path (``demo/path``), recorded by
  ``ctr_policy.nodes.bag_recorder.BagRecorder`` from before the nodes start;
* ``sim_node.log``, ``policy_node.log`` and ``result.json`` (``outcome``: see below).

Outcome and exit status (:func:`outcome`), printed as the last line, after both nodes are stopped
(SIGINT, then SIGKILL):

* 0, ``within tolerance``: every waypoint was reached within ``--tolerance-mm``;
* 0, ``completed, some waypoints beyond tolerance``: the whole path was followed but the tip left
  some waypoints farther than the tolerance (follow_path then succeeds with ``result.success``
  false and names them; the tracking error is still the result); exit 3 instead with
  ``--require-tolerance``;
* 1, ``incomplete``: the path was not followed to the end (timeout, node failure).

A global ``--timeout-s`` bounds the whole run. Run through ``make demo`` or ``scripts/demo.sh``.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import signal
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper2", help="tube set of sim and policy (default paper2; tracking figures of every set in docs/learning.md)")
    parser.add_argument("--policy", default="", help="policy file (default: the shipped policy for --tubes)")
    parser.add_argument("--shape", default="circle", choices=("circle", "square", "triangle"))
    parser.add_argument("--points", type=int, default=100, help="waypoints of the shape")
    parser.add_argument("--out", default=str(ROOT / "demo_output"), help="output folder")
    parser.add_argument("--timeout-s", type=float, default=240.0, help="give up (and stop the nodes) after this long")
    parser.add_argument("--tolerance-mm", type=float, default=1.0, help="waypoint tolerance of follow_path (mm)")
    from ctr_policy.control.controllers import CONTROLLERS, DEFAULT_CONTROLLER

    parser.add_argument("--controller", choices=CONTROLLERS, default=DEFAULT_CONTROLLER,
                        help=f"policy_node's controller (default {DEFAULT_CONTROLLER}, the best measured); jacobian and fine "
                             "need no policy (a tube file before any training)")
    parser.add_argument("--settle-s", type=float, default=3.0, help="time allowed to settle on the last waypoint after the path (s)")
    parser.add_argument("--require-tolerance", action="store_true",
                        help="exit 3 when the path was completed but some waypoints were left beyond the tolerance")
    parser.add_argument("--sim-param", action="append", default=[], metavar="NAME=VALUE",
                        help="a sim_node parameter (YAML value), repeatable: model=cosserat, tip_noise_m=0.0008, "
                             "tubes=FILE (a plant other than the policy's tubes)")
    parser.add_argument("--policy-param", action="append", default=[], metavar="NAME=VALUE",
                        help="a policy_node parameter (YAML value), repeatable: hold_and_average_window=5")
    args = parser.parse_args()
    try:
        sim_params, policy_params = node_params(args.sim_param, "--sim-param"), node_params(args.policy_param, "--policy-param")
    except ValueError as exc:
        parser.error(str(exc))

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain_id = int(os.environ.get("ROS_DOMAIN_ID") or (os.getpid() % 100 + 1))
    from ctr_policy.deploy.policy_paths import default_policy_for
    from ctr_policy.testing.processes import NodeProcess
    from ctr_policy.control.trajectories import plot_tracking, shape_waypoints, tracking_stats_mm

    from ctr_policy.control.controllers import NEEDS_POLICY

    policy = (args.policy or str(default_policy_for(args.tubes))) if args.controller in NEEDS_POLICY else ""
    if policy and not Path(policy).exists():
        print(f"demo: policy {policy} not found; train one (python -m ctr_policy.train --tubes {args.tubes}) "
              f"and pass --policy PATH, or use --controller jacobian (no policy needed)", file=sys.stderr)
        return 2
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    bag_dir = out / "bag"
    if bag_dir.exists():
        shutil.rmtree(bag_dir)
    waypoints = shape_waypoints(args.shape, args.tubes, n_points=args.points)

    # A global deadline: SIGALRM raises in the main thread, and `finally` stops the children.
    def on_alarm(signum, frame):  # noqa: ARG001
        raise TimeoutError(f"demo did not finish within --timeout-s {args.timeout_s:g} s")

    signal.signal(signal.SIGALRM, on_alarm)
    signal.alarm(int(args.timeout_s))

    # SIGTERM/SIGHUP (a CI job's end, a closed terminal) run the `finally` below too; without
    # this the nodes, which run in sessions of their own, would be orphaned.
    def on_term(signum, frame):  # noqa: ARG001
        raise SystemExit(128 + signum)

    signal.signal(signal.SIGTERM, on_term)
    signal.signal(signal.SIGHUP, on_term)
    print(f"demo: ROS_DOMAIN_ID={domain_id}, tubes {args.tubes}, controller {args.controller}, policy {policy or '(none)'}", flush=True)
    from ctr_policy.nodes.graph_client import GraphClient

    # The recorder subscribes before the nodes start, so the bag holds the run from its first message.
    client = GraphClient("demo_policy", domain_id=domain_id)
    recorder, path_pub = start_recorder(client.node, bag_dir)
    truth = TrueTipLog(client.node)  # sim_node's ground truth, for the scores of a plant with measurement noise
    sim = NodeProcess("ctr_sim", "sim_node", {"tubes": args.tubes, **sim_params}, domain_id, out / "sim_node.log")
    # settle_s 0.1 as in ctr_bringup's policy.yaml: on a loaded machine sim_node can take over the node's default
    # 20 ms to apply a command, and the policy then sends more from the same state (the tip overshoots).
    pol = NodeProcess("ctr_policy", "policy_node", {"tubes": args.tubes, "settle_s": 0.1, "controller": args.controller,
                                                    **({"policy_path": policy} if policy else {}), **policy_params}, domain_id,
                      out / "policy_node.log")
    status, result = "not started", None
    try:
        if not wait_for_nodes(client, (sim, pol), 90.0):
            raise RuntimeError(f"policy_node did not come up; see {out / 'policy_node.log'}")
        # this client must hear sim_node's states before the path starts (a fast path can end before discovery
        # matches it, and then no followed tip's truth is heard)
        if not client.spin_until(truth.heard, 30.0):
            raise RuntimeError(f"no tip_pose / true_tip_pose from sim_node within 30 s; see {out / 'sim_node.log'}")
        print(f"demo: following a {args.shape} of {len(waypoints)} waypoints on z = {waypoints[0, 2] * 1e3:.0f} mm "
              f"(centre ({np.mean(waypoints[:, 0]) * 1e3:.1f}, {np.mean(waypoints[:, 1]) * 1e3:.1f}) mm)", flush=True)
        progress = {"last": 0.0}

        def feedback(fb):
            now = time.monotonic()
            if now - progress["last"] >= 2.0:
                progress["last"] = now
                print(f"  waypoint {fb.waypoint_index + 1:3d}/{len(waypoints)}: error {fb.error_m * 1e3:6.3f} mm", flush=True)

        started = time.monotonic()
        from ctr_sim.ros_common.ros_conversions import path_msg

        recorder.publish(path_pub, path_msg(client.node.get_clock().now().to_msg(), waypoints))
        status, result = client.follow(waypoints, tolerance_m=args.tolerance_mm * 1e-3, on_feedback=feedback,
                                       wait_s=max(10.0, args.timeout_s - 30.0))
        elapsed = time.monotonic() - started
        settled = true_settled = None
        if result is not None and len(result.followed_tips):
            # 1 um: the finest tolerance the node takes, so that the reach runs until the tip stops or --settle-s ends
            _, reach = client.reach(waypoints[len(result.followed_tips) - 1], tolerance_m=1e-6, timeout_s=args.settle_s,
                                    wait_s=args.settle_s + 10.0)
            settled = None if reach is None else float(reach.final_error_m)
            true_settled = truth.distance_m(waypoints[len(result.followed_tips) - 1])
        client.spin_for(0.3)  # the last state messages into the bag
    except (TimeoutError, RuntimeError) as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 1
    finally:
        signal.alarm(0)
        recorder.close()
        client.close()
        pol.stop()
        sim.stop()

    if result is None:
        print(f"demo: incomplete: follow_path {status} (exit 1)", file=sys.stderr)
        return 1
    followed = np.array([[p.x, p.y, p.z] for p in result.followed_tips]).reshape(-1, 3)
    errors = np.linalg.norm(followed - waypoints[: len(followed)], axis=1)
    stats = tracking_stats_mm(errors)
    # a tube file's stem, not its path: --tubes /path/to/set.yaml writes circle_set.png into the output folder
    tubes_name = Path(args.tubes).stem if args.tubes.endswith((".yaml", ".yml")) else args.tubes
    png = plot_tracking(waypoints, followed, out / f"{args.shape}_{tubes_name}.png",
                        f"{args.shape}, {args.tubes}, via ROS: mean {stats['mean_mm']:.2f} mm, std {stats['std_mm']:.2f} mm")
    code, verdict = outcome(status, len(waypoints), errors, args.tolerance_mm * 1e-3, args.require_tolerance)
    summary = {"outcome": verdict, "exit_status": code, "status": status, "message": result.message, "shape": args.shape, "tubes": args.tubes, "policy": policy,
               "controller": args.controller, "waypoints": len(waypoints), "followed": len(followed), "elapsed_s": elapsed, **stats,
               "settled_error_mm": None if settled is None else settled * 1e3,
               "sim_params": sim_params, "policy_params": policy_params,
               **truth.scores(waypoints[: len(followed)], followed, true_settled, args.tolerance_mm),
               "png": str(png), "bag": str(bag_dir), "bag_counts": dict(recorder.counts)}
    (out / "result.json").write_text(json.dumps(summary, indent=2))
    print(f"demo: follow_path {status}: {result.message}")
    print(f"demo: mean tracking error {stats['mean_mm']:.3f} mm (std {stats['std_mm']:.3f} mm, max {stats['max_mm']:.3f} mm) "
          f"over {len(followed)} waypoints in {elapsed:.1f} s; "
          + (f"settled error {settled * 1e3:.3f} mm on the last waypoint" if settled is not None else "settled error: not measured"))
    noisy = any(float(sim_params.get(name, 0.0) or 0.0) > 0.0 for name in ("tip_noise_m", "joint_noise_rad"))
    if noisy and summary.get("true_mean_mm") is not None:  # without noise the true tip is the measured one (result.json has both)
        print(f"demo: on the true tip (true_tip_pose): mean tracking error {summary['true_mean_mm']:.3f} mm "
              f"(max {summary['true_max_mm']:.3f} mm, {summary['true_within_tolerance']} of {len(followed)} within "
              f"{args.tolerance_mm:g} mm); settled error "
              + ("not measured" if summary["true_settled_error_mm"] is None else f"{summary['true_settled_error_mm']:.3f} mm"))
    print(f"demo: plot {png}")
    print(f"demo: bag {bag_dir} ({sum(recorder.counts.values())} messages: {dict(recorder.counts)})")
    print(f"demo: {verdict} (exit {code})")
    return code


def node_params(items: list[str], flag: str) -> dict:
    """``NAME=VALUE`` strings as a parameter dict (values read as YAML: 0.0008 a float, true a bool)."""
    import yaml

    params = {}
    for item in items:
        name, sep, value = item.partition("=")
        if not sep or not name.strip():
            raise ValueError(f"{flag}: expected NAME=VALUE, got {item!r}")
        params[name.strip()] = yaml.safe_load(value)
    return params


class TrueTipLog:
    """sim_node's ``true_tip_pose`` and measured ``tip_pose`` by stamp: the true tip of each followed tip.

    follow_path's result names, per waypoint, the measured tip policy_node left it at: one reading of
    ``tip_pose`` (also ``robot_state``'s, the same reading), found here by its exact coordinates; the
    ``true_tip_pose`` of the same stamp is where the robot really was.
    """

    def __init__(self, node):
        from geometry_msgs.msg import PoseStamped
        from rclpy.qos import QoSProfile

        self.latest_m = None
        self._true_by_stamp: dict[int, np.ndarray] = {}
        self._stamp_by_reading: dict[tuple, int] = {}
        # deep: every state of a fast loop is kept until this (busy) client takes it, or a followed tip's truth is missed
        node.create_subscription(PoseStamped, "true_tip_pose", self._on_true, QoSProfile(depth=10_000))
        node.create_subscription(PoseStamped, "tip_pose", self._on_measured, QoSProfile(depth=10_000))

    @staticmethod
    def _stamp_ns(msg) -> int:
        return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec

    def _on_true(self, msg) -> None:
        p = msg.pose.position
        self.latest_m = np.array([p.x, p.y, p.z])
        self._true_by_stamp[self._stamp_ns(msg)] = self.latest_m

    def _on_measured(self, msg) -> None:
        p = msg.pose.position
        self._stamp_by_reading[(p.x, p.y, p.z)] = self._stamp_ns(msg)

    def true_tip_of(self, reading_m) -> np.ndarray | None:
        """The true tip under the stamp of the measured ``reading_m`` (None: that reading was not heard)."""
        stamp = self._stamp_by_reading.get(tuple(float(v) for v in reading_m))
        return None if stamp is None else self._true_by_stamp.get(stamp)

    def heard(self) -> bool:
        """Whether a true and a measured tip have arrived (both subscriptions matched)."""
        return bool(self._true_by_stamp) and bool(self._stamp_by_reading)

    def distance_m(self, point_m) -> float | None:
        return None if self.latest_m is None else float(np.linalg.norm(self.latest_m - np.asarray(point_m)))

    def scores(self, waypoints_m: np.ndarray, followed_m: np.ndarray, settled_m: float | None, tolerance_mm: float) -> dict:
        """Tracking errors on the true tip (mm); None when a followed tip's truth was not heard."""
        tips = [self.true_tip_of(f) for f in followed_m]
        missing = sum(t is None for t in tips)
        if not len(tips) or missing:
            print(f"demo: the true tip of {missing} of {len(tips)} followed tips was not heard; no true-tip scores", file=sys.stderr)
            return {"true_mean_mm": None, "true_settled_error_mm": None, "true_tips_missing": missing}
        errors = np.linalg.norm(np.array(tips) - waypoints_m, axis=1) * 1e3
        return {"true_mean_mm": float(errors.mean()), "true_std_mm": float(errors.std()), "true_max_mm": float(errors.max()),
                "true_median_mm": float(np.median(errors)), "true_within_tolerance": int(np.sum(errors <= tolerance_mm)),
                "true_errors_mm": errors.tolist(), "true_settled_error_mm": None if settled_m is None else settled_m * 1e3}


def outcome(status: str, n_waypoints: int, errors_m, tolerance_m: float, require_tolerance: bool = False) -> tuple[int, str]:
    """Exit status and the sentence that says what happened (see the module docstring)."""
    errors = np.asarray(errors_m, dtype=float)
    if len(errors) < n_waypoints:
        return 1, f"incomplete: {len(errors)} of {n_waypoints} waypoints followed (follow_path {status})"
    beyond = errors > tolerance_m
    if not beyond.any():
        return 0, f"within tolerance: all {n_waypoints} waypoints reached within {tolerance_m * 1e3:.3g} mm"
    text = (f"completed, some waypoints beyond tolerance: all {n_waypoints} waypoints followed, {int(beyond.sum())} left "
            f"beyond {tolerance_m * 1e3:.3g} mm (worst {errors.max() * 1e3:.3f} mm; follow_path {status}, success false)")
    return (3 if require_tolerance else 0), text


RECORDED = {  # topic: type; typed, so the recorder subscribes before any publisher exists
    "/joint_states": "sensor_msgs/msg/JointState", "/tip_pose": "geometry_msgs/msg/PoseStamped",
    "/joint_delta": "ctr_interfaces/msg/JointDelta", "/backbone": "nav_msgs/msg/Path",
    "/tf": "tf2_msgs/msg/TFMessage", "/robot_markers": "visualization_msgs/msg/MarkerArray",
    "/current_goal": "geometry_msgs/msg/PointStamped", "/current_path": "nav_msgs/msg/Path",
}


def wait_for_nodes(client, processes, timeout_s: float) -> bool:
    """Wait for policy_node's follow_path server; a node that exits meanwhile (a policy file that
    does not load, a bad tube set) ends the wait at once with its own message."""
    client.wait_for_server("follow_path", 0.0)  # creates the action client
    server = client._action_clients["follow_path"]
    ready = client.spin_until(lambda: server.server_is_ready() or not all(p.running() for p in processes), timeout_s)
    for proc in processes:
        if not proc.running():
            lines = [line for line in proc.log_text().splitlines() if line.strip()]
            reason = next((line for line in reversed(lines) if "invalid configuration" in line), lines[-1] if lines else "(no output)")
            raise RuntimeError(f"{proc.name} exited with code {proc.process.returncode}: {reason[:2000]} (log: {proc.log_path})")
    return ready and server.server_is_ready()


def start_recorder(node, bag_dir: Path):
    """An MCAP recorder of the closed loop on ``node`` and the publisher of the requested path (``demo/path``)."""
    from nav_msgs.msg import Path as PathMsg
    from rclpy.qos import DurabilityPolicy, QoSProfile

    from ctr_policy.nodes.bag_recorder import BagRecorder, message_class
    from ctr_policy.bags import BagError

    topics = {}
    for topic, type_name in RECORDED.items():
        try:
            message_class(type_name)
            topics[topic] = type_name
        except BagError:
            print(f"demo: not recording {topic} ({type_name} is not installed)", file=sys.stderr)
    recorder = BagRecorder(node, bag_dir, topics)
    path_pub = node.create_publisher(PathMsg, "demo/path", QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    return recorder, path_pub


if __name__ == "__main__":
    sys.exit(main())
