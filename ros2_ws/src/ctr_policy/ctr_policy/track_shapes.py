"""Offline (ROS-free) trajectory following: Table 3 / Fig. 7 figures from a policy and the simulator.

Runs the same schedule as policy_node's ``follow_path`` (:class:`ctr_policy.controller.PathFollower`)
on :class:`ctr_sim.env.BatchedCtrReach`, starting from sim_node's default joints (all rotations
0, every tube half extended), one shape after another (each from that start). Prints a table of
the per-waypoint tracking errors (mean and std in mm, as Table 3), writes a Fig. 7-style PNG per
shape and a markdown table::

    python -m ctr_policy.track_shapes --policy ros2_ws/src/ctr_policy/policies/paper2.pt

writes to ``runs/track_shapes/`` (scratch, ignored by git); ``--out docs/figures/`` regenerates the
figures of docs/learning.md.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from ctr_policy.controller import PathFollower
from ctr_policy.trajectories import DEFAULT_POINTS, SHAPES, plot_tracking, shape_waypoints, tracking_stats_mm
from ctr_sim.command_validation import default_initial_joints
from ctr_sim.env import BatchedCtrReach


def track_offline(policy, tubes, waypoints_m: np.ndarray, tolerance_m: float = 1e-3, steps_per_waypoint: int = 10,
                  approach_steps: int = 300, start_joints=None) -> tuple[PathFollower, np.ndarray]:
    """Follow ``waypoints_m`` with ``policy`` in simulation; returns the follower and every tip (m)."""
    env = BatchedCtrReach(tubes, num_envs=1, step_preset=(policy.env or {}).get("step_preset", "release"))
    rotation, extension = start_joints if start_joints is not None else default_initial_joints(env.tubes)
    env.set_joints(rotation, extension)
    follower = PathFollower(waypoints_m, tolerance_m, steps_per_waypoint, approach_steps)
    tips = [env.tip_m[0].copy()]
    while True:
        follower.update(env.tip_m[0])
        if follower.done:
            break
        env.goal_m[0] = follower.goal_m
        obs = env.observe()
        env.apply_actions(policy.act(obs["observation"], obs["desired_goal"]))
        follower.count_step()
        tips.append(env.tip_m[0].copy())
    return follower, np.asarray(tips)


def markdown_table(rows: list[dict], title: str) -> str:
    lines = [f"### {title}", "", "| Shape | Mean (mm) | Std (mm) | Max (mm) | Waypoints | Reached within tolerance |",
             "|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['shape']} | {r['mean_mm']:.2f} | {r['std_mm']:.2f} | {r['max_mm']:.2f} | {r['waypoints']} | "
                     f"{r['reached']}/{r['waypoints']} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    from ctr_policy.policy_io import PolicyFileError, load_policy
    from ctr_policy.policy_paths import default_policy_for
    from ctr_sim.tubes import TubeSetError, resolve_tubes, tubes_from_dict

    parser = argparse.ArgumentParser(description="Follow circle, square and triangle offline; Table 3-like errors and Fig. 7-like plots.")
    parser.add_argument("--policy", default="", help="policy file (default: the shipped policy for --tubes)")
    parser.add_argument("--tubes", default="", help="tube set (default: the policy's; 'paper3' when neither is given)")
    parser.add_argument("--shapes", nargs="+", choices=SHAPES, default=list(SHAPES))
    parser.add_argument("--points", type=int, default=DEFAULT_POINTS, help="waypoints per shape")
    parser.add_argument("--z-mm", type=float, default=None, help="z-plane in mm (default: the paper's)")
    parser.add_argument("--tolerance-mm", type=float, default=1.0, help="waypoint tolerance in mm")
    parser.add_argument("--steps-per-waypoint", type=int, default=10, help="commands per waypoint before moving on")
    parser.add_argument("--approach-steps", type=int, default=300, help="commands allowed to reach the first waypoint")
    parser.add_argument("--out", default="runs/track_shapes", help="folder for the PNGs and the markdown table (default: a scratch folder; docs/figures to regenerate the docs)")
    args = parser.parse_args(argv)
    try:
        path = args.policy or str(default_policy_for(args.tubes or "paper3"))
        policy = load_policy(path)
        stored = tubes_from_dict(policy.tubes, source=f"policy {path!r}")
        tubes = resolve_tubes(args.tubes) if args.tubes else stored
    except (PolicyFileError, TubeSetError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if tubes.to_dict() != stored.to_dict():
        print(f"error: --tubes differs from the tube set the policy was trained on ({path})", file=sys.stderr)
        return 2
    label = args.tubes or f"paper{tubes.n_tubes}"
    out = Path(args.out)
    rows = []
    print(f"{'shape':9s} {'mean (mm)':>10s} {'std (mm)':>9s} {'max (mm)':>9s} {'reached':>9s}")
    for shape in args.shapes:
        waypoints = shape_waypoints(shape, tubes, z_m=None if args.z_mm is None else args.z_mm * 1e-3, n_points=args.points)
        follower, _ = track_offline(policy, tubes, waypoints, args.tolerance_mm * 1e-3, args.steps_per_waypoint, args.approach_steps)
        stats = tracking_stats_mm(follower.errors_m)
        reached = int(np.sum(np.asarray(follower.errors_m) <= args.tolerance_mm * 1e-3))
        rows.append({"shape": shape, **stats, "reached": reached, "z_mm": float(waypoints[0, 2] * 1e3)})
        png = plot_tracking(waypoints, np.asarray(follower.followed_m), out / f"tracking_{label}_{shape}.png",
                            f"{shape}, {label}, z = {waypoints[0, 2] * 1e3:.0f} mm: mean {stats['mean_mm']:.2f} mm, std {stats['std_mm']:.2f} mm")
        print(f"{shape:9s} {stats['mean_mm']:10.3f} {stats['std_mm']:9.3f} {stats['max_mm']:9.3f} {reached:4d}/{stats['waypoints']:<4d}  {png}")
    title = (f"{label}, z = {rows[0]['z_mm']:.0f} mm, {args.points} waypoints, tolerance {args.tolerance_mm:g} mm, "
             f"<= {args.steps_per_waypoint} commands per waypoint")
    table = markdown_table(rows, title)
    command = " ".join(argv if argv is not None else sys.argv[1:])
    (out / f"tracking_{label}.md").write_text(table + f"\nPolicy: `{path}`. Command: `python -m ctr_policy.track_shapes {command}`\n")
    (out / f"tracking_{label}.json").write_text(json.dumps({"policy": path, "rows": rows}, indent=2))
    print(f"table: {out / f'tracking_{label}.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
