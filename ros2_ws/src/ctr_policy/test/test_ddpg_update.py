"""The actor's action penalty: on the pre-activation it keeps a gradient on a saturated output."""

import torch

from ctr_policy.ddpg import DdpgAgent, DdpgSettings


def saturated_output_gradient(preactivation: bool) -> float:
    """Gradient of the actor loss on the bias of an output held at tanh(6), under a flat critic."""
    torch.manual_seed(0)
    agent = DdpgAgent(9, 3, 4, DdpgSettings(hidden_sizes=(16,), action_l2_preactivation=preactivation))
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
    agent = DdpgAgent(9, 3, 4, DdpgSettings(hidden_sizes=(16,), action_l2_preactivation=True))
    before = [p.clone() for p in agent.actor.parameters()]
    x = torch.randn(32, agent.features.dim)
    critic_loss, actor_loss = agent.update_tensors(x, torch.rand(32, 4) * 2 - 1, -torch.ones(32), x)
    assert torch.isfinite(critic_loss) and torch.isfinite(actor_loss)
    assert any(not torch.equal(a, b) for a, b in zip(before, agent.actor.parameters()))
