"""Saved policies load with weights_only and without the trainer, and bad files fail clearly."""

import numpy as np
import pytest
import torch

from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings
from ctr_policy.deploy.policy_io import PolicyFileError, load_policy, policy_payload, save_policy
from ctr_sim.core.kinematics import paper_tubes


def make_payload():
    torch.manual_seed(0)
    agent = DdpgAgent(12, 3, 4, DdpgSettings(hidden_sizes=(16, 16)))
    rng = np.random.default_rng(0)
    obs = rng.normal(size=(100, 12)).astype(np.float32)
    goal = rng.normal(size=(100, 3)).astype(np.float32)
    agent.features.update(obs, obs[:, -3:], goal)
    payload = policy_payload(agent.features, agent.actor, paper_tubes(3).to_dict(), {"step_preset": "release", "episode_steps": 150}, (16, 16), False)
    return agent, payload, obs, goal


def test_round_trip_gives_identical_actions(tmp_path):
    agent, payload, obs, goal = make_payload()
    path = tmp_path / "policy.pt"
    save_policy(payload, path)
    torch.load(path, weights_only=True)  # safe loader accepts it
    policy = load_policy(path)
    np.testing.assert_array_equal(policy.act(obs, goal), agent.act(obs, goal))
    assert policy.n_tubes == 2 and policy.tubes == paper_tubes(3).to_dict()
    assert not list(tmp_path.glob("*.tmp"))  # atomic write leaves no temporary behind


def test_bad_files_raise_policy_file_error(tmp_path):
    with pytest.raises(PolicyFileError, match="not found"):
        load_policy(tmp_path / "missing.pt")
    junk = tmp_path / "junk.pt"
    junk.write_bytes(b"not a policy")
    with pytest.raises(PolicyFileError, match="not a readable"):
        load_policy(junk)
    _, payload, _, _ = make_payload()
    del payload["tubes"]
    save_policy(payload, tmp_path / "no_tubes.pt")
    with pytest.raises(PolicyFileError, match="'tubes'"):
        load_policy(tmp_path / "no_tubes.pt")
    _, payload, _, _ = make_payload()
    payload["hidden_sizes"] = [8, 8]
    save_policy(payload, tmp_path / "shape.pt")
    with pytest.raises(PolicyFileError, match="'actor'"):
        load_policy(tmp_path / "shape.pt")


def test_act_rejects_wrong_sizes():
    _, payload, obs, goal = make_payload()
    from ctr_policy.deploy.policy_io import Policy

    policy = Policy(payload)
    with pytest.raises(ValueError, match="obs"):
        policy.act(obs[:, :5], goal)
    with pytest.raises(ValueError, match="goal"):
        policy.act(obs, goal[:, :2])
