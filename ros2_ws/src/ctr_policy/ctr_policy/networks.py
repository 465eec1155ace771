"""Actor and critic MLPs (paper "Policy learning"; Table 2: three hidden layers of 128 units)."""

from __future__ import annotations

from typing import Sequence

import torch
from torch import nn


def mlp(in_dim: int, hidden: Sequence[int], out_dim: int, layer_norm: bool = False) -> nn.Sequential:
    """Linear-ReLU stack; with ``layer_norm`` a LayerNorm follows every hidden Linear (Plappert et al. 2017)."""
    layers: list[nn.Module] = []
    prev = in_dim
    for width in hidden:
        layers.append(nn.Linear(prev, width))
        if layer_norm:
            layers.append(nn.LayerNorm(width))
        layers.append(nn.ReLU())
        prev = width
    layers.append(nn.Linear(prev, out_dim))
    return nn.Sequential(*layers)


class Actor(nn.Module):
    """Deterministic policy mu(s | theta_mu): normalised input -> action in [-1, 1]^action_dim."""

    def __init__(self, in_dim: int, action_dim: int, hidden: Sequence[int] = (128, 128, 128), layer_norm: bool = False):
        super().__init__()
        self.body = mlp(in_dim, hidden, action_dim, layer_norm)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.body(x))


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
