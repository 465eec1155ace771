"""Hold still and average (ctr_policy.control.measurement_averaging): what the wrapped controller sees,
when the robot waits and holds, the noise estimate, and that it helps a controller behind a noisy tracker."""

from __future__ import annotations

import numpy as np
import pytest

from ctr_policy.control.controllers import make_controller
from ctr_policy.control.measurement_averaging import AveragingSettings, HoldAndAverage
from ctr_policy.evaluation.rollout import Disturbance, evaluate_actions
from ctr_sim.core.kinematics import paper_tubes
from ctr_sim.core.limits import StepLimits
from ctr_sim.core.mdp import joint_observation

GOAL = np.array([[0.0, 0.0, 0.1]])


class Recorder:
    """A stand-in controller: always the same action; remembers what it was shown."""

    def __init__(self, action):
        self.action, self.seen = np.asarray(action, dtype=np.float32), []

    def act(self, obs, goal):
        self.seen.append(np.array(obs))
        return np.tile(self.action, (len(obs), 1))


def _obs(tip, alpha=(0.3, -0.2)):
    return joint_observation(np.array([alpha]), np.array([[-0.02, -0.01]]), np.asarray(tip, dtype=float)[None])


def test_the_wrapped_controller_sees_the_mean_of_still_readings_on_the_unit_circle():
    inner = Recorder(np.zeros(4))  # never moves: every reading is of the same position
    wrapper = HoldAndAverage(inner, 2, AveragingSettings(window=4, noise_m=1e-3))
    rng = np.random.default_rng(0)
    tips, alphas = [], []
    for _ in range(6):
        tip = GOAL[0] + rng.normal(0.0, 1e-3, 3)
        alpha = np.array([0.3, -0.2]) + rng.normal(0.0, 0.02, 2)
        tips.append(tip)
        alphas.append(alpha)
        wrapper.act(_obs(tip, alpha), GOAL)
    seen = inner.seen[-1][0]
    np.testing.assert_allclose(seen[-3:], np.mean(tips, axis=0), atol=1e-7)
    np.testing.assert_allclose(np.hypot(seen[0:6:3], seen[1:6:3]), 1.0, atol=1e-6)
    mean_alpha = np.arctan2(np.mean(np.sin(alphas), axis=0), np.mean(np.cos(alphas), axis=0))
    np.testing.assert_allclose(np.arctan2(seen[1:6:3], seen[0:6:3]), mean_alpha, atol=1e-6)


def test_far_from_the_goal_commands_pass_at_once_and_near_it_they_wait_for_the_window():
    move = np.full(4, 0.5)
    far = HoldAndAverage(Recorder(move), 2, AveragingSettings(window=8, noise_m=0.8e-3))
    for _ in range(3):  # 30 mm away: one reading resolves the error
        np.testing.assert_array_equal(far.act(_obs(GOAL[0] + [0.03, 0, 0]), GOAL)[0], move)
    near = HoldAndAverage(Recorder(move), 2, AveragingSettings(window=8, z=2.0, noise_m=0.8e-3))
    actions = [near.act(_obs(GOAL[0] + [0.0015, 0, 0]), GOAL)[0] for _ in range(8)]
    # 1.5 mm against 2 standard errors of the mean of k readings (2 * 0.8 * sqrt(3 / k) mm): resolved at k = 4
    assert [bool(a.any()) for a in actions] == [False, False, False, True, False, False, False, True]


def test_within_hold_m_the_robot_holds_still_however_long():
    wrapper = HoldAndAverage(Recorder(np.full(4, 0.2)), 2, AveragingSettings(window=4, hold_m=0.5e-3, noise_m=0.8e-3))
    actions = np.array([wrapper.act(_obs(GOAL[0] + [0.0003, 0, 0]), GOAL)[0] for _ in range(50)])
    assert not actions.any()


def test_the_noise_is_estimated_from_still_readings():
    sigma = 0.8e-3
    wrapper = HoldAndAverage(Recorder(np.full(4, 0.1)), 2, AveragingSettings(window=8, min_noise_samples=64))
    rng = np.random.default_rng(3)
    assert wrapper.noise_m is None
    obs = np.repeat(_obs(GOAL[0] + [0.002, 0, 0]), 200, axis=0)
    for _ in range(40):
        noisy = obs.copy()
        noisy[:, -3:] += rng.normal(0.0, sigma, (200, 3))
        wrapper.act(noisy, np.repeat(GOAL, 200, axis=0))
    assert wrapper.noise_m == pytest.approx(sigma, rel=0.05)


def test_bad_settings_are_refused_naming_the_field():
    for kwargs, field in (({"window": 0}, "window"), ({"z": float("nan")}, "z"), ({"hold_m": -1.0}, "hold_m"),
                          ({"noise_m": float("inf")}, "noise_m"), ({"min_noise_samples": 1}, "min_noise_samples")):
        with pytest.raises(ValueError, match=field):
            AveragingSettings(**kwargs)


def test_hold_and_average_beats_the_bare_controller_behind_a_noisy_tracker():
    """Must improve: the Jacobian controller on 2 tubes behind a 0.8 mm tracker holds more goals within 1 mm."""
    tubes, limits = paper_tubes(2), StepLimits.preset("release")
    noisy = Disturbance(0.8e-3, seed=5)
    bare = evaluate_actions(make_controller("jacobian", tubes, limits), tubes, goals=200, seed=11, disturbance=noisy)
    averaged = evaluate_actions(HoldAndAverage(make_controller("jacobian", tubes, limits), 2), tubes, goals=200, seed=11, disturbance=noisy)
    assert averaged["held_success_rate"] >= bare["held_success_rate"] + 0.15, (bare["held_success_rate"], averaged["held_success_rate"])
    assert averaged["held_median_error_mm"] < 0.5 < bare["held_median_error_mm"]
