"""The main job: the shipped policy follows the paper's circle through the ROS graph.

Starts the installed ``sim_node`` and ``policy_node`` (what ``ros2 run ctr_sim sim_node`` and
``ros2 run ctr_policy policy_node`` start) as separate processes on a domain id of their own,
sends the circle of Table 3 (z = 125 mm for 3 tubes, 100 mm for 2) through the ``follow_path``
action, and prints the mean tracking error. Leaves in ``demo_output/``:

* ``circle_<tubes>.png``: desired (green) vs followed (red) path, as Fig. 7;
* ``bag/``: an MCAP bag (rosbag2 layout: ``bag_0.mcap`` + ``metadata.yaml``) of ``joint_states``,
  ``tip_pose`` and ``joint_delta``, recorded by ``ctr_policy.bag_recorder.BagRecorder``;
* ``sim_node.log``, ``policy_node.log`` and ``result.json``.

Exits 0 when the path was followed, after stopping both nodes (SIGINT, then SIGKILL); a global
``--timeout-s`` bounds the whole run. Run through ``make demo`` or ``scripts/demo.sh``.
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
    args = parser.parse_args()

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    domain_id = int(os.environ.get("ROS_DOMAIN_ID") or (os.getpid() % 100 + 1))
    from ctr_policy.policy_paths import default_policy_for
    from ctr_policy.processes import NodeProcess
    from ctr_policy.trajectories import plot_tracking, shape_waypoints, tracking_stats_mm

    policy = args.policy or str(default_policy_for(args.tubes))
    if not Path(policy).exists():
        print(f"demo: policy {policy} not found; train one (python -m ctr_policy.train --tubes {args.tubes}) "
              f"and pass --policy PATH", file=sys.stderr)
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
    print(f"demo: ROS_DOMAIN_ID={domain_id}, tubes {args.tubes}, policy {policy}", flush=True)
    sim = NodeProcess("ctr_sim", "sim_node", {"tubes": args.tubes}, domain_id, out / "sim_node.log")
    pol = NodeProcess("ctr_policy", "policy_node", {"tubes": args.tubes, "policy_path": policy}, domain_id, out / "policy_node.log")
    client = recorder = None
    status, result = "not started", None
    try:
        from ctr_policy.cli import GraphClient

        client = GraphClient("demo_policy", domain_id=domain_id)
        recorder = start_recorder(client.node, bag_dir)
        if not wait_for_nodes(client, (sim, pol), 90.0):
            raise RuntimeError(f"policy_node did not come up; see {out / 'policy_node.log'}")
        print(f"demo: following a {args.shape} of {len(waypoints)} waypoints on z = {waypoints[0, 2] * 1e3:.0f} mm "
              f"(centre ({np.mean(waypoints[:, 0]) * 1e3:.1f}, {np.mean(waypoints[:, 1]) * 1e3:.1f}) mm)", flush=True)
        progress = {"last": 0.0}

        def feedback(fb):
            now = time.monotonic()
            if now - progress["last"] >= 2.0:
                progress["last"] = now
                print(f"  waypoint {fb.waypoint_index + 1:3d}/{len(waypoints)}: error {fb.error_m * 1e3:6.3f} mm", flush=True)

        started = time.monotonic()
        status, result = client.follow(waypoints, on_feedback=feedback, wait_s=max(10.0, args.timeout_s - 30.0))
        elapsed = time.monotonic() - started
        client.spin_for(0.3)  # the last state messages into the bag
    except (TimeoutError, RuntimeError) as exc:
        print(f"demo: {exc}", file=sys.stderr)
        return 1
    finally:
        signal.alarm(0)
        if recorder is not None:
            recorder.close()
        if client is not None:
            client.close()
        pol.stop()
        sim.stop()

    if result is None:
        print(f"demo: follow_path {status}", file=sys.stderr)
        return 1
    followed = np.array([[p.x, p.y, p.z] for p in result.followed_tips]).reshape(-1, 3)
    errors = np.linalg.norm(followed - waypoints[: len(followed)], axis=1)
    stats = tracking_stats_mm(errors)
    png = plot_tracking(waypoints, followed, out / f"{args.shape}_{args.tubes}.png",
                        f"{args.shape}, {args.tubes}, via ROS: mean {stats['mean_mm']:.2f} mm, std {stats['std_mm']:.2f} mm")
    summary = {"status": status, "message": result.message, "shape": args.shape, "tubes": args.tubes, "policy": policy,
               "waypoints": len(waypoints), "followed": len(followed), "elapsed_s": elapsed, **stats,
               "png": str(png), "bag": str(bag_dir) if recorder is not None else None,
               "bag_counts": dict(recorder.counts) if recorder is not None else None}
    (out / "result.json").write_text(json.dumps(summary, indent=2))
    print(f"demo: {status}: {result.message}")
    print(f"demo: mean tracking error {stats['mean_mm']:.3f} mm (std {stats['std_mm']:.3f} mm, max {stats['max_mm']:.3f} mm) "
          f"over {len(followed)} waypoints in {elapsed:.1f} s")
    print(f"demo: plot {png}")
    if recorder is not None:
        print(f"demo: bag {bag_dir} ({sum(recorder.counts.values())} messages: {dict(recorder.counts)})")
    return 0 if len(followed) == len(waypoints) else 1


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
    """An MCAP recorder of the closed loop on ``node``, or None when bag support is missing."""
    try:
        from ctr_policy.bag_recorder import BagRecorder
    except ImportError as exc:  # HOOK: bag recording needs ctr_policy.bag_recorder (the trainer issue)
        print(f"demo: no bag recorded (ctr_policy.bag_recorder unavailable: {exc})", file=sys.stderr)
        return None
    return BagRecorder(node, bag_dir, ["/joint_states", "/tip_pose", "/joint_delta"])


if __name__ == "__main__":
    sys.exit(main())
