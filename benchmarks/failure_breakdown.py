"""Where a saved policy's mean final error comes from: the far tail, stuck and still-moving goals.

    python benchmarks/failure_breakdown.py --policy ros2_ws/src/ctr_policy/policies/paper2.pt [--goals 1000] [--seed 7] [--episode-steps 0] [--plot out.png]

Runs the evaluation's episode (``ctr_policy.evaluation.rollout.rollout``: the episode stops at the first
step within the tolerance) on the held-out set and prints, in millimetres,
* the mean final error, the share of it owed to goals ending more than 10 mm off, and the mean of
  the others;
* the start-to-goal distance of the far goals against all goals;
* of the goals not reached, how many are stuck (the tip moved less than 1 mm over the last 50
  steps), how many of those in a two-step cycle (each step undoes the one before: the policy jumps
  over the goal and back), and how many were still moving when the episode ended;
* the distribution of the steps the policy needed to reach its goals (to choose episode lengths);
* how fast it moves far from the goal: the mean |action| of each joint (Eq. 7 order, a fraction
  of the step limit) over the steps taken more than 30 mm from the goal;
* with ``--plot``, a PNG: the histogram of those steps, and the final errors against start distance.
"""

from __future__ import annotations

import argparse
import json

import numpy as np

from ctr_policy.evaluation.rollout import held_out_env, rollout
from ctr_policy.deploy.policy_io import load_policy
from ctr_sim.core.mdp import goal_errors_m
from ctr_sim.core.tubes import tubes_from_dict

FAR_MM = 10.0
STUCK_WINDOW_STEPS = 50
STUCK_MOTION_MM = 1.0
FAR_FROM_GOAL_M = 0.03
CYCLE_RETURN_UM = 1.0
CYCLE_STEP_MM = 0.1


