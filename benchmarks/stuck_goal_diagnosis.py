"""Why held-out goals fail: where the robot stops, and what the critic believes there.

    python benchmarks/stuck_goal_diagnosis.py --run runs/<run folder> [--goals 1000] [--seed 7]

Loads ``<run>/checkpoint.pt`` (written by ``python -m ctr_policy.train``: actor, critic,
normalisation), runs the deterministic policy for one episode on each held-out goal and, for the
goals never reached within 1 mm, prints
* how many end with an extension at a binding constraint of Eqs. 4-5 (window coordinate +-1),
* how saturated the actor's tanh output is (largest |pre-activation|),
* the critic's value Q(s, mu(s)) at the final state, against the best value of 400 other actions
  (uniform and near mu(s)), and the same value at reached goals.
A return of -1 per step until the goal means Q = -k for a goal k steps away; a robot that no
longer moves has a true value near -1 / (1 - gamma) (-100 at gamma 0.99).
"""

from __future__ import annotations

import argparse
import json

import numpy as np
import torch

from ctr_policy.learning.config import TrainConfig
from ctr_policy.deploy.actor import extension_window_coordinates
from ctr_policy.evaluation.rollout import held_out_env
from ctr_policy.learning.train import Trainer
from ctr_sim.mdp import goal_errors_m


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--run", required=True, help="run folder with config.json and checkpoint.pt")
    parser.add_argument("--goals", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    config = json.load(open(f"{args.run}/config.json"))
    config.setdefault("twin_critics", False)  # runs made before the option existed
    config.setdefault("extension_window_input", False)
    trainer = Trainer(TrainConfig(**{**config, "out_dir": args.run, "progress": False}))
    state = torch.load(f"{args.run}/checkpoint.pt", map_location="cpu", weights_only=True)
    agent = trainer.agent
    agent.load_state_dict(state["agent"])
    tubes = trainer.env.tubes
    env = held_out_env(tubes, args.goals, args.seed, trainer.env.step_preset, trainer.env.max_episode_steps)
    obs = env.observe()
    closest_m = np.full(args.goals, np.inf)
    for _ in range(env.max_episode_steps):
        obs, *_ = env.step(agent.act(obs["observation"], obs["desired_goal"]))
        closest_m = np.minimum(closest_m, goal_errors_m(env.tip_m, env.goal_m))
    failed = closest_m > 1e-3
    windows = extension_window_coordinates(torch.tensor(env.beta_m, dtype=torch.float32), torch.tensor(tubes.lengths_m, dtype=torch.float32))
    binding = (windows.abs() > 0.999).any(-1).numpy()
    with torch.no_grad():
        x = agent.features(torch.from_numpy(obs["observation"]), torch.from_numpy(obs["desired_goal"]))
        pre = agent.actor.body(x)
        pi = torch.tanh(pre)
        q_pi = agent.critic(x, pi)
        best = q_pi.clone()
        gen = torch.Generator().manual_seed(0)
        for _ in range(200):
            best = torch.maximum(best, agent.critic(x, torch.rand(pi.shape, generator=gen) * 2 - 1))
            best = torch.maximum(best, agent.critic(x, torch.clamp(pi + 0.3 * torch.randn(pi.shape, generator=gen), -1, 1)))
    f, ok = torch.from_numpy(failed), torch.from_numpy(~failed)
    print(f"run {args.run} ({state['env_steps']} env steps), {args.goals} goals of seed {args.seed}: {int(failed.sum())} never within 1 mm")
    if failed.any():
        print(f"  final error of those: median {np.median(goal_errors_m(env.tip_m, env.goal_m)[failed]) * 1e3:.2f} mm")
        print(f"  at a binding extension constraint: {binding[failed].mean():.0%} of them ({binding[~failed].mean():.0%} of reached goals)")
        print(f"  largest |tanh pre-activation|: median {pre[f].abs().max(-1).values.median():.2f} ({pre[ok].abs().max(-1).values.median():.2f} at reached goals)")
        print(f"  critic Q(s, mu(s)) at the end: median {q_pi[f].median():.1f} (reached goals {q_pi[ok].median():.2f}); "
              f"best of 400 other actions beats mu(s) by > 1 at {(best[f] - q_pi[f] > 1).float().mean():.0%}")


if __name__ == "__main__":
    main()
