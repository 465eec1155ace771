"""Evaluation on a fixed held-out goal set, and the ``ctr-evaluate`` command.

The held-out set is drawn from ``seed`` (start joints and goals both uniform over the valid
joint space, so every goal is reachable). Each goal gets one deterministic episode from its own
start joints. Two readings of success, both reported (figures in millimetres):

* ``success_rate`` / ``mean_error_mm``: the paper's episode end ("before a reset is initiated or
  the desired goal has been reached") and what ``policy_node``'s reach_goal action does: the
  episode stops, and the robot holds still, at the first step whose tip error is within the
  tolerance; the final error is the error at that stop (or after the last step).
* ``held_success_rate`` / ``held_mean_error_mm``: the policy keeps acting for every step of the
  episode and only the error after the last step counts (stricter: it must also stay).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Callable

import numpy as np

from ctr_sim.env import BatchedCtrReach, goal_errors_m


def held_out_env(tubes, goals: int, seed: int, step_preset: str, episode_steps: int | None) -> BatchedCtrReach:
    """A batched env holding the held-out start joints and goals of ``seed``."""
    env = BatchedCtrReach(tubes, num_envs=goals, step_preset=step_preset, max_episode_steps=episode_steps, seed=seed, full_reset=True)
    env.reset()
    return env


def evaluate_actions(
    act: Callable[[np.ndarray, np.ndarray], np.ndarray],
    tubes,
    goals: int = 500,
    seed: int = 20_201_000,
    tolerance_m: float = 1e-3,
    step_preset: str = "release",
    episode_steps: int | None = None,
) -> dict:
    """Run ``act(obs, goal)`` on the held-out set; success rate and final-error statistics (mm)."""
    stop_error_mm, steps_to_stop = rollout(act, held_out_env(tubes, goals, seed, step_preset, episode_steps), tolerance_m, stop_on_success=True)
    env = held_out_env(tubes, goals, seed, step_preset, episode_steps)
    held_error_mm, _ = rollout(act, env, tolerance_m, stop_on_success=False)
    reached = stop_error_mm <= tolerance_m * 1e3
    return {
        "success_rate": float(np.mean(reached)),
        "mean_error_mm": float(np.mean(stop_error_mm)),
        "std_error_mm": float(np.std(stop_error_mm)),
        "median_error_mm": float(np.median(stop_error_mm)),
        "p95_error_mm": float(np.percentile(stop_error_mm, 95)),
        "median_steps_to_goal": float(np.median(steps_to_stop[reached])) if reached.any() else float("nan"),
        "held_success_rate": float(np.mean(held_error_mm <= tolerance_m * 1e3)),
        "held_mean_error_mm": float(np.mean(held_error_mm)),
        "held_std_error_mm": float(np.std(held_error_mm)),
        "held_median_error_mm": float(np.median(held_error_mm)),
        "goals": int(goals),
        "tolerance_mm": float(tolerance_m * 1e3),
        "episode_steps": int(env.max_episode_steps),
        "step_preset": step_preset,
        "seed": int(seed),
    }


def rollout(act, env: BatchedCtrReach, tolerance_m: float, stop_on_success: bool, tip_path_m: list | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic episode of every held-out goal; final errors (mm) and steps taken.

    With ``tip_path_m`` (a list), the tip positions (m, (num_envs, 3)) before every step and after
    the last one are appended to it; the path ends early when every episode has stopped.
    """
    obs = env.observe()
    stopped = np.zeros(env.num_envs, dtype=bool)
    steps = np.full(env.num_envs, env.max_episode_steps)
    for t in range(env.max_episode_steps):
        if stop_on_success:
            newly = ~stopped & (goal_errors_m(env.tip_m, env.goal_m) <= tolerance_m)
            steps[newly] = t
            stopped |= newly
            if stopped.all():
                break
        if tip_path_m is not None:
            tip_path_m.append(env.tip_m.copy())
        action = act(obs["observation"], obs["desired_goal"])
        action[stopped] = 0.0  # a stopped episode: the robot holds still
        obs, *_ = env.step(action)
    if stop_on_success:
        newly = ~stopped & (goal_errors_m(env.tip_m, env.goal_m) <= tolerance_m)
        steps[newly] = env.max_episode_steps
    if tip_path_m is not None:
        tip_path_m.append(env.tip_m.copy())
    return goal_errors_m(env.tip_m, env.goal_m) * 1e3, steps


def main(argv=None) -> int:
    from ctr_policy.policy_io import PolicyFileError, load_policy
    from ctr_sim.tubes import TubeSetError, resolve_tubes, tubes_from_dict

    parser = argparse.ArgumentParser(description="Evaluate a saved policy on held-out goals; prints one JSON object last.")
    parser.add_argument("--policy", required=True, help="policy file (.pt) written by ctr-train")
    parser.add_argument("--tubes", default="", help="tube set (preset or YAML); default: the one stored in the policy")
    parser.add_argument("--goals", type=int, default=1000, help="number of held-out goals")
    parser.add_argument("--seed", type=int, default=20_201_000, help="seed of the held-out set")
    parser.add_argument("--tolerance-mm", type=float, default=1.0, help="success tolerance in mm")
    parser.add_argument("--episode-steps", type=int, default=0, help="steps per goal (0: as trained)")
    args = parser.parse_args(argv)
    try:
        policy = load_policy(args.policy)
        stored = tubes_from_dict(policy.tubes, source=f"policy {args.policy!r} field 'tubes'")
        tubes = resolve_tubes(args.tubes) if args.tubes else stored
    except (PolicyFileError, TubeSetError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if tubes.to_dict() != stored.to_dict():
        print(f"warning: evaluating on tubes {tubes.to_dict()} although the policy was trained on {stored.to_dict()}", file=sys.stderr)
    if tubes.n_tubes != policy.n_tubes:
        print(f"error: --tubes has {tubes.n_tubes} tubes but the policy controls {policy.n_tubes}", file=sys.stderr)
        return 2
    if args.goals < 1 or not args.tolerance_mm > 0:
        print("error: --goals must be >= 1 and --tolerance-mm > 0", file=sys.stderr)
        return 2
    result = evaluate_actions(
        policy.act,
        tubes,
        goals=args.goals,
        seed=args.seed,
        tolerance_m=args.tolerance_mm * 1e-3,
        step_preset=policy.env.get("step_preset", "release"),
        episode_steps=args.episode_steps or policy.env.get("episode_steps"),
    )
    result["policy"] = str(args.policy)
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