def recording_far_actions(act, far_actions: list):
    """``act`` that also appends |action| of the rows more than FAR_FROM_GOAL_M from their goal."""
    def wrapped(obs, goal):
        action = act(obs, goal)
        far = np.linalg.norm(obs[:, -3:] - goal, axis=-1) > FAR_FROM_GOAL_M  # the tip is the last 3 of the observation
        far_actions.append(np.abs(action[far]))
        return action
    return wrapped


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", required=True)
    parser.add_argument("--goals", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--tolerance-mm", type=float, default=1.0)
    parser.add_argument("--episode-steps", type=int, default=0, help="0: as trained")
    parser.add_argument("--plot", default="", help="write the steps histogram and error scatter to this PNG")
    args = parser.parse_args(argv)
    policy = load_policy(args.policy)
    tubes = tubes_from_dict(policy.tubes)
    env = held_out_env(tubes, args.goals, args.seed, policy.env.get("step_preset", "release"), args.episode_steps or policy.env.get("episode_steps"))
    start_mm = goal_errors_m(env.tip_m, env.goal_m) * 1e3
    tip_path_m: list = []
    far_actions: list = []
    error_mm, steps = rollout(recording_far_actions(policy.act, far_actions), env, args.tolerance_mm * 1e-3, stop_on_success=True, tip_path_m=tip_path_m)
    reached = error_mm <= args.tolerance_mm  # as evaluate_actions reads success
    far = error_mm > FAR_MM
    window = min(STUCK_WINDOW_STEPS, len(tip_path_m) - 1)  # the path is shorter when every goal was reached early
    moved_mm = np.linalg.norm(tip_path_m[-1] - tip_path_m[-1 - window], axis=-1) * 1e3
    stuck = ~reached & (moved_mm < STUCK_MOTION_MM)
    # a period-2 cycle: the tip is back where it was two steps before, but moved in between (the
    # policy jumps over the goal and back, each step undoing the one before)
    if len(tip_path_m) >= 3:
        back_um = np.linalg.norm(tip_path_m[-1] - tip_path_m[-3], axis=-1) * 1e6
        between_mm = np.linalg.norm(tip_path_m[-1] - tip_path_m[-2], axis=-1) * 1e3
        cycling = stuck & (back_um < CYCLE_RETURN_UM) & (between_mm > CYCLE_STEP_MM)
    else:
        cycling = np.zeros_like(stuck)
    result = {
        "policy": args.policy, "goals": args.goals, "seed": args.seed, "episode_steps": int(env.max_episode_steps),
        "reached": float(reached.mean()), "mean_error_mm": float(error_mm.mean()),
        "far_goals": int(far.sum()), "far_share_of_mean_mm": float(error_mm[far].sum() / args.goals),
        "mean_error_others_mm": float(error_mm[~far].mean()),
        "start_distance_median_mm": {"far": float(np.median(start_mm[far])) if far.any() else None, "all": float(np.median(start_mm))},
        "not_reached": int((~reached).sum()), "stuck": int(stuck.sum()), "stuck_in_a_two_step_cycle": int(cycling.sum()),
        "still_moving": int((~reached & ~stuck).sum()),
        "stuck_error_median_mm": float(np.median(error_mm[stuck])) if stuck.any() else None,
        "mean_abs_action_far_from_goal": [round(float(v), 3) for v in np.concatenate(far_actions).mean(0)] if sum(map(len, far_actions)) else None,
        "steps_to_goal": {q: float(np.percentile(steps[reached], int(q[1:]))) for q in ("p50", "p90", "p95", "p99")} | {"max": int(steps[reached].max())},
    }
    print(f"{args.policy}: {args.goals} goals of seed {args.seed}, {env.max_episode_steps}-step episodes")
    print(f"  reached {result['reached']:.1%}, mean final error {result['mean_error_mm']:.2f} mm")
    print(f"  {result['far_goals']} goals end > {FAR_MM:.0f} mm off and add {result['far_share_of_mean_mm']:.2f} mm to the mean; the others average {result['mean_error_others_mm']:.2f} mm")
    far_start = result["start_distance_median_mm"]["far"]
    print(f"  start-to-goal distance, median: far goals {'-' if far_start is None else round(far_start)} mm, all goals {result['start_distance_median_mm']['all']:.0f} mm")
    print(f"  not reached {result['not_reached']}: stuck (tip moved < {STUCK_MOTION_MM:.0f} mm over the last {window} steps) {result['stuck']}"
          f" (of which in a two-step cycle, back within {CYCLE_RETURN_UM:.0f} um of where it was two steps before: {result['stuck_in_a_two_step_cycle']}),"
          f" still moving {result['still_moving']}")
    print(f"  steps to goal of the reached: {result['steps_to_goal']}")
    print(f"  mean |action| per joint (fraction of the step limit) while > {FAR_FROM_GOAL_M * 1e3:.0f} mm from the goal: {result['mean_abs_action_far_from_goal']}")
    print(json.dumps(result))
    if args.plot:
        plot(args.plot, result, steps[reached], start_mm, error_mm, stuck, reached, args.tolerance_mm)
    return result


def plot(path: str, result: dict, steps_reached: np.ndarray, start_mm, error_mm, stuck, reached, tolerance_mm: float) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 4), dpi=110)
    left.hist(steps_reached, bins=np.arange(0, result["episode_steps"] + 6, 5), color="tab:blue")
    left.axvline(result["episode_steps"], color="k", ls="--", label=f"episode limit ({result['episode_steps']} steps)")
    left.set_xlabel("steps to reach the goal (within 1 mm)")
    left.set_ylabel("goals")
    left.legend(fontsize=8)
    moving = ~reached & ~stuck
    for mask, style, label in ((reached, dict(s=4, color="tab:green"), "reached"), (stuck, dict(s=18, color="tab:red", marker="x"), "stuck"),
                               (moving, dict(s=18, color="tab:orange", marker="^"), "still moving at the end")):
        right.scatter(start_mm[mask], error_mm[mask], label=f"{label} ({int(mask.sum())})", **style)
    right.axhline(tolerance_mm, color="k", ls="--", lw=0.8)
    right.set_yscale("log")
    right.set_xlabel("start-to-goal distance (mm)")
    right.set_ylabel("final error (mm)")
    right.legend(fontsize=8)
    fig.suptitle(f"{result['policy']}: {result['reached']:.1%} reached, mean {result['mean_error_mm']:.2f} mm ({result['goals']} goals, seed {result['seed']})", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    main()
