"""Stable-Baselines3's HER (``HerReplayBuffer``) with SAC on this project's Gymnasium environment.

Shows that :mod:`ctr_sim.envs.env` is a standard goal-conditioned environment: made by id after a plain
``import ctr_sim`` (no project code in the learner), Dict observation, vectorised
``compute_reward`` used by SB3 for hindsight relabelling (Eq. 9, "future" goals, k = 4 as in
Table 2)::

    python examples/sb3_her.py --env-id CtrReach2Tube-v0 --steps 3000 --seed 0 --out runs/sb3_her

A few thousand steps only prove the wiring; the project's own learner (``python -m
ctr_policy.learning.train``) is what reaches the figures of docs/learning.md. Needs
``stable-baselines3==2.9.2`` (requirements/python.txt).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

import ctr_sim  # noqa: F401 - registers the CtrReach ids


def train(env_id: str = "CtrReach2Tube-v0", steps: int = 3000, seed: int = 0, learning_starts: int = 300,
          batch_size: int = 256, net_arch=(128, 128, 128)):
    """SAC + HER for ``steps`` environment steps; returns the model (its replay buffer holds the steps)."""
    import torch
    from stable_baselines3 import SAC, HerReplayBuffer

    torch.set_num_threads(1)  # small networks: threads only add hand-offs

    env = gym.make(env_id)
    model = SAC(
        "MultiInputPolicy", env, seed=seed, learning_starts=learning_starts, batch_size=batch_size, gamma=0.99,
        buffer_size=max(steps, 1000),  # HerReplayBuffer scans its whole capacity per sample: keep it to the run
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
        policy_kwargs={"net_arch": list(net_arch)}, device="cpu", verbose=0,
    )
    model.learn(total_timesteps=steps)
    return model


def evaluate(model, env_id: str, episodes: int = 5, seed: int = 100) -> dict:
    """Deterministic rollouts: success rate (tip within the tolerance at the end) and mean final error (m)."""
    env = gym.make(env_id)
    final_errors, successes = [], []
    for i in range(episodes):
        obs, info = env.reset(seed=seed + i)
        done = False
        while not done:
            action, _ = model.predict(obs, deterministic=True)
            obs, _, terminated, truncated, info = env.step(action)
            done = terminated or truncated
        final_errors.append(info["error_m"])
        successes.append(info["is_success"])
    return {"episodes": episodes, "success_rate": float(np.mean(successes)), "mean_final_error_m": float(np.mean(final_errors))}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--env-id", default="CtrReach2Tube-v0", help="a CtrReach id registered by ctr_sim")
    parser.add_argument("--steps", type=int, default=3000, help="environment steps to train for")
    parser.add_argument("--seed", type=int, default=0, help="seed of SAC and the environment")
    parser.add_argument("--out", default="runs/sb3_her", help="folder for model.zip and result.json")
    args = parser.parse_args(argv)
    model = train(args.env_id, args.steps, args.seed)
    result = {"env_id": args.env_id, "steps": args.steps, "seed": args.seed, **evaluate(model, args.env_id)}
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    model.save(out / "model.zip")
    (out / "result.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
