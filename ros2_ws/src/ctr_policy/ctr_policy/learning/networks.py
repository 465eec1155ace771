"""The critics (paper "Policy learning"; Table 2: three hidden layers of 128 units); the actor is
:mod:`ctr_policy.deploy.actor` (it is deployed)."""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn

from ctr_policy.deploy.actor import mlp


class Critic(nn.Module):
    """Action-value Q(s, a) (Eq. 1): normalised input and action -> scalar."""

    def __init__(self, in_dim: int, action_dim: int, hidden: Sequence[int] = (128, 128, 128)):
        super().__init__()
        self.body = mlp(in_dim + action_dim, hidden, 1)

    def forward(self, x: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.body(torch.cat([x, action], dim=-1)).squeeze(-1)

    def q_values(self, x: torch.Tensor, action: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """Every estimate of Q(s, a) this critic holds: one (see :class:`TwinCritic`)."""
        return (self(x, action),)


class TwinCritic(nn.Module):
    """Two independent critics (clipped double Q, Fujimoto et al. 2018, "TD3").

    ``forward`` is the first critic (what the actor ascends); :meth:`q_values` gives both, and
    the Bellman target uses their minimum, which counters the over-estimation of a single critic.
    """

    def __init__(self, in_dim: int, action_dim: int, hidden: Sequence[int] = (128, 128, 128)):
        super().__init__()
        self.q1 = Critic(in_dim, action_dim, hidden)
        self.q2 = Critic(in_dim, action_dim, hidden)

    def forward(self, x: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.q1(x, action)

    def q_values(self, x: torch.Tensor, action: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        return self.q1(x, action), self.q2(x, action)
