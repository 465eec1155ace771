"""The four exploration strategies behave as Eqs. 12-15 define them."""

import numpy as np
import pytest
import torch

from ctr_policy.deploy.actor import Actor
from ctr_policy.learning.noise import AdaptiveParameterNoise, NoiseSettings, OrnsteinUhlenbeckNoise, make_action_noise, perturbable_parameters

ROT = np.radians(5.0)
EXT = 1e-3


def test_type1_single_sigma_and_type2_per_joint_sigma():
    rng = np.random.default_rng(0)
    t1 = make_action_noise("type1", 3, ROT, EXT, NoiseSettings(), rng)
    s1 = t1.sample(200_000).std(axis=0)
    np.testing.assert_allclose(s1, 0.35, rtol=0.02)
    t2 = make_action_noise("type2", 3, ROT, EXT, NoiseSettings(), rng)
    s2 = t2.sample(200_000).std(axis=0)
    np.testing.assert_allclose(s2[0::2], 0.025 / ROT, rtol=0.02)  # rad -> normalised
    np.testing.assert_allclose(s2[1::2], 0.00065 / EXT, rtol=0.02)  # m -> normalised


def test_noisy_actions_stay_in_bounds():
    t1 = make_action_noise("type1", 2, ROT, EXT, NoiseSettings(sigma_single=5.0), np.random.default_rng(0))
    out = t1(np.full((1000, 4), 0.9))
    assert out.min() >= -1 and out.max() <= 1


def test_type4_ou_pushes_extension_towards_its_mean_and_resets():
    rng = np.random.default_rng(0)
    ou = make_action_noise("type4", 2, ROT, EXT, NoiseSettings(), rng)
    assert isinstance(ou, OrnsteinUhlenbeckNoise)
    np.testing.assert_array_equal(ou.mean, [0, 1, 0, 1])
    ou.reset(4000)
    for _ in range(150):
        x = ou.sample(4000)
    expected = 1.0 - (1 - 0.3 * 0.01) ** 150  # E[x_t] for x_0 = 0
    assert x[:, 1::2].mean() == pytest.approx(expected, abs=0.01)
    assert abs(x[:, 0::2].mean()) < 0.01
    ou.reset(4000)
    assert np.all(ou.state == 0)


def test_type3_parameter_noise_skips_layer_norm_and_adapts():
    torch.manual_seed(0)
    actor = Actor(6, 4, (32, 32), layer_norm=True)
    noise = AdaptiveParameterNoise(0.2, 0.1, torch.Generator().manual_seed(0))
    noisy = noise.perturbed_copy(actor)
    for (name, p), (_, q) in zip(actor.named_parameters(), noisy.named_parameters()):
        is_ln = name.startswith("body.") and isinstance(actor.body[int(name.split(".")[1])], torch.nn.LayerNorm)
        assert torch.equal(p, q) == is_ln, name
    assert len(perturbable_parameters(actor)) == 6  # 3 Linear layers x (weight, bias)
    x = torch.randn(256, 6)
    sigma = noise.sigma
    d = noise.adapt(actor, x)
    assert noise.sigma == pytest.approx(sigma / 1.01 if d > 0.1 else sigma * 1.01)
    tiny = AdaptiveParameterNoise(1e-6, 0.5, torch.Generator().manual_seed(0))
    tiny.adapt(actor, x)
    assert tiny.sigma == pytest.approx(1e-6 * 1.01)


def test_unknown_noise_type_is_rejected():
    with pytest.raises(ValueError, match="noise_type"):
        make_action_noise("type5", 2, ROT, EXT, NoiseSettings(), np.random.default_rng())


@pytest.mark.parametrize("adapt_updates, adapt_interval, batches, expected", [
    (50, 10, 3, 3 * 40 // 50),  # 40 updates per batch: once every 50 updates
    (7, 10, 3, 3 * 40 // 7),
    (0, 2, 4, 2),  # the legacy rule: once every 2 episode batches
])
def test_type3_sigma_adapts_once_every_param_adapt_updates(tmp_path, adapt_updates, adapt_interval, batches, expected):
    """The trainer adapts type 3's sigma on the update count (stable-baselines' rule), not once per
    many episode batches: the earlier rule moved sigma by about 8 % in a whole 100k-step run."""
    import dataclasses

    from ctr_policy.learning.train import Trainer
    from ctr_policy.testing.policy_factories import small_train_config

    config = dataclasses.replace(small_train_config(tmp_path), noise_type="type3", param_adapt_updates=adapt_updates,
                                 param_adapt_interval=adapt_interval)
    trainer = Trainer(config)
    assert any(isinstance(m, torch.nn.LayerNorm) for m in trainer.agent.actor.modules())
    distances = []
    adapt = trainer.param_noise.adapt
    trainer.param_noise.adapt = lambda actor, x: distances.append(adapt(actor, x)) or distances[-1]
    sigma = trainer.param_noise.sigma
    for _ in range(batches):
        trainer.collect_episodes()
        trainer.train_batch(40)
    assert len(distances) == expected
    factors = [1 / 1.01 if d > config.param_sigma else 1.01 for d in distances]
    assert trainer.param_noise.sigma == pytest.approx(sigma * np.prod(factors))


def test_type3_actor_layer_norm_can_be_switched_off(tmp_path):
    import dataclasses

    from ctr_policy.learning.train import Trainer
    from ctr_policy.testing.policy_factories import small_train_config

    config = dataclasses.replace(small_train_config(tmp_path), noise_type="type3", param_noise_layer_norm=False)
    assert not any(isinstance(m, torch.nn.LayerNorm) for m in Trainer(config).agent.actor.modules())
