"""Would smaller steps near the goal rescue a policy's misses? Evaluation-time damping only.

    python benchmarks/near_goal_action_damping.py --policy docs/results/budget100k/cells/paper2-type4-exponential-seed2-c487f602/policy.pt

The held-out evaluation's episode (``ctr_policy.evaluation.rollout.rollout``, stop at the first
step within the tolerance) with the policy's action scaled on the way out, each variant on the
same goals:
* ``plain``: as trained;
* ``scaled r0``: times max(0.2, min(1, d / r0)), d the tip-goal distance (m), for r0 = 2, 3, 5 mm;
* ``halve on cycle``: halved, cumulatively, each time the tip is back within 1 um of where it was
  two steps before after moving in between (the two-step cycle of ``failure_breakdown.py``).
Prints the share of goals reached at the tolerance for each. Nothing here is a shipped controller.
"""

from __future__ import annotations

import argparse

import numpy as np

from failure_breakdown import CYCLE_RETURN_UM, CYCLE_STEP_MM  # the two-step cycle as failure_breakdown.py counts it (same folder)

from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.rollout import held_out_env, rollout
from ctr_sim.tubes import tubes_from_dict

CYCLE_RETURN_M = CYCLE_RETURN_UM * 1e-6
CYCLE_STEP_M = CYCLE_STEP_MM * 1e-3


def scaled(act, r0_m: float):
    def wrapped(obs, goal):
        distance_m = np.linalg.norm(obs[:, -3:] - goal, axis=-1)  # the tip is the last 3 of the observation
        return act(obs, goal) * np.clip(distance_m / r0_m, 0.2, 1.0)[:, None]
    return wrapped


def halved_on_cycle(act, goals: int):
    tips: list[np.ndarray] = []
    gain = np.ones(goals)

    def wrapped(obs, goal):
        tip = obs[:, -3:].astype(float)
        if len(tips) >= 2:
            back = np.linalg.norm(tip - tips[-2], axis=-1) < CYCLE_RETURN_M
            moved = np.linalg.norm(tip - tips[-1], axis=-1) > CYCLE_STEP_M
            gain[back & moved] *= 0.5
        tips.append(tip)
        return act(obs, goal) * gain[:, None]
    return wrapped


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--policy", required=True)
    parser.add_argument("--goals", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--tolerance-mm", type=float, default=1.0)
    args = parser.parse_args(argv)
    policy = load_policy(args.policy)
    tubes = tubes_from_dict(policy.tubes)
    variants = {"plain": lambda: policy.act}
    variants |= {f"scaled r0 {r0_mm:g} mm": (lambda r0_mm=r0_mm: scaled(policy.act, r0_mm * 1e-3)) for r0_mm in (2.0, 3.0, 5.0)}
    variants["halve on cycle"] = lambda: halved_on_cycle(policy.act, args.goals)
    result = {}
    for name, make in variants.items():
        env = held_out_env(tubes, args.goals, args.seed, policy.env.get("step_preset", "release"), policy.env.get("episode_steps"))
        error_mm, _ = rollout(make(), env, args.tolerance_mm * 1e-3, stop_on_success=True)
        result[name] = float(np.mean(error_mm <= args.tolerance_mm))
        print(f"{name}: reached {result[name]:.1%} ({args.goals} goals of seed {args.seed}, {args.tolerance_mm:g} mm)")
    return result


if __name__ == "__main__":
    main()
