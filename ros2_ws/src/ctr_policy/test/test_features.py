"""Network inputs: the extension-window coordinates agree with the constraints of Eqs. 4 and 5."""

import numpy as np
import pytest
import torch
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from ctr_policy.deploy.actor import GoalFeatures, extension_window_coordinates
from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings
from ctr_policy.deploy.policy_io import load_policy, policy_payload, save_policy
from ctr_sim.core.mdp import joint_observation
from ctr_sim.core.kinematics import paper_tubes, project_extensions, sample_joints


def window_coordinates(tubes, beta_m):
    lengths = torch.tensor(tubes.lengths_m, dtype=torch.float32)
    return extension_window_coordinates(torch.as_tensor(beta_m, dtype=torch.float32), lengths).numpy()


@pytest.mark.parametrize("n_tubes", [2, 3, 4])
def test_feasible_extensions_map_into_the_unit_box(n_tubes):
    tubes = paper_tubes(n_tubes)
    _, beta = sample_joints(tubes, np.random.default_rng(n_tubes), 2000)
    coords = window_coordinates(tubes, beta)
    assert coords.min() >= -1 - 1e-5 and coords.max() <= 1 + 1e-5
    assert coords.min() < -0.95 and coords.max() > 0.95  # uniform samples spread over the box


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 4), st.lists(st.floats(-0.3, 0.1, allow_nan=False), min_size=4, max_size=4), st.integers(0, 3))
def test_a_binding_constraint_reads_as_minus_or_plus_one(n_tubes, raw, push):
    """Push one extension far outside its window: after the projection it sits at a window end."""
    tubes = paper_tubes(n_tubes)
    i = push % n_tubes
    beta = np.asarray(raw[:n_tubes], dtype=np.float64)
    beta = project_extensions(tubes, beta)
    checked = 0
    for direction, end in ((+1.0, 1.0), (-1.0, -1.0)):
        pushed = beta.copy()
        pushed[i] += direction * 1.0  # a metre: beyond every window
        # project only tube i into its window under the (feasible) outer tubes
        projected = project_extensions(tubes, pushed)
        if np.allclose(projected[i + 1 :], beta[i + 1 :]) and (i == n_tubes - 1 or tubes.lengths_m[i] > tubes.lengths_m[i + 1]):
            assert window_coordinates(tubes, projected)[i] == pytest.approx(end, abs=1e-5)
            checked += 1
    # An example where neither push leaves the outer tubes alone proves nothing: hypothesis discards it
    # (and fails its health check if most examples are discarded, so the assertion above is reached).
    assume(checked > 0)


def test_features_read_the_extensions_from_the_observation():
    tubes = paper_tubes(3)
    alpha, beta = sample_joints(tubes, np.random.default_rng(0), 5)
    obs = joint_observation(alpha, beta, np.zeros((5, 3)))
    features = GoalFeatures(obs.shape[-1], 3, goal_delta_input=True, fine_delta_scale_m=0.002, extension_windows_m=tubes.lengths_m)
    x = features(torch.from_numpy(obs), torch.zeros(5, 3))
    assert x.shape == (5, features.dim) and features.dim == 12 + 3 * 3 + 3
    np.testing.assert_allclose(x[:, -3:].numpy(), window_coordinates(tubes, beta), atol=1e-6)


def test_window_lengths_must_fit_the_observation():
    with pytest.raises(ValueError, match="extension_windows_m"):
        GoalFeatures(12, 3, True, 0.0, extension_windows_m=(0.1, 0.05))


def test_policy_file_keeps_the_window_input(tmp_path):
    tubes = paper_tubes(2)
    torch.manual_seed(0)
    agent = DdpgAgent(9, 3, 4, DdpgSettings(hidden_sizes=(16,), fine_delta_scale_m=0.002, extension_windows_m=tubes.lengths_m))
    alpha, beta = sample_joints(tubes, np.random.default_rng(1), 50)
    obs = joint_observation(alpha, beta, np.full((50, 3), 0.1))
    goal = np.full((50, 3), 0.1, np.float32)
    agent.features.update(obs, obs[:, -3:], goal)
    payload = policy_payload(agent.features, agent.actor, tubes.to_dict(), {"step_preset": "release", "episode_steps": 150}, (16,), False)
    save_policy(payload, tmp_path / "p.pt")
    policy = load_policy(tmp_path / "p.pt")
    assert policy.features.extension_windows_m == tubes.lengths_m
    np.testing.assert_array_equal(policy.act(obs, goal), agent.act(obs, goal))
