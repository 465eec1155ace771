"""Stable-Baselines3's HER trains on our environment (examples/sb3_her.py) for a few thousand steps."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[1]


def _example():
    from ctr_sim.testing import import_script

    return import_script(ROOT / "examples" / "sb3_her.py")


def test_sb3_her_trains_on_ctr_reach_and_relabels_with_our_reward(tmp_path):
    example = _example()
    # 1000 steps (~7 episodes), small networks: about 15 s on an idle core.
    model = example.train("CtrReach2Tube-v0", steps=1000, seed=0, learning_starts=300, batch_size=64, net_arch=(64, 64))
    buffer = model.replay_buffer
    assert buffer.size() * buffer.n_envs == 1000
    assert model._n_updates >= 600  # SAC really updated
    # HER relabels with our reward: about 4 of 5 sampled goals (n_sampled_goal = 4) are achieved goals
    # of the same episode, not the episode's goal; the rewards are Eq. 9 of the relabelled goals, and
    # some are successes (0), which exploration of 7 episodes does not reach on the original goals.
    sample = buffer.sample(1024)
    stored = buffer.observations["desired_goal"]
    originals = (stored if buffer.full else stored[: buffer.pos]).reshape(-1, 3)  # the episodes' own goals
    desired = sample.observations["desired_goal"].numpy()
    relabelled = ~(np.abs(desired[:, None, :] - originals[None]).max(axis=-1) < 1e-7).any(axis=1)
    assert 0.7 < relabelled.mean() < 0.9
    env = model.get_env().envs[0].unwrapped
    expected = env.compute_reward(sample.next_observations["achieved_goal"].numpy(), sample.next_observations["desired_goal"].numpy())
    np.testing.assert_array_equal(sample.rewards.numpy().ravel(), expected)
    assert (expected[relabelled] == 0.0).mean() > 0.01
    assert (expected[~relabelled] == 0.0).mean() < 0.01
    result = example.evaluate(model, "CtrReach2Tube-v0", episodes=2)
    assert 0.0 <= result["success_rate"] <= 1.0 and np.isfinite(result["mean_final_error_m"])
    model.save(tmp_path / "model.zip")
    assert (tmp_path / "model.zip").stat().st_size > 0
