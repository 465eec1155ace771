"""Policies, policy files and trainers for tests, made without training.

* :class:`JacobianPolicy`: the interface of :class:`ctr_policy.deploy.policy_io.Policy`, stepping
  along the numerical Jacobian (reaches reachable goals to well under 1 mm);
  :func:`use_stand_in_policy` makes policy_node load it (the ``stand_in_policy`` fixture);
* :func:`small_policy_payload`: a tiny untrained policy payload (for file validation tests);
* :func:`untrained_policy_file`: a policy file with random weights that policy_node drives with;
* :func:`small_train_config` / :func:`trainer_with_saves`: a trainer of a few steps, with checkpoints.

Torch and the learner are imported by the functions that need them, not by this module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ctr_sim.core.kinematics import paper_tubes, tip_positions
from ctr_sim.core.mdp import action_size, joints_from_observation, observation_size


class JacobianPolicy:
    """Steps along the least-squares solution of the numerical Jacobian (a model-based controller
    with the policy's interface): reaches reachable goals to well under 1 mm."""

    source = "'jacobian (test stand-in)'"

    def __init__(self, tubes, gain: float = 1.0):
        self._tubes = tubes
        self.tubes = tubes.to_dict()
        self.n_tubes = tubes.n_tubes
        self.env = {"step_preset": "release", "rotation_step_rad": math.radians(5.0), "extension_step_m": 1e-3}
        self._scale = np.tile([math.radians(5.0), 1e-3], self.n_tubes)
        self.gain = gain

    def act(self, obs, goal):
        n = self.n_tubes
        obs = np.asarray(obs, dtype=float)
        out = []
        for o, g in zip(obs, np.asarray(goal, dtype=float)):
            alpha, beta, _ = joints_from_observation(o, n)
            tip = tip_positions(self._tubes, alpha, beta)
            jac = np.zeros((3, action_size(n)))
            for k in range(action_size(n)):
                d = np.zeros(action_size(n))
                d[k] = 1e-6
                jac[:, k] = (tip_positions(self._tubes, alpha + d[0::2], beta + d[1::2]) - tip) / 1e-6
            step = np.linalg.lstsq(jac * self._scale, self.gain * (g - tip), rcond=1e-6)[0]
            out.append(np.clip(step, -1.0, 1.0))
        return np.asarray(out, dtype=np.float32)


@dataclass
class StandInPolicy:
    """What policy_node loads while :func:`use_stand_in_policy` is in force; change it before making a node."""

    n_tubes: int = 3  # the tube set the stand-in was "trained" on
    gain: float = 1.0  # 0: it holds still

    def load(self, path) -> JacobianPolicy:
        return JacobianPolicy(paper_tubes(self.n_tubes), gain=self.gain)


def use_stand_in_policy(monkeypatch, n_tubes: int = 3, gain: float = 1.0) -> StandInPolicy:
    """Make ``ctr_policy.deploy.policy_io.load_policy`` (what policy_node calls) return a
    :class:`JacobianPolicy`, whatever ``policy_path`` says, for the rest of the test."""
    import ctr_policy.deploy.policy_io

    stand_in = StandInPolicy(n_tubes, gain)
    monkeypatch.setattr(ctr_policy.deploy.policy_io, "load_policy", stand_in.load)
    return stand_in


def small_policy_payload(n_tubes: int = 3) -> dict:
    """A policy payload (what ``save_policy`` writes) of a tiny untrained actor with a fitted normaliser."""
    from ctr_policy.deploy.actor import Actor, GoalFeatures
    from ctr_policy.deploy.policy_io import policy_payload

    obs_dim, goal_dim = observation_size(n_tubes), 3
    features = GoalFeatures(obs_dim, goal_dim, goal_delta_input=True)
    rng = np.random.default_rng(0)
    obs, goal = rng.normal(size=(64, obs_dim)), rng.normal(size=(64, goal_dim))
    features.update(obs, goal, goal)
    actor = Actor(features.dim, action_size(n_tubes), (16, 16), False)
    return policy_payload(features, actor, paper_tubes(n_tubes).to_dict(), {"step_preset": "release"}, (16, 16), False)


def untrained_policy_file(path: str | Path, n_tubes: int = 3) -> str:
    """A policy file with random weights for the Table 1 tube set: it drives, it does not aim."""
    import torch

    from ctr_policy.deploy.policy_io import policy_payload, save_policy
    from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings

    torch.manual_seed(0)
    agent = DdpgAgent(observation_size(n_tubes), 3, action_size(n_tubes), DdpgSettings(hidden_sizes=(32, 32), fine_delta_scale_m=0.0))  # the inputs it always had
    env = {"step_preset": "release", "episode_steps": 150, "rotation_step_rad": math.radians(5.0), "extension_step_m": 1e-3}
    save_policy(policy_payload(agent.features, agent.actor, paper_tubes(n_tubes).to_dict(), env, (32, 32), False), path)
    return str(path)


def small_train_config(out_dir: str | Path):
    """A TrainConfig of 2 robots, 5-step episodes and 8-unit networks: a save takes milliseconds."""
    from ctr_policy.learning.config import TrainConfig

    return TrainConfig(tubes="paper2", num_envs=2, episode_steps=5, warmup_steps=0, batch_size=8, hidden_sizes="8,8",
                       buffer_size=200, progress=False, out_dir=str(out_dir))


def trainer_with_saves(out_dir: str | Path, saves: int = 1):
    """A Trainer of :func:`small_train_config` that has collected, trained and saved a checkpoint ``saves`` times."""
    from ctr_policy.learning.train import Trainer

    trainer = Trainer(small_train_config(out_dir))
    trainer.out_dir.mkdir(parents=True, exist_ok=True)
    for _ in range(saves):
        trainer.collect_episodes()
        trainer.train_batch(1)
        trainer.save_checkpoint()
    return trainer
