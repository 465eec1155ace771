"""The DDPG update's options: action penalty, learning-rate schedule, twin critics, TD3 smoothing and delay."""

import dataclasses

import pytest
import torch

from ctr_policy.learning.config import config_from_args
from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings


# DdpgSettings' defaults are TrainConfig's (twin critics, gamma 0.99, ...); these tests were written
# for Table 2's single-critic learner and keep it, so each one computes what it always did.
TABLE2 = dict(gamma=0.95, tau=0.001, twin_critics=False, fine_delta_scale_m=0.0)


def _settings(**changes) -> DdpgSettings:
    return DdpgSettings(**{**TABLE2, **changes})


def saturated_output_gradient(preactivation: bool) -> float:
    """Gradient of the actor loss on the bias of an output held at tanh(6), under a flat critic."""
    torch.manual_seed(0)
    agent = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), action_l2_preactivation=preactivation))
    with torch.no_grad():
        agent.actor.body[-1].bias[0] = 6.0
        for p in agent.critic.body[-1].parameters():
            p.zero_()
    agent.actor.zero_grad()
    agent.actor_loss(torch.zeros(32, agent.features.dim)).backward()
    return float(agent.actor.body[-1].bias.grad[0])


def test_preactivation_penalty_keeps_a_gradient_where_the_output_penalty_vanishes():
    on_output = saturated_output_gradient(False)
    on_preactivation = saturated_output_gradient(True)
    # d/du mean(tanh(u)^2) = 2 tanh(u) tanh'(u) / 4 ~ 1e-5; d/du mean(u^2) = 2 u / 4 ~ 3
    assert 0 < on_output < 1e-4
    assert on_preactivation > 2.5
    assert on_preactivation > 1e4 * on_output


def test_update_moves_the_actor_and_keeps_losses_finite():
    torch.manual_seed(1)
    agent = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), action_l2_preactivation=True))
    before = [p.clone() for p in agent.actor.parameters()]
    x = torch.randn(32, agent.features.dim)
    critic_loss, actor_loss = agent.update_tensors(x, torch.rand(32, 4) * 2 - 1, -torch.ones(32), x)
    assert torch.isfinite(critic_loss) and torch.isfinite(actor_loss)
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))


def test_learning_rate_schedule_is_constant_then_linear_to_the_final_scale():
    from ctr_policy.learning.config import TrainConfig

    config = TrainConfig(total_steps=500_000, lr_decay_start_steps=300_000, lr_final_scale=0.1)
    assert config.learning_rate_scale(0) == 1.0 and config.learning_rate_scale(300_000) == 1.0
    assert config.learning_rate_scale(400_000) == pytest.approx(0.55)
    assert config.learning_rate_scale(500_000) == pytest.approx(0.1)
    assert config.learning_rate_scale(600_000) == pytest.approx(0.1)
    assert TrainConfig().learning_rate_scale(10**6) == 1.0  # off by default

    agent = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), actor_lr=1e-3, critic_lr=2e-3))
    agent.set_learning_rate_scale(config.learning_rate_scale(400_000))
    assert agent.actor_opt.param_groups[0]["lr"] == pytest.approx(5.5e-4)
    assert agent.critic_opt.param_groups[0]["lr"] == pytest.approx(1.1e-3)


def test_bad_learning_rate_schedule_is_refused_naming_the_option(capsys):

    with pytest.raises(SystemExit):
        config_from_args(["--lr-final-scale", "0"])
    assert "--lr-final-scale" in capsys.readouterr().err


def test_twin_critics_target_is_the_minimum_of_both():
    torch.manual_seed(2)
    agent = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), twin_critics=True, gamma=0.5))
    with torch.no_grad():  # first target critic says -1 everywhere, second -3
        for critic, value in ((agent.critic_target.q1, -1.0), (agent.critic_target.q2, -3.0)):
            critic.body[-1].weight.zero_()
            critic.body[-1].bias.fill_(value)
        for critic in (agent.critic.q1, agent.critic.q2):
            critic.body[-1].weight.zero_()
            critic.body[-1].bias.zero_()
    x = torch.randn(8, agent.features.dim)
    critic_loss, _ = agent.update_tensors(x, torch.zeros(8, 4), torch.zeros(8), x)
    # target = 0 + 0.5 * min(-1, -3) = -1.5 for both online critics, which start at 0
    assert float(critic_loss) == pytest.approx(2 * 1.5**2, rel=1e-5)
    state = agent.state_dict()
    clone = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), twin_critics=True))
    clone.load_state_dict(state)
    torch.testing.assert_close(clone.critic.q_values(x, torch.zeros(8, 4))[1], agent.critic.q_values(x, torch.zeros(8, 4))[1])


def test_target_policy_smoothing_adds_clipped_noise_to_the_target_action():
    """With target_noise the target critic sees mu'(s') + clip(N(0, sigma^2), +-c), clipped to [-1, 1]."""
    torch.manual_seed(4)
    agent = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), target_noise=10.0, target_noise_clip=0.25))
    seen = []
    agent.critic_target.q_values = lambda x, a: (seen.append(a.clone()) or torch.zeros(len(a)),)
    x = torch.randn(64, agent.features.dim)
    with torch.no_grad():
        mu_target = agent.actor_target(x)  # before the update moves the target
    agent.update_tensors(x, torch.zeros(64, 4), torch.zeros(64), x)
    offset = seen[0] - mu_target
    clipped = seen[0].abs() < 1.0  # where the sum was not clipped to the action range
    assert bool(((seen[0] >= -1.0) & (seen[0] <= 1.0)).all())
    assert float(offset[clipped].abs().max()) <= 0.25 + 1e-6
    # sigma 10 >> clip: about 98 % of the noise draws are clipped to exactly +-0.25
    at_clip = ((offset[clipped].abs() - 0.25).abs() < 1e-6).float().mean()
    assert float(at_clip) > 0.9


