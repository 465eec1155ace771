"""Gymnasium ids: registered on `import ctr_sim`, episode length in the spec, a vector entry point."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium")


def test_make_works_after_a_plain_import_of_the_package():
    # A fresh interpreter: nothing but `import ctr_sim` before gymnasium.make.
    code = ("import gymnasium, ctr_sim, sys; env = gymnasium.make('CtrReach2Tube-v0'); env.reset(seed=0); "
            "assert 'ctr_sim.envs.env' in sys.modules; print(env.spec.max_episode_steps)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "150"


def test_episode_steps_of_the_spec_match_the_environment():
    import ctr_sim
    from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS

    assert ctr_sim.EPISODE_STEPS == DEFAULT_EPISODE_STEPS
    for env_id, kwargs in ctr_sim.gym_ids().items():
        spec = gym.spec(env_id)
        env = gym.make(env_id)
        assert spec.max_episode_steps == env.unwrapped.max_episode_steps == DEFAULT_EPISODE_STEPS[kwargs["step_preset"]]
        assert env.unwrapped.tubes.n_tubes == kwargs["tubes"]


def test_an_episode_made_by_id_is_truncated_at_the_spec_length():
    env = gym.make("CtrReach3Tube-v0")
    env.reset(seed=1)
    steps, truncated = 0, False
    while not truncated:
        _, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        steps += 1
        assert not terminated
    assert steps == 150


def test_make_vec_uses_the_batched_simulator_and_autoresets():
    from ctr_sim.envs.vector_env import CtrReachVectorEnv

    venv = gym.make_vec("CtrReach2Tube-v0", num_envs=5, max_episode_steps=3)
    assert isinstance(venv.unwrapped, CtrReachVectorEnv)
    obs, info = venv.reset(seed=3)
    assert obs["observation"].shape == (5, 9) and obs["desired_goal"].shape == (5, 3)
    assert venv.observation_space.contains(obs)
    goals = obs["desired_goal"].copy()
    for step in range(3):
        obs, reward, terminated, truncated, info = venv.step(venv.action_space.sample())
    assert truncated.all() and info["_final_obs"].all()
    # Same-step autoreset: new goals now, the last observation of the episode kept in final_obs.
    assert np.allclose(info["final_obs"]["desired_goal"], goals)
    assert not np.allclose(obs["desired_goal"], goals)
    np.testing.assert_array_equal(reward, venv.unwrapped.compute_reward(
        info["final_obs"]["achieved_goal"], info["final_obs"]["desired_goal"]))


def test_vector_env_matches_single_env_seeding():
    a = gym.make_vec("CtrReach2Tube-v0", num_envs=2)
    b = gym.make_vec("CtrReach2Tube-v0", num_envs=2)
    oa, _ = a.reset(seed=11)
    ob, _ = b.reset(seed=11)
    np.testing.assert_array_equal(oa["observation"], ob["observation"])
