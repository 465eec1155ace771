"""Distribution of joint-space steps needed to reach a uniformly drawn goal, per step preset.

For each tube set and preset, the robot starts at joints drawn uniformly from the valid joint
space and the goal is the tip of another uniform draw (as the environment samples them). The
steps needed moving every joint at its per-step limit towards the goal joints is
max_i max(|d alpha_i| / 5 deg, |d beta_i| / extension step): a lower bound for reaching that
joint configuration (the goal may also be reachable through other, closer joints).
Usage: python benchmarks/env_steps_needed.py [--samples 100000]
"""

import argparse

import numpy as np

from ctr_sim.envs.env import BatchedCtrReach

from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS
from ctr_sim.core.kinematics import sample_joints


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    print("| preset | extension step | tubes | median | p90 | p95 | p99 | max | default episode | share within episode |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for preset in ("release", "paper"):
        for n in (2, 3, 4):
            env = BatchedCtrReach(n, num_envs=args.samples, step_preset=preset, seed=args.seed)
            env.reset()
            alpha, beta = sample_joints(env.tubes, env.np_random, args.samples)
            steps = env.steps_needed_joint_space(alpha, beta)
            p = np.percentile(steps, [50, 90, 95, 99, 100])
            t = DEFAULT_EPISODE_STEPS[preset]
            print(f"| {preset} | {env.limits.extension_m * 1e3:g} mm | {n} | {p[0]:.0f} | {p[1]:.0f} | {p[2]:.0f} | {p[3]:.0f} | {p[4]:.0f} | {t} | {np.mean(steps <= t) * 100:.1f} % |")


if __name__ == "__main__":
    main()