def test_policy_delay_updates_actor_and_targets_every_nth_critic_update():
    torch.manual_seed(5)
    agent = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), policy_delay=2))
    x = torch.randn(32, agent.features.dim)
    actor_before = [p.clone() for p in agent.actor.parameters()]
    target_before = [p.clone() for p in agent.critic_target.parameters()]
    agent.update_tensors(x, torch.rand(32, 4) * 2 - 1, -torch.ones(32), x)
    assert all(torch.equal(a, b) for a, b in zip(actor_before, agent.actor.parameters()))
    assert all(torch.equal(a, b) for a, b in zip(target_before, agent.critic_target.parameters()))
    agent.update_tensors(x, torch.rand(32, 4) * 2 - 1, -torch.ones(32), x)
    assert not all(torch.equal(a, b) for a, b in zip(actor_before, agent.actor.parameters()))
    assert not all(torch.equal(a, b) for a, b in zip(target_before, agent.critic_target.parameters()))
    clone = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), policy_delay=2))
    clone.load_state_dict(agent.state_dict())
    assert clone.critic_updates == 2


@pytest.mark.parametrize("flags", [["--target-policy-noise", "-0.1"], ["--target-noise-clip", "0"], ["--policy-delay", "0"]])
def test_bad_td3_options_are_rejected_with_the_flag_named(flags, capsys):
    with pytest.raises(SystemExit):
        config_from_args(flags)
    assert flags[0] in capsys.readouterr().err


def test_policy_average_is_an_exponential_moving_average_of_the_actor():
    torch.manual_seed(6)
    tau = 0.25
    agent = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), policy_average_tau=tau))
    x = torch.randn(32, agent.features.dim)
    before = [p.clone() for p in agent.actor_average.parameters()]
    agent.update_tensors(x, torch.rand(32, 4) * 2 - 1, -torch.ones(32), x)
    for old, avg, new in zip(before, agent.actor_average.parameters(), agent.actor.parameters()):
        torch.testing.assert_close(avg, old + tau * (new - old))
    assert agent.policy_actor is agent.actor_average
    assert not torch.equal(agent.actor_average(x), agent.actor(x))
    clone = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,), policy_average_tau=tau))
    clone.load_state_dict(agent.state_dict())
    torch.testing.assert_close(clone.actor_average(x), agent.actor_average(x))
    plain = DdpgAgent(9, 3, 4, _settings(hidden_sizes=(16,)))
    assert plain.actor_average is None and plain.policy_actor is plain.actor


def test_trainer_saves_and_evaluates_the_averaged_actor(tmp_path):
    from ctr_policy.learning.config import TrainConfig
    from ctr_policy.deploy.policy_io import load_policy
    from ctr_policy.learning.train import Trainer

    config = TrainConfig(tubes="paper2", total_steps=600, num_envs=2, episode_steps=30, warmup_steps=120, batch_size=32,
                         hidden_sizes="16", eval_interval=600, eval_goals=10, policy_average_tau=0.01,
                         out_dir=str(tmp_path), progress=False)
    trainer = Trainer(config)
    trainer.run()
    x = torch.randn(5, trainer.agent.features.dim)
    saved = load_policy(tmp_path / "policy.pt")
    obs, goal = torch.randn(5, 9).numpy(), torch.randn(5, 3).numpy()
    np_avg = trainer.agent.act(obs, goal, actor=trainer.agent.actor_average)
    torch.testing.assert_close(torch.from_numpy(saved.act(obs, goal)), torch.from_numpy(np_avg))
    row = trainer.rows[-1]
    assert row["eval_online_success_rate"] != "" and row["eval_success_rate"] == trainer.evaluate()["success_rate"]
    assert not torch.equal(trainer.agent.actor(x), trainer.agent.actor_average(x))
    # averaging only watches: the same seed without it trains the very same actor
    plain = Trainer(dataclasses.replace(config, policy_average_tau=0.0, out_dir=str(tmp_path / "plain")))
    plain.run()
    for a, b in zip(plain.agent.actor.parameters(), trainer.agent.actor.parameters()):
        assert torch.equal(a, b)


def test_the_learner_defaults_have_one_home():
    """DdpgSettings and NoiseSettings default to what a default TrainConfig trains with."""
    from ctr_policy.learning.config import TrainConfig
    from ctr_policy.learning.noise import NoiseSettings

    assert DdpgSettings.from_config(TrainConfig()) == DdpgSettings()
    assert NoiseSettings.from_config(TrainConfig()) == NoiseSettings()
    c = TrainConfig(gamma=0.9, tau=0.2, learning_rate=3e-4, hidden_sizes="8,4", twin_critics=False, noise_type="type3",
                    sigma_single=0.1, param_sigma=0.5)
    s = DdpgSettings.from_config(c, (0.1, 0.2))
    assert (s.gamma, s.tau, s.actor_lr, s.critic_lr, s.hidden_sizes, s.twin_critics, s.layer_norm, s.extension_windows_m) == \
        (0.9, 0.2, 3e-4, 3e-4, (8, 4), False, True, (0.1, 0.2))
    assert (NoiseSettings.from_config(c).sigma_single, NoiseSettings.from_config(c).param_sigma) == (0.1, 0.5)
