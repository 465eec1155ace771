"""Behaviour of the goal-conditioned reaching environment (ctr_sim.envs.env)."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

from ctr_sim.envs.env import BatchedCtrReach, CtrReachEnv
from ctr_sim.core.limits import StepLimits
from ctr_sim.core.mdp import sparse_reward
from ctr_sim.core.kinematics import extensions_feasible, tip_positions


@pytest.mark.parametrize("n", [2, 3, 4])
def test_gymnasium_check_env_and_registered_ids(n):
    env = gym.make(f"CtrReach{n}Tube-v0").unwrapped
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs["observation"].shape == (3 * n + 3,)
    assert env.action_space.shape == (2 * n,)


def test_step_reward_equals_compute_reward_single_and_batch():
    env = CtrReachEnv(2, goal_tolerance_m=0.02)
    obs, _ = env.reset(seed=3)
    achieved, desired, rewards = [], [], []
    for _ in range(60):
        obs, reward, _, _, info = env.step(env.action_space.sample())
        assert reward == env.compute_reward(obs["achieved_goal"], obs["desired_goal"], info)
        achieved.append(obs["achieved_goal"])
        desired.append(obs["desired_goal"])
        rewards.append(reward)
    batch = env.compute_reward(np.array(achieved), np.array(desired), None)
    np.testing.assert_array_equal(batch, np.array(rewards, dtype=np.float32))


def test_reward_is_zero_within_tolerance_and_minus_one_outside():
    goal = np.zeros((3, 3))
    achieved = np.array([[0.0009, 0, 0], [0.001, 0, 0], [0.0011, 0, 0]])
    np.testing.assert_array_equal(sparse_reward(achieved, goal, 0.001), [0.0, 0.0, -1.0])


def test_success_when_goal_is_the_current_tip():
    env = CtrReachEnv(3)
    env.reset(seed=1)
    alpha, beta = env.joints
    tip = tip_positions(env.tubes, alpha, beta)
    env.reset(options={"goal_m": tip})
    _, reward, _, _, info = env.step(np.zeros(6))
    assert reward == 0.0 and info["is_success"] and info["error_m"] < 1e-12


def test_same_seed_is_deterministic():
    def rollout(seed):
        env = CtrReachEnv(3)
        env.action_space.seed(seed)
        obs, _ = env.reset(seed=seed)
        out = [obs["desired_goal"]]
        for _ in range(20):
            obs, *_ = env.step(env.action_space.sample())
            out.append(obs["observation"])
        return np.concatenate(out)

    np.testing.assert_array_equal(rollout(7), rollout(7))
    assert not np.array_equal(rollout(7), rollout(8))


def test_pickle_round_trip_keeps_state():
    env = CtrReachEnv(2)
    env.reset(seed=5)
    env.step(np.full(4, 0.3))
    clone = pickle.loads(pickle.dumps(env))
    action = np.array([0.1, -0.5, 0.9, 0.2])
    a = env.step(action)[0]
    b = clone.step(action)[0]
    for key in a:
        np.testing.assert_array_equal(a[key], b[key])


def test_reset_keeps_joints_unless_full_reset():
    env = CtrReachEnv(2)
    env.reset(seed=0)
    env.step(np.ones(4))
    joints = env.joints
    obs, _ = env.reset()
    np.testing.assert_array_equal(env.joints[1], joints[1])
    env.reset(options={"full_reset": True})
    assert not np.array_equal(env.joints[1], joints[1])


def test_actions_are_scaled_to_step_limits_and_constraints_hold():
    batch = BatchedCtrReach(4, num_envs=64, seed=0)
    batch.reset()
    rng = np.random.default_rng(0)
    for _ in range(100):
        alpha0, beta0 = batch.alpha_rad.copy(), batch.beta_m.copy()
        batch.step(rng.uniform(-3, 3, (64, 8)))  # beyond [-1, 1]: clipped
        assert np.all(extensions_feasible(batch.tubes, batch.beta_m))
        d_alpha = np.angle(np.exp(1j * (batch.alpha_rad - alpha0)))
        assert np.all(np.abs(d_alpha) <= np.radians(5) + 1e-12)
        assert np.all(batch.alpha_rad > -np.pi) and np.all(batch.alpha_rad <= np.pi)
    # a tube moved alone, inside its limits, moves by exactly its step limit
    batch = BatchedCtrReach(2, num_envs=1, step_preset="paper", seed=0)
    batch.set_joints([0.0, 0.0], [-0.08, -0.05])
    batch.reset(goals_m=np.zeros((1, 3)))
    batch.step(np.array([[0.0, 1.0, 0.0, 0.0]]))
    assert batch.beta_m[0, 0] == pytest.approx(-0.08 + 1e-4)
    assert StepLimits.preset("release").extension_m == 1e-3


def test_bad_actions_are_rejected_without_changing_state():
    batch = BatchedCtrReach(2, num_envs=2, seed=0)
    batch.reset()
    before = batch.beta_m.copy()
    with pytest.raises(ValueError, match="actions"):
        batch.step(np.full((2, 4), np.nan))
    with pytest.raises(ValueError, match="actions"):
        batch.step(np.zeros((2, 3)))
    np.testing.assert_array_equal(batch.beta_m, before)


def test_batched_step_matches_single_envs():
    batch = BatchedCtrReach(3, num_envs=5, seed=11)
    obs = batch.reset()
    singles = []
    for i in range(5):
        single = BatchedCtrReach(3, num_envs=1)
        single.set_joints(batch.alpha_rad[i], batch.beta_m[i])
        single.reset(goals_m=batch.goal_m[i : i + 1])
        singles.append(single)
    rng = np.random.default_rng(1)
    for _ in range(10):
        actions = rng.uniform(-1, 1, (5, 6))
        obs, reward, *_ = batch.step(actions)
        for i, single in enumerate(singles):
            o, r, *_ = single.step(actions[i : i + 1])
            np.testing.assert_allclose(o["observation"][0], obs["observation"][i], atol=1e-7)
            assert r[0] == reward[i]


def test_goal_tolerance_rejects_non_finite_values():
    env = CtrReachEnv(2)
    with pytest.raises(ValueError, match="goal_tolerance_m"):
        env.goal_tolerance_m = float("nan")
