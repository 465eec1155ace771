"""The deployed policy's torch modules: the observation features and the actor (paper "Policy learning").

:class:`GoalFeatures` turns an observation and a goal into the normalised network input (Eq. 6's
state: Eq. 2 per tube, the tip, the goal, plus the additions the config switches on);
:class:`Actor` is mu(s | theta_mu) (Table 2: three hidden layers of 128 units). The learner
(:mod:`ctr_policy.learning.ddpg`) trains them; :mod:`ctr_policy.deploy.policy_io` saves and loads
them without the learner, and :mod:`ctr_policy.deploy.numpy_policy` evaluates them in NumPy.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import torch
from torch import nn

from ctr_policy.deploy.normalizer import RunningNormalizer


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



def extension_window_coordinates(beta_m: torch.Tensor, lengths_m: torch.Tensor) -> torch.Tensor:
    """Each extension's place in its feasible window (Eqs. 4 and 5), mapped to [-1, 1].

    The windows are those of :func:`ctr_sim.core.kinematics.project_extensions`: beta_n in
    [-L_n, 0]; beta_i in [beta_{i+1} - (L_i - L_{i+1}), beta_{i+1}] for i < n. -1 is the lower
    end (tube i retracted as far as the constraints allow), +1 the upper end. A window of zero
    width (two tubes of equal length) gives 0.
    """
    upper = torch.cat([beta_m[..., 1:], torch.zeros_like(beta_m[..., :1])], dim=-1)
    width = torch.cat([lengths_m[:-1] - lengths_m[1:], lengths_m[-1:]])
    safe = torch.where(width > 0, width, torch.ones_like(width))
    coordinate = 2.0 * (beta_m - (upper - width)) / safe - 1.0
    return torch.where(width > 0, coordinate, torch.zeros_like(coordinate))


class GoalFeatures(nn.Module):
    """Normalised network input from observations and goals (both float32 tensors)."""

    def __init__(self, obs_dim: int, goal_dim: int, goal_delta_input: bool, fine_delta_scale_m: float = 0.0, extension_windows_m: Sequence[float] = ()):
        super().__init__()
        self.obs_dim = obs_dim
        self.goal_dim = goal_dim
        self.goal_delta_input = goal_delta_input
        self.fine_delta_scale_m = float(fine_delta_scale_m)
        self.extension_windows_m = tuple(float(x) for x in extension_windows_m)
        if self.extension_windows_m and 3 * len(self.extension_windows_m) + goal_dim != obs_dim:
            raise ValueError(f"extension_windows_m: {len(self.extension_windows_m)} tube lengths do not fit an observation of size {obs_dim}")
        self.register_buffer("_lengths_m", torch.tensor(self.extension_windows_m, dtype=torch.float32), persistent=False)
        self.obs_norm = RunningNormalizer(obs_dim)
        self.goal_norm = RunningNormalizer(goal_dim)
        self.delta_norm = RunningNormalizer(goal_dim)

    @property
    def dim(self) -> int:
        return self.obs_dim + self.goal_dim * (1 + int(self.goal_delta_input) + int(self.fine_delta_scale_m > 0)) + len(self.extension_windows_m)

    def update(self, obs: np.ndarray, achieved: np.ndarray, goal: np.ndarray) -> None:
        self.obs_norm.update(obs)
        self.goal_norm.update(goal)
        self.delta_norm.update(goal - achieved)

    def forward(self, obs: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
        parts = [self.obs_norm(obs), self.goal_norm(goal)]
        delta = goal - obs[..., -self.goal_dim :]
        if self.goal_delta_input:
            parts.append(self.delta_norm(delta))
        if self.fine_delta_scale_m > 0:
            parts.append(torch.tanh(delta * (1.0 / self.fine_delta_scale_m)))
        if self.extension_windows_m:
            beta_m = obs[..., 2 : 3 * len(self.extension_windows_m) : 3]  # Eq. 2 layout: (cos, sin, beta) per tube
            parts.append(extension_window_coordinates(beta_m, self._lengths_m))
        return torch.cat(parts, dim=-1)

    def stats(self) -> dict:
        return {"obs": self.obs_norm.state_dict(), "goal": self.goal_norm.state_dict(), "delta": self.delta_norm.state_dict()}

    def load_stats(self, stats: dict) -> None:
        self.obs_norm.load_state_dict(stats["obs"])
        self.goal_norm.load_state_dict(stats["goal"])
        self.delta_norm.load_state_dict(stats["delta"])
