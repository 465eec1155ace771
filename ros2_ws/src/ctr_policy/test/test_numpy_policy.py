"""The NumPy (and ONNX) policy computes the torch actor's actions: shipped policies and every feature variant."""

import copy

import numpy as np
import pytest
import torch

from ctr_policy.control.controller import policy_increments, policy_step_sizes
from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings
from ctr_policy.deploy import mlp_kernel
from ctr_policy.deploy.numpy_policy import NumpyPolicy, load_numpy_policy
from ctr_policy.deploy.policy_io import Policy, load_policy, policy_payload
from ctr_policy.deploy.policy_paths import default_policy_path
from ctr_sim.core.mdp import joint_observation
from ctr_sim.core.kinematics import paper_tubes

SHIPPED = [2, 3, 4]


def torch_float64_actions(policy: Policy, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """The torch policy's computation in float64 (the reference; its float32 kernels round at about 1e-5)."""
    actor = copy.deepcopy(policy.actor).double()
    with torch.no_grad():
        x = policy.features(torch.from_numpy(obs.astype(np.float32)).double(), torch.from_numpy(goal.astype(np.float32)).double())
        return actor(x).numpy()


def random_inputs(n_tubes: int, count: int, seed: int):
    """Joint states over the whole joint range, tips and goals spread over the workspace and beyond
    (so that the normaliser's clipping is exercised), in metres."""
    rng = np.random.default_rng(seed)
    tubes = paper_tubes(n_tubes)
    lengths = np.asarray(tubes.lengths_m)
    rotation = rng.uniform(-np.pi, np.pi, (count, n_tubes))
    extension = -rng.uniform(0.0, 1.0, (count, n_tubes)) * lengths
    tip = rng.normal(0.0, 0.05, (count, 3)) * rng.choice([0.1, 1.0, 4.0], (count, 1))
    goal = tip + rng.normal(0.0, 0.01, (count, 3)) * rng.choice([0.01, 0.1, 1.0, 10.0], (count, 1))
    obs = joint_observation(rotation, extension, tip)
    return obs, goal.astype(np.float32), rotation, extension, tip


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "numpy"])
@pytest.mark.parametrize("n_tubes", SHIPPED)
def test_shipped_policy_matches_torch_to_1e6(n_tubes, compiled):
    path = default_policy_path(n_tubes)
    policy = load_policy(path)
    fast = NumpyPolicy(policy, compiled=compiled)
    assert fast.inference_path == ("compiled" if compiled else "numpy")
    obs, goal, rotation, extension, tip = random_inputs(n_tubes, 2000, seed=n_tubes)
    reference = torch_float64_actions(policy, obs, goal)
    np.testing.assert_allclose(fast.act(obs, goal), reference, rtol=0, atol=1e-6)
    one = np.stack([fast.act_one(o, g) for o, g in zip(obs[:300], goal[:300])])
    np.testing.assert_allclose(one, reference[:300], rtol=0, atol=1e-6)
    state = np.stack([fast.act_state(r, e, t, g) for r, e, t, g in zip(rotation[:300], extension[:300], tip[:300], goal[:300])])
    np.testing.assert_allclose(state, reference[:300], rtol=0, atol=1e-6)
    # against the float32 torch policy itself: equal to its own rounding
    np.testing.assert_allclose(fast.act(obs, goal), policy.act(obs, goal), rtol=0, atol=1e-4)
    assert (fast.tubes, fast.env, fast.n_tubes, fast.obs_dim, fast.source) == (policy.tubes, policy.env, policy.n_tubes, policy.obs_dim, policy.source)


@pytest.mark.parametrize("n_tubes", SHIPPED)
def test_control_step_is_the_same_with_either_policy(n_tubes):
    policy = load_policy(default_policy_path(n_tubes))
    fast = NumpyPolicy(policy)
    steps = policy_step_sizes(policy)
    obs, goal, rotation, extension, tip = random_inputs(n_tubes, 100, seed=10 + n_tubes)
    for r, e, t, g in zip(rotation, extension, tip, goal):
        rot_t, ext_t = policy_increments(policy, r, e, t, g, steps)
        rot_n, ext_n = policy_increments(fast, r, e, t, g, steps)
        np.testing.assert_allclose(rot_n, rot_t, rtol=0, atol=1e-4 * steps[0])
        np.testing.assert_allclose(ext_n, ext_t, rtol=0, atol=1e-4 * steps[1])


VARIANTS = {
    "paper features (no goal delta)": dict(goal_delta_input=False),
    "goal delta": dict(goal_delta_input=True),
    "goal delta + fine delta": dict(goal_delta_input=True, fine_delta_scale_m=0.002),
    "fine delta + extension windows": dict(goal_delta_input=True, fine_delta_scale_m=0.002, extension_windows_m=tuple(paper_tubes(3).lengths_m)),
    "layer norm": dict(goal_delta_input=True, fine_delta_scale_m=0.002, layer_norm=True),
}


