"""Training-time domain randomisation (ctr_sim.envs.randomization): off is the plain env, draws stay in range."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ctr_sim.envs.env import BatchedCtrReach
from ctr_sim.core.kinematics import extensions_feasible, tip_positions
from ctr_sim.envs.randomization import DomainRandomization, RandomizedCtrReach, max_length_offset_m
from ctr_sim.core.tubes import TubeSetError, paper_tubes, resolve_tubes, scaled_tubes

EPISODE = 12


def actions_for(seed: int, steps: int, num_envs: int, n_tubes: int) -> np.ndarray:
    return np.random.default_rng([seed, 99]).uniform(-1.0, 1.0, (steps, num_envs, 2 * n_tubes))


def run(env, actions: np.ndarray, episode: int = EPISODE) -> list:
    """Observations, rewards and infos of ``env`` under ``actions``, with a reset every ``episode`` steps."""
    out = []
    for t, action in enumerate(actions):
        if t % episode == 0:
            out.append(("reset", env.reset()))
        obs, reward, terminated, truncated, info = env.step(action)
        out.append(("step", obs, reward, terminated, truncated, info))
    return out


def assert_same(a: list, b: list) -> None:
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x[0] == y[0]
        for u, v in zip(x[1:], y[1:]):
            if isinstance(u, dict):
                assert u.keys() == v.keys()
                for key in u:
                    np.testing.assert_array_equal(u[key], v[key], err_msg=key)
            else:
                np.testing.assert_array_equal(u, v)


# ------------------------------------------------------------------------------ off
@settings(max_examples=12, deadline=None)
@given(st.sampled_from(["paper2", "paper3", "paper4"]), st.integers(0, 2**31 - 1), st.booleans())
def test_off_is_the_plain_env_for_the_same_seed_and_actions(tubes, seed, full_reset):
    kwargs = {"num_envs": 3, "max_episode_steps": EPISODE, "seed": seed, "full_reset": full_reset}
    plain = BatchedCtrReach(tubes, **kwargs)
    randomized = RandomizedCtrReach(tubes, DomainRandomization(), **kwargs)
    actions = actions_for(seed, 3 * EPISODE, 3, plain.n_tubes)
    assert_same(run(plain, actions), run(randomized, actions))
    np.testing.assert_array_equal(plain.beta_m, randomized.beta_m)
    assert randomized.plant_tubes == randomized.tubes == plain.tubes
    assert not DomainRandomization().enabled


# ---------------------------------------------------------------------- the draws
@settings(max_examples=25, deadline=None)
@given(st.sampled_from(["paper2", "paper3", "paper4"]), st.floats(0.0, 0.9), st.floats(0.0, 1.0), st.integers(0, 5),
       st.integers(0, 2**31 - 1))
def test_every_draw_lies_in_its_range_and_the_plant_moves_the_robot(name, s, d_share, k_max, seed):
    nominal = resolve_tubes(name)
    d = d_share * max_length_offset_m(nominal)
    env = RandomizedCtrReach(nominal, DomainRandomization(s, d, 0.0, k_max), num_envs=2, max_episode_steps=EPISODE, seed=seed)
    actions = actions_for(seed, 4 * EPISODE, 2, env.n_tubes)
    for t, action in enumerate(actions):
        if t % EPISODE == 0:
            env.reset()
            plant = env.plant_tubes
            scales = np.divide(plant.curvatures_per_m, nominal.curvatures_per_m)
            offsets = np.subtract(plant.lengths_m, nominal.lengths_m)
            assert np.all(scales >= 1.0 - s - 1e-12) and np.all(scales <= 1.0 + s + 1e-12)
            assert np.all(np.abs(offsets) <= d + 1e-12)
            np.testing.assert_allclose(scales, env.curvature_scales, rtol=1e-12)
            np.testing.assert_allclose(offsets, env.length_offsets_m, atol=1e-15)
            assert 0 <= env.command_delay_steps <= k_max
            assert env.tubes == nominal  # the model a policy is trained for, evaluated on and saved with
            # the joints kept from the last episode are projected onto the new plant's Eqs. 4-5
            assert extensions_feasible(env.plant_tubes, env.beta_m).all()
            np.testing.assert_allclose(env.tip_m, tip_positions(env.plant_tubes, env.alpha_rad, env.beta_m))
        env.step(action)
        # the kinematics and the constraints of Eqs. 4-5 are the plant's
        assert extensions_feasible(env.plant_tubes, env.beta_m).all()
        np.testing.assert_allclose(env.tip_m, tip_positions(env.plant_tubes, env.alpha_rad, env.beta_m))


def test_the_draws_vary_per_episode_batch_and_cover_their_range():
    s, d, k_max = 0.1, 2e-3, 2
    env = RandomizedCtrReach("paper3", DomainRandomization(s, d, 0.0, k_max), num_envs=2, max_episode_steps=EPISODE, seed=5)
    scales, offsets, delays = [], [], []
    for _ in range(200):
        env.reset()
        scales.append(env.curvature_scales.copy())
        offsets.append(env.length_offsets_m.copy())
        delays.append(env.command_delay_steps)
    scales, offsets = np.array(scales), np.array(offsets)
    assert set(delays) == {0, 1, 2}
    for values, low, high in ((scales, 1.0 - s, 1.0 + s), (offsets, -d, d)):
        assert values.min() < low + 0.1 * (high - low) and values.max() > high - 0.1 * (high - low)
        assert abs(np.corrcoef(values[:, 0], values[:, 1])[0, 1]) < 0.3  # independent per tube
    # a kept joint state is projected onto the new plant's Eqs. 4-5 at every reset
    assert extensions_feasible(env.plant_tubes, env.beta_m).all()


def test_reproducible_from_the_seed_and_different_for_another_seed():
    randomization = DomainRandomization(0.2, 3e-3, 5e-4, 3)

    def trace(seed):
        env = RandomizedCtrReach("paper3", randomization, num_envs=2, max_episode_steps=EPISODE, seed=seed)
        out = run(env, actions_for(0, 3 * EPISODE, 2, 3))
        return out, env.plant_tubes

    (a, plant_a), (b, plant_b), (c, plant_c) = trace(4), trace(4), trace(5)
    assert_same(a, b)
    assert plant_a == plant_b and plant_a != plant_c
    assert not np.array_equal(a[-1][1]["observation"], c[-1][1]["observation"])


def test_randomization_state_restores_the_next_draws_and_the_current_plant():
    randomization = DomainRandomization(0.2, 3e-3, 5e-4, 3)
    env = RandomizedCtrReach("paper2", randomization, num_envs=2, max_episode_steps=EPISODE, seed=8)
    run(env, actions_for(1, 2 * EPISODE, 2, 2))
    saved, plant = env.randomization_state(), env.plant_tubes
    other = RandomizedCtrReach("paper2", randomization, num_envs=2, max_episode_steps=EPISODE, seed=123)
    other.load_randomization_state(saved)
    assert other.plant_tubes == plant and other.command_delay_steps == env.command_delay_steps
    env.reset(), other.reset()
    assert other.plant_tubes == env.plant_tubes and other.command_delay_steps == env.command_delay_steps


# --------------------------------------------------------------------- tip noise
def test_tip_noise_is_on_the_observed_tip_only_and_rewards_stay_on_the_true_tip():
    sigma = 5e-4
    kwargs = {"num_envs": 64, "max_episode_steps": EPISODE, "seed": 2, "goal_tolerance_m": 0.02}
    plain = BatchedCtrReach("paper2", **kwargs)
    noisy = RandomizedCtrReach("paper2", DomainRandomization(tip_noise_m=sigma), **kwargs)
    actions = actions_for(2, 2 * EPISODE, 64, 2)
    a, b = run(plain, actions), run(noisy, actions)
    residuals = []
    for x, y in zip(a, b):
        obs_plain, obs_noisy = x[1], y[1]
        np.testing.assert_array_equal(obs_plain["achieved_goal"], obs_noisy["achieved_goal"])
        np.testing.assert_array_equal(obs_plain["desired_goal"], obs_noisy["desired_goal"])
        np.testing.assert_array_equal(obs_plain["observation"][:, :-3], obs_noisy["observation"][:, :-3])  # Eq. 2's joints
        residuals.append(obs_noisy["observation"][:, -3:] - obs_noisy["achieved_goal"])
        if x[0] == "step":  # reward (Eq. 9), terminations and infos from the true tip
            for u, v in zip(x[2:4], y[2:4]):
                np.testing.assert_array_equal(u, v)
            np.testing.assert_array_equal(x[5]["error_m"], y[5]["error_m"])
            np.testing.assert_array_equal(x[5]["is_success"], y[5]["is_success"])
    residuals = np.concatenate(residuals)
    assert abs(residuals.mean()) < 0.1 * sigma
    assert residuals.std() == pytest.approx(sigma, rel=0.05)
    assert len(np.unique(residuals, axis=0)) == len(residuals)  # a new draw at every observation (float32 rows)


# ------------------------------------------------------------------------- delay
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_a_command_reaches_the_plant_k_steps_late_and_the_first_k_steps_apply_nothing(seed):
    k_max, num_envs = 3, 2
    kwargs = {"num_envs": num_envs, "max_episode_steps": EPISODE, "seed": seed}
    delayed = RandomizedCtrReach("paper3", DomainRandomization(command_delay_steps=k_max), **kwargs)
    plain = BatchedCtrReach("paper3", **kwargs)
    actions = actions_for(seed, 6 * EPISODE, num_envs, 3)
    seen = set()
    for episode in range(6):
        obs_d, obs_p = delayed.reset(), plain.reset()
        np.testing.assert_array_equal(obs_d["observation"], obs_p["observation"])
        k = delayed.command_delay_steps
        seen.add(k)
        start = delayed.beta_m.copy()
        for t in range(EPISODE):
            shifted = actions[episode * EPISODE + t - k] if t >= k else np.zeros((num_envs, 6))
            obs_d, reward_d, *_ = delayed.step(actions[episode * EPISODE + t])
            obs_p, reward_p, *_ = plain.step(shifted)
            for key in obs_d:
                np.testing.assert_array_equal(obs_d[key], obs_p[key], err_msg=f"{key} at step {t}, k={k}")
            np.testing.assert_array_equal(reward_d, reward_p)
            if t < k:
                np.testing.assert_array_equal(delayed.beta_m, start)  # nothing applied yet
    assert len(seen) > 1 and max(seen) > 0, seen


# ------------------------------------------------------------------- bad values
@pytest.mark.parametrize("field, value", [
    ("curvature_scale_range", 1.0), ("curvature_scale_range", -0.1), ("curvature_scale_range", math.nan),
    ("curvature_scale_range", True), ("length_offset_m", -1e-3), ("length_offset_m", math.inf),
    ("tip_noise_m", -1e-4), ("tip_noise_m", "0.1"), ("command_delay_steps", -1), ("command_delay_steps", 1.5),
    ("command_delay_steps", True),
])
def test_a_bad_value_is_refused_naming_the_field(field, value):
    with pytest.raises(ValueError, match=f"^{field}: must be"):
        DomainRandomization(**{field: value})


def test_settings_that_do_not_fit_the_tubes_or_the_episode_are_refused_naming_the_field():
    bound = max_length_offset_m(paper_tubes(4))
    assert bound == pytest.approx(0.01)  # half of tube 4's 20 mm
    assert max_length_offset_m(paper_tubes(2)) == 0.025  # half the 50 mm gap, rounded to the nanometre
    RandomizedCtrReach("paper4", DomainRandomization(length_offset_m=bound))
    with pytest.raises(ValueError, match=r"^length_offset_m: must be at most 0\.01 m"):
        RandomizedCtrReach("paper4", DomainRandomization(length_offset_m=bound * 1.01))
    RandomizedCtrReach("paper2", DomainRandomization(command_delay_steps=EPISODE - 1), max_episode_steps=EPISODE)
    with pytest.raises(ValueError, match=r"^command_delay_steps: must be less than the episode length \(12 steps\)"):
        RandomizedCtrReach("paper2", DomainRandomization(command_delay_steps=EPISODE), max_episode_steps=EPISODE)
    with pytest.raises(ValueError, match="^randomization: must be a DomainRandomization"):
        RandomizedCtrReach("paper2", {"tip_noise_m": 1e-3})


def test_scaled_tubes_takes_one_value_or_one_per_tube():
    tubes = paper_tubes(3)
    same = scaled_tubes(tubes, 1.1, 1e-3)
    assert same == scaled_tubes(tubes, [1.1] * 3, [1e-3] * 3)
    per_tube = scaled_tubes(tubes, [0.9, 1.0, 1.2], [1e-3, 0.0, -1e-3])
    np.testing.assert_allclose(per_tube.curvatures_per_m, [16.0 * 0.9, 9.0, 4.0 * 1.2])
    np.testing.assert_allclose(per_tube.lengths_m, [0.151, 0.100, 0.069])
    assert scaled_tubes(tubes, 2.0, only_tube=1).curvatures_per_m == (16.0, 18.0, 4.0)
    with pytest.raises(TubeSetError, match="one curvature scale and one length offset per tube"):
        scaled_tubes(tubes, [1.0, 1.0])
    with pytest.raises(TubeSetError, match=r"tubes\[1\]\.length_m"):
        scaled_tubes(tubes, 1.0, [0.0, 0.06, 0.0])  # tube 2 longer than tube 1
