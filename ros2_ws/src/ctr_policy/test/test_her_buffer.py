"""HER relabelling: future goals come from the same episode, later, and rewards follow Eq. 9."""

import numpy as np
import pytest

from ctr_policy.learning.her_buffer import HerReplayBuffer
from ctr_sim.core.mdp import sparse_reward


def make_buffer(k=4, episodes=6, steps=10, capacity=None):
    buf = HerReplayBuffer(
        obs_dim=2, goal_dim=3, action_dim=1, episode_steps=steps,
        capacity_transitions=capacity or episodes * steps,
        future_k=k, seed=0,
    )
    # episode e, step t: achieved goal = (e, t, 0), desired goal = (-1, -1, -1); obs encodes (e, t)
    e = np.arange(episodes)[:, None]
    t = np.arange(steps + 1)[None, :]
    achieved = np.stack(np.broadcast_arrays(e, t, 0 * t), axis=-1).astype(np.float32)
    obs = achieved[..., :2].copy()
    goal = -np.ones((episodes, steps, 3), np.float32)
    action = np.zeros((episodes, steps, 1), np.float32)
    buf.add_episodes(obs, achieved, goal, action)
    return buf


def test_relabelled_goals_are_future_achieved_goals_of_the_same_episode():
    buf = make_buffer()
    batch = buf.sample(20_000, 0.5)
    relabelled = batch.goal[:, 0] >= 0
    assert relabelled.mean() == pytest.approx(0.8, abs=0.02)  # k = 4 -> future_p = 0.8
    ep, t = batch.obs[:, 0], batch.obs[:, 1]
    assert np.all(batch.goal[relabelled, 0] == ep[relabelled])
    assert np.all(batch.goal[relabelled, 1] > t[relabelled])
    assert np.all(batch.goal[relabelled, 1] <= 10)
    np.testing.assert_array_equal(batch.next_obs[:, 1], t + 1)


def test_rewards_equal_the_pure_reward_of_the_batch():
    buf = make_buffer()
    batch = buf.sample(5000, 0.5)
    np.testing.assert_array_equal(batch.reward, sparse_reward(batch.next_achieved, batch.goal, 0.5))
    # goal one step ahead of the tip -> next achieved == goal -> reward 0
    hit = (batch.goal[:, 1] == batch.obs[:, 1] + 1) & (batch.goal[:, 0] >= 0)
    assert hit.any() and np.all(batch.reward[hit] == 0.0)


def test_k_zero_never_relabels_and_ring_buffer_wraps():
    buf = make_buffer(k=0)
    assert np.all(buf.sample(1000, 0.5).goal == -1)
    small = make_buffer(episodes=6, capacity=40)  # 4 episodes fit
    assert small.size == 4 and small.next_index == 2
    with pytest.raises(ValueError, match="buffer_size"):
        make_buffer(capacity=5)


def test_state_dict_round_trip():
    buf = make_buffer()
    big = HerReplayBuffer(2, 3, 1, 10, 100)
    big.load_state_dict(buf.state_dict())
    np.testing.assert_array_equal(big.achieved[: buf.size], buf.achieved[: buf.size])
    assert big.size == buf.size
    tiny = HerReplayBuffer(2, 3, 1, 10, 20)
    with pytest.raises(ValueError, match="capacity"):
        tiny.load_state_dict(buf.state_dict())