@pytest.mark.parametrize("variant", list(VARIANTS))
def test_every_feature_variant_matches_torch(variant):
    torch.manual_seed(0)
    settings = DdpgSettings(hidden_sizes=(32, 32), **VARIANTS[variant])
    agent = DdpgAgent(12, 3, 6, settings)
    obs, goal, *_ = random_inputs(3, 500, seed=3)
    agent.features.update(obs, obs[:, -3:], goal)
    for p in agent.actor.parameters():  # larger weights than at initialisation: a harder comparison
        p.data.mul_(3.0)
    payload = policy_payload(agent.features, agent.actor, paper_tubes(3).to_dict(), {"step_preset": "release"},
                             settings.hidden_sizes, settings.layer_norm)
    policy = Policy(payload)
    reference = torch_float64_actions(policy, obs, goal)
    fast = NumpyPolicy(policy)
    assert fast.inference_path == ("batched" if "windows" in variant or "layer norm" in variant else "compiled")
    np.testing.assert_allclose(fast.act(obs, goal), reference, rtol=0, atol=1e-6)
    np.testing.assert_allclose(np.stack([fast.act_one(o, g) for o, g in zip(obs, goal)]), reference, rtol=0, atol=1e-6)
    plain = NumpyPolicy(policy, compiled=False)
    np.testing.assert_allclose(np.stack([plain.act_one(o, g) for o, g in zip(obs, goal)]), reference, rtol=0, atol=1e-6)
    fast32 = NumpyPolicy(policy, np.float32)
    np.testing.assert_allclose(fast32.act(obs, goal), policy.act(obs, goal), rtol=0, atol=1e-4)
    np.testing.assert_allclose(np.stack([fast32.act_one(o, g) for o, g in zip(obs, goal)]), policy.act(obs, goal), rtol=0, atol=1e-4)


def test_the_default_install_runs_the_compiled_kernel_and_it_equals_the_numpy_path():
    """numba is pinned (requirements/python.txt), so the shipped policies' act_one is the compiled call by
    default; it computes the NumPy path's float64 numbers (same products, summed in another order)."""
    assert mlp_kernel.AVAILABLE
    for n_tubes in SHIPPED:
        policy = load_policy(default_policy_path(n_tubes))
        default, plain = NumpyPolicy(policy), NumpyPolicy(policy, compiled=False)
        assert default.inference_path == "compiled" and plain.inference_path == "numpy"
        obs, goal, *_ = random_inputs(n_tubes, 500, seed=20 + n_tubes)
        for o, g in zip(obs, goal):
            a = default.act_one(o, g)
            assert a is not default.act_one(o, g)  # a new array per call, as the NumPy path returns
            np.testing.assert_allclose(a, plain.act_one(o, g), rtol=0, atol=1e-12)


def test_the_compiled_kernel_is_refused_where_it_does_not_apply():
    torch.manual_seed(0)
    for variant in ("layer norm", "fine delta + extension windows"):
        agent = DdpgAgent(12, 3, 6, DdpgSettings(hidden_sizes=(16, 16), **VARIANTS[variant]))
        payload = policy_payload(agent.features, agent.actor, paper_tubes(3).to_dict(), {"step_preset": "release"},
                                 (16, 16), VARIANTS[variant].get("layer_norm", False))
        assert NumpyPolicy(Policy(payload)).inference_path == "batched"
        with pytest.raises(ValueError, match="compiled"):
            NumpyPolicy(Policy(payload), compiled=True)
    with pytest.raises(ValueError, match="compiled"):
        NumpyPolicy(load_policy(default_policy_path(2)), np.float32, compiled=True)
    with pytest.raises(ValueError, match="linears"):
        mlp_kernel.MlpKernel(np.zeros((2, 3)), 2, -np.ones(2), np.ones(2), [(np.full((4, 2), 0.1), np.zeros(4))])


def test_wrong_sizes_and_dtype_are_refused():
    fast = load_numpy_policy(default_policy_path(2))
    obs, goal, *_ = random_inputs(2, 4, seed=0)
    with pytest.raises(ValueError, match="obs"):
        fast.act(obs[:, :5], goal)
    with pytest.raises(ValueError, match="goal"):
        fast.act(obs, goal[:, :2])
    with pytest.raises(ValueError, match="dtype"):
        NumpyPolicy(load_policy(default_policy_path(2)), np.int32)


@pytest.mark.parametrize("n_tubes", SHIPPED)
def test_onnx_export_matches(n_tubes):
    pytest.importorskip("onnxruntime")
    from ctr_policy.deploy.onnx_policy import OnnxPolicy

    policy = load_policy(default_policy_path(n_tubes))
    obs, goal, *_ = random_inputs(n_tubes, 2000, seed=20 + n_tubes)
    onnx_policy = OnnxPolicy(NumpyPolicy(policy))
    np.testing.assert_allclose(onnx_policy.act(obs, goal), torch_float64_actions(policy, obs, goal), rtol=0, atol=1e-6)
    np.testing.assert_allclose(onnx_policy.act(obs[:1], goal[:1]), torch_float64_actions(policy, obs[:1], goal[:1]), rtol=0, atol=1e-6)


def test_onnx_export_refuses_layer_norm():
    pytest.importorskip("onnx")
    from ctr_policy.deploy.onnx_policy import policy_to_onnx

    torch.manual_seed(0)
    settings = DdpgSettings(hidden_sizes=(8,), layer_norm=True)
    agent = DdpgAgent(12, 3, 6, settings)
    policy = Policy(policy_payload(agent.features, agent.actor, paper_tubes(3).to_dict(), {}, (8,), True))
    with pytest.raises(ValueError, match="layer_norm"):
        policy_to_onnx(NumpyPolicy(policy))
