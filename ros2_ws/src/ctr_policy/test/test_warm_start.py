"""Warm starts (``init_policy``) and the critic-only start (``actor_freeze_steps``): adapting a trained
policy to another plant (issue #31, deliverable 6)."""

import dataclasses

import numpy as np
import pytest
import torch

from ctr_policy.deploy.policy_io import load_policy, save_policy
from ctr_policy.learning.config import TrainConfig, config_problems
from ctr_policy.learning.train import Trainer

SMALL = dict(tubes="paper2", hidden_sizes="16,16", num_envs=2, episode_steps=20, warmup_steps=0, batch_size=32,
             eval_goals=4, progress=False, threads=1, policy_average_tau=0.01)


def _trained_policy(tmp_path, **changes) -> str:
    """A policy file of a tiny run after one batch of episodes and a few updates (weights away from their init)."""
    trainer = Trainer(TrainConfig(**{**SMALL, "out_dir": str(tmp_path / "source"), "seed": 5, **changes}))
    trainer.collect_episodes()
    trainer.train_batch(20)
    path = tmp_path / "source_policy.pt"
    save_policy(trainer.policy_payload(), path)
    return str(path)


def _flat(tree, prefix="") -> dict:
    """Nested dicts of tensors / numbers as {path: list of floats} (comparable with ==)."""
    if isinstance(tree, dict):
        return {k: v for key, value in tree.items() for k, v in _flat(value, f"{prefix}/{key}").items()}
    return {prefix: torch.as_tensor(tree).double().flatten().tolist()}


def _inputs(trainer: Trainer, n: int = 16):
    rng = np.random.default_rng(3)
    obs = trainer.env.reset()
    return obs["observation"][:1].repeat(n, 0) + rng.normal(0, 0.01, (n, trainer.env.obs_dim)).astype(np.float32), \
        obs["desired_goal"][:1].repeat(n, 0) + rng.normal(0, 0.01, (n, 3)).astype(np.float32)


def test_a_warm_started_run_acts_as_the_loaded_policy_and_its_critics_are_fresh(tmp_path):
    path = _trained_policy(tmp_path)
    policy = load_policy(path)
    fresh = Trainer(TrainConfig(**{**SMALL, "out_dir": str(tmp_path / "fresh"), "seed": 9}))
    warm = Trainer(TrainConfig(**{**SMALL, "out_dir": str(tmp_path / "warm"), "seed": 9, "init_policy": path}))
    obs, goal = _inputs(warm)
    expected = policy.act(obs, goal)
    for actor in (warm.agent.actor, warm.agent.actor_target, warm.agent.policy_actor):
        np.testing.assert_allclose(warm.agent.act(obs, goal, actor=actor), expected, atol=1e-6)
    assert not np.allclose(fresh.agent.act(obs, goal), expected, atol=1e-3)  # a fresh actor acts otherwise
    # the critics are those of a run without init_policy (same seed): nothing of the source run's critics
    for mine, theirs in zip(warm.agent.critic.parameters(), fresh.agent.critic.parameters()):
        assert torch.equal(mine, theirs)
    assert _flat(warm.agent.features.stats()) == _flat(policy.features.stats())  # the normalisers' statistics too


def test_the_actor_stays_frozen_for_actor_freeze_steps_while_the_critics_and_their_targets_learn(tmp_path):
    path = _trained_policy(tmp_path)
    trainer = Trainer(TrainConfig(**{**SMALL, "out_dir": str(tmp_path / "run"), "init_policy": path, "actor_freeze_steps": 60}))
    actor_before = [p.clone() for p in trainer.agent.actor.parameters()]
    critic_before = [p.clone() for p in trainer.agent.critic.parameters()]
    target_before = [p.clone() for p in trainer.agent.critic_target.parameters()]
    trainer.collect_episodes()  # 40 steps < 60
    trainer.train_batch(10)
    assert all(torch.equal(a, b) for a, b in zip(actor_before, trainer.agent.actor.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(critic_before, trainer.agent.critic.parameters()))
    assert any(not torch.equal(a, b) for a, b in zip(target_before, trainer.agent.critic_target.parameters()))
    trainer.collect_episodes()  # 80 steps: past the freeze
    trainer.train_batch(10)
    assert any(not torch.equal(a, b) for a, b in zip(actor_before, trainer.agent.actor.parameters()))


def test_a_resumed_warm_started_run_continues_from_its_checkpoint_not_from_the_initial_policy(tmp_path):
    path = _trained_policy(tmp_path)
    config = TrainConfig(**{**SMALL, "out_dir": str(tmp_path / "run"), "init_policy": path, "total_steps": 80, "eval_interval": 80})
    first = Trainer(config)
    first.run()
    obs, goal = _inputs(first)
    trained = first.agent.act(obs, goal, actor=first.agent.policy_actor)
    resumed = Trainer(dataclasses.replace(config, resume=True))
    assert resumed.open_run_folder()
    np.testing.assert_allclose(resumed.agent.act(obs, goal, actor=resumed.agent.policy_actor), trained, atol=1e-6)
    assert not np.allclose(trained, load_policy(path).act(obs, goal), atol=1e-4)


def test_a_policy_that_does_not_fit_is_refused_naming_the_option_and_what_differs(tmp_path):
    path = _trained_policy(tmp_path)
    with pytest.raises(ValueError, match=r"--init-policy: .* network \(\d+ -> 16 -> 16 -> 4\) is not this run's .*32 -> 32"):
        Trainer(TrainConfig(**{**SMALL, "hidden_sizes": "32,32", "out_dir": str(tmp_path / "w"), "init_policy": path}))
    with pytest.raises(ValueError, match=r"--init-policy: .*fine_delta_scale_m"):
        Trainer(TrainConfig(**{**SMALL, "fine_delta_scale_m": 0.0, "out_dir": str(tmp_path / "f"), "init_policy": path}))
    with pytest.raises(ValueError, match=r"--init-policy: .* it is a policy of 2 tubes, the run's robot has 3"):
        Trainer(TrainConfig(**{**SMALL, "tubes": "paper3", "out_dir": str(tmp_path / "t"), "init_policy": path}))
    missing = str(tmp_path / "absent.pt")
    assert config_problems(TrainConfig(**{**SMALL, "init_policy": missing})) == [
        f"--init-policy: cannot be loaded: policy {missing!r}: file not found"]
    garbage = tmp_path / "garbage.pt"
    garbage.write_bytes(b"\x00not a torch file" * 10)
    (problem,) = config_problems(TrainConfig(**{**SMALL, "init_policy": str(garbage)}))
    assert problem.startswith("--init-policy: cannot be loaded: policy ") and "garbage.pt" in problem
    assert config_problems(TrainConfig(**{**SMALL, "actor_freeze_steps": -1})) == [
        "--actor-freeze-steps: must be an integer in [0, 4.61169e+18], got -1"]
