"""Offline (ROS-free) trajectory following: Table 3 / Fig. 7 figures from a policy and the simulator.

Runs the same schedule as policy_node's ``follow_path`` (:class:`ctr_policy.control.controller.PathFollower`)
on :class:`ctr_sim.envs.env.BatchedCtrReach`, starting from sim_node's default joints (all rotations
0, every tube half extended), one shape after another (each from that start). Prints a table of
the per-waypoint tracking errors (mean and std in mm, as Table 3), writes a Fig. 7-style PNG per
shape and a markdown table (waypoints reached within ``--tolerance-mm``, the error settled on the
last waypoint after ``--settle-steps`` more commands, and the distance of every tip to the path
from the first waypoint on). ``--controller jacobian`` or ``policy+fine`` follows with another
controller (:mod:`ctr_policy.control.controllers`)::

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

from ctr_policy.control.controller import PathFollower
from ctr_policy.control.trajectories import DEFAULT_POINTS, SHAPES, distance_to_path_m, plot_tracking, shape_waypoints, tracking_stats_mm
from ctr_sim.core.kinematics import default_initial_joints
from ctr_sim.envs.env import BatchedCtrReach


def track_offline(policy, tubes, waypoints_m: np.ndarray, tolerance_m: float = 1e-3, steps_per_waypoint: int = 10,
                  approach_steps: int = 300, start_joints=None, controller=None, settle_steps: int = 0) -> tuple[PathFollower, np.ndarray]:
    """Follow ``waypoints_m`` with ``policy`` in simulation; returns the follower and every tip (m).

    ``controller`` (an object with ``act(obs, goal)``, e.g. from :func:`ctr_policy.control.controllers.make_controller`)
    computes the actions instead of the policy; the policy (may be None then) only gives the step
    preset. ``settle_steps`` more commands on the last waypoint after the path ends (the tips of
    these steps are appended too; the settled error is the error after them).
    """
    preset = (getattr(policy, "env", None) or {}).get("step_preset", "release")
    actor = controller if controller is not None else policy
    env = BatchedCtrReach(tubes, num_envs=1, step_preset=preset)
    rotation, extension = start_joints if start_joints is not None else default_initial_joints(env.tubes)
    env.set_joints(rotation, extension)
    if hasattr(actor, "reset"):
        actor.reset(1)
    follower = PathFollower(waypoints_m, tolerance_m, steps_per_waypoint, approach_steps)
    tips = [env.tip_m[0].copy()]
    while True:
        follower.update(env.tip_m[0])
        if follower.done:
            break
        env.goal_m[0] = follower.goal_m
        obs = env.observe()
        env.apply_actions(actor.act(obs["observation"], obs["desired_goal"]))
        follower.count_step()
        tips.append(env.tip_m[0].copy())
    env.goal_m[0] = follower.goal_m
    for _ in range(settle_steps):
        obs = env.observe()
        env.apply_actions(actor.act(obs["observation"], obs["desired_goal"]))
        tips.append(env.tip_m[0].copy())
    return follower, np.asarray(tips)


def path_metrics_mm(follower: PathFollower, tips_m: np.ndarray, waypoints_m: np.ndarray, tolerance_m: float, settle_steps: int) -> dict:
    """Waypoints reached (within ``tolerance_m`` and within 1 mm), the settled error on the last waypoint and the tip's distance to the path (mm).

    The distance to the path is taken over every tip from the moment the first waypoint was left
    to the end of the path (the approach from the start pose is not part of the path).
    """
    errors = np.asarray(follower.errors_m)
    end = len(tips_m) - settle_steps
    first = np.flatnonzero(np.all(tips_m[:end] == follower.followed_m[0], axis=1))[0] if follower.followed_m else 0
    distance = distance_to_path_m(tips_m[first:end], waypoints_m) * 1e3
    return {
        "reached": int(np.sum(errors <= tolerance_m)),
        "within_1mm": int(np.sum(errors <= 1e-3)),
        "settled_error_mm": float(np.linalg.norm(tips_m[-1] - follower.waypoints_m[-1]) * 1e3),
        "path_distance_mean_mm": float(distance.mean()),
        "path_distance_max_mm": float(distance.max()),
    }


def markdown_table(rows: list[dict], title: str) -> str:
    lines = [f"### {title}", "", "| Shape | Mean (mm) | Std (mm) | Max (mm) | Waypoints | Reached within tolerance | Settled on the last (mm) "
             "| Within 1 mm | Tip to path: mean / max (mm) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['shape']} | {r['mean_mm']:.2f} | {r['std_mm']:.2f} | {r['max_mm']:.2f} | {r['waypoints']} | "
                     f"{r['reached']}/{r['waypoints']} | {r['settled_error_mm']:.3f} | {r['within_1mm']}/{r['waypoints']} | {r['path_distance_mean_mm']:.2f} / {r['path_distance_max_mm']:.2f} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    from ctr_policy.deploy.policy_io import PolicyFileError, load_policy
    from ctr_policy.deploy.policy_paths import default_policy_for
    from ctr_sim.core.tubes import TubeSetError, resolve_tubes, tubes_from_dict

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
    from ctr_policy.control.controllers import DEFAULT_CONTROLLER

    parser.add_argument("--controller", choices=("policy", "jacobian", "policy+fine"), default=DEFAULT_CONTROLLER,
                        help=f"what follows the path (ctr_policy.control.controllers; default {DEFAULT_CONTROLLER}, the best measured); "
                             "files get a suffix for other than policy")
    parser.add_argument("--settle-steps", type=int, default=50, help="commands on the last waypoint after the path (settled error)")
    args = parser.parse_args(argv)
    try:
        path = args.policy or str(default_policy_for(args.tubes or "paper3"))
        policy = load_policy(path)
        stored = tubes_from_dict(policy.tubes, source=f"policy {path!r}")
        tubes = resolve_tubes(args.tubes) if args.tubes else stored
    except (PolicyFileError, TubeSetError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if tubes.kinematic_dict() != stored.kinematic_dict():
        print(f"error: --tubes differs from the tube set the policy was trained on ({path})", file=sys.stderr)
        return 2
    from ctr_policy.control.controllers import make_controller
    from ctr_sim.core.limits import StepLimits

    controller = make_controller(args.controller, tubes, StepLimits.preset((policy.env or {}).get("step_preset", "release")), policy)
    label = (args.tubes or f"paper{tubes.n_tubes}") + ("" if args.controller == "policy" else "_" + args.controller.replace("+", "_"))
    out = Path(args.out)
    rows = []
    print(f"{'shape':9s} {'mean (mm)':>10s} {'std (mm)':>9s} {'max (mm)':>9s} {'reached':>9s}")
    for shape in args.shapes:
        waypoints = shape_waypoints(shape, tubes, z_m=None if args.z_mm is None else args.z_mm * 1e-3, n_points=args.points)
        follower, tips = track_offline(policy, tubes, waypoints, args.tolerance_mm * 1e-3, args.steps_per_waypoint, args.approach_steps,
                                       controller=controller, settle_steps=args.settle_steps)
        stats = tracking_stats_mm(follower.errors_m)
        metrics = path_metrics_mm(follower, tips, waypoints, args.tolerance_mm * 1e-3, args.settle_steps)
        reached = metrics["reached"]
        rows.append({"shape": shape, **stats, **metrics, "z_mm": float(waypoints[0, 2] * 1e3)})
        png = plot_tracking(waypoints, np.asarray(follower.followed_m), out / f"tracking_{label}_{shape}.png",
                            f"{shape}, {label}, z = {waypoints[0, 2] * 1e3:.0f} mm: mean {stats['mean_mm']:.2f} mm, std {stats['std_mm']:.2f} mm")
        print(f"{shape:9s} {stats['mean_mm']:10.3f} {stats['std_mm']:9.3f} {stats['max_mm']:9.3f} {reached:4d}/{stats['waypoints']:<4d}  {png}")
    title = (f"{label}, z = {rows[0]['z_mm']:.0f} mm, {args.points} waypoints, tolerance {args.tolerance_mm:g} mm, "
             f"<= {args.steps_per_waypoint} commands per waypoint, controller {args.controller}, settled after {args.settle_steps} more commands")
    table = markdown_table(rows, title)
    command = " ".join(argv if argv is not None else sys.argv[1:])
    (out / f"tracking_{label}.md").write_text(table + f"\nPolicy: `{path}`. Command: `python -m ctr_policy.track_shapes {command}`\n")
    (out / f"tracking_{label}.json").write_text(json.dumps({"policy": path, "controller": args.controller, "rows": rows}, indent=2))
    print(f"table: {out / f'tracking_{label}.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
