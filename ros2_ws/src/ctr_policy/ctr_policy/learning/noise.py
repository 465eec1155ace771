"""The paper's four exploration strategies ("Exploration", Eqs. 12-15).

All action noise is added in the normalised action space [-1, 1]^(2n) of Eq. 7, where index
2i is the rotation of tube i+1 and index 2i+1 its extension; the sum is clipped to [-1, 1].

Units of the paper's sigmas (our reading, documented in docs/learning.md): the paper's search
found sigma = 0.35 for a single-sigma Gaussian, which only makes sense in normalised action
units; sigma_alpha = 0.025 and sigma_beta = 0.00065 (type 2) and sigma_beta = 0.00021 (type 4)
are far too small to matter in normalised units, and in physical units (rad and m per step)
they are 29 % of the 5 degree rotation limit and 65 % / 21 % of the 1 mm extension limit: they
are therefore read as rad and m and divided by the step limits. Parameter noise sigma = 0.24
is both the initial weight-space std and the target action-space distance (stable-baselines'
``AdaptiveParamNoiseSpec(initial_stddev, desired_action_stddev)``), in normalised units.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass

import numpy as np
import torch
from torch import nn

from ctr_policy.learning import exploration_defaults as defaults

NOISE_TYPES = ("type1", "type2", "type3", "type4")


class ActionNoise:
    """Additive action noise; ``reset`` at every episode start."""

    def reset(self, num_envs: int) -> None:  # pragma: no cover - trivial default
        pass

    def sample(self, num_envs: int) -> np.ndarray:
        raise NotImplementedError

    def __call__(self, action: np.ndarray) -> np.ndarray:
        return np.clip(action + self.sample(action.shape[0]), -1.0, 1.0)


class GaussianNoise(ActionNoise):
    """Eq. 12 with Sigma = diag(sigma^2): type 1 (one sigma) or type 2 (a sigma per joint kind)."""

    def __init__(self, sigma: np.ndarray, rng: np.random.Generator):
        self.sigma = np.asarray(sigma, dtype=np.float64)
        self.rng = rng

    def sample(self, num_envs: int) -> np.ndarray:
        return self.rng.standard_normal((num_envs, self.sigma.size)) * self.sigma


class OrnsteinUhlenbeckNoise(ActionNoise):
    """Eq. 13/14: x <- x + theta (mu - x) dt + sigma sqrt(dt) N(0, 1), x_0 = 0, reset per episode.

    ``dt = 0.01`` as in stable-baselines' OrnsteinUhlenbeckActionNoise, with which the paper
    trained; theta = 0.3 (paper).
    """

    def __init__(self, mean: np.ndarray, sigma: np.ndarray, rng: np.random.Generator, theta: float = 0.3, dt: float = 1e-2):
        self.mean = np.asarray(mean, dtype=np.float64)
        self.sigma = np.asarray(sigma, dtype=np.float64)
        self.theta = theta
        self.dt = dt
        self.rng = rng
        self.state = np.zeros((1, self.mean.size))

    def reset(self, num_envs: int) -> None:
        self.state = np.zeros((num_envs, self.mean.size))

    def sample(self, num_envs: int) -> np.ndarray:
        if self.state.shape[0] != num_envs:
            self.reset(num_envs)
        self.state = (
            self.state
            + self.theta * (self.mean - self.state) * self.dt
            + self.sigma * np.sqrt(self.dt) * self.rng.standard_normal(self.state.shape)
        )
        return self.state


def perturbable_parameters(module: nn.Module) -> list[torch.nn.Parameter]:
    """Parameters that parameter noise perturbs: everything except LayerNorm gains and biases."""
    skip = {id(p) for m in module.modules() if isinstance(m, nn.LayerNorm) for p in m.parameters()}
    return [p for p in module.parameters() if id(p) not in skip]


class AdaptiveParameterNoise:
    """Type 3, Eq. 15: a copy of the actor with N(0, sigma^2 I) added to its weights (Plappert et al. 2017).

    sigma adapts by ``adaptation_factor`` (1.01): down when the action-space distance between the
    actor and a perturbed copy, measured on replay batches, exceeds ``target_distance``, up
    otherwise. The exploring copy is re-perturbed at every episode start.
    """

    def __init__(self, initial_sigma: float, target_distance: float, generator: torch.Generator, adaptation_factor: float = 1.01):
        self.sigma = float(initial_sigma)
        self.target_distance = float(target_distance)
        self.adaptation_factor = adaptation_factor
        self.generator = generator
        self.last_distance = float("nan")

    def perturbed_copy(self, actor: nn.Module, sigma: float | None = None) -> nn.Module:
        """A detached copy of ``actor`` with Gaussian noise of std ``sigma`` on its perturbable weights."""
        sigma = self.sigma if sigma is None else sigma
        noisy = copy.deepcopy(actor)
        with torch.no_grad():
            for p in perturbable_parameters(noisy):
                p.add_(torch.randn(p.shape, generator=self.generator) * sigma)
        noisy.requires_grad_(False)
        return noisy

    def adapt(self, actor: nn.Module, inputs: torch.Tensor) -> float:
        """Measure d = sqrt(mean((mu(s) - mu~(s))^2)) on ``inputs`` and adapt sigma; returns d."""
        probe = self.perturbed_copy(actor)
        with torch.no_grad():
            distance = float(torch.sqrt(torch.mean((actor(inputs) - probe(inputs)) ** 2)))
        if distance > self.target_distance:
            self.sigma /= self.adaptation_factor
        else:
            self.sigma *= self.adaptation_factor
        self.last_distance = distance
        return distance


@dataclass(frozen=True)
class NoiseSettings:
    """The exploration hyperparameters; defaults from :mod:`ctr_policy.learning.exploration_defaults`
    (the paper's search results), the same table TrainConfig's defaults come from."""

    sigma_single: float = defaults.SIGMA_SINGLE
    """Type 1 sigma, normalised action units (paper: sigma = 0.35)."""
    sigma_rotation_rad: float = defaults.SIGMA_ROTATION_RAD
    """Type 2 and 4 rotation sigma in rad per step (paper: sigma_alpha = 0.025)."""
    sigma_extension_m: float = defaults.SIGMA_EXTENSION_M
    """Type 2 extension sigma in m per step (paper: sigma_beta = 0.00065)."""
    ou_sigma_extension_m: float = defaults.OU_SIGMA_EXTENSION_M
    """Type 4 extension sigma in m per step (paper: sigma_beta = 0.00021)."""
    ou_theta: float = defaults.OU_THETA
    """Type 4 mean-reversion rate theta (paper: 0.3)."""
    param_sigma: float = defaults.PARAM_SIGMA
    """Type 3 initial weight std and target action distance, normalised units (paper: 0.24)."""

    @classmethod
    def from_config(cls, c) -> "NoiseSettings":
        """The exploration settings of a :class:`ctr_policy.learning.config.TrainConfig` (the one
        mapping of its fields onto these)."""
        return cls(c.sigma_single, c.sigma_rotation_rad, c.sigma_extension_m, c.ou_sigma_extension_m, c.ou_theta, c.param_sigma)


def make_action_noise(
    noise_type: str, n_tubes: int, rotation_step_rad: float, extension_step_m: float, settings: NoiseSettings, rng: np.random.Generator
) -> ActionNoise | None:
    """The additive noise for types 1, 2 and 4 (None for type 3, which perturbs parameters)."""
    if noise_type not in NOISE_TYPES:
        raise ValueError(f"noise_type: must be one of {NOISE_TYPES}, got {noise_type!r}")
    if noise_type == "type1":
        return GaussianNoise(np.full(2 * n_tubes, settings.sigma_single), rng)
    if noise_type == "type2":
        per_tube = [settings.sigma_rotation_rad / rotation_step_rad, settings.sigma_extension_m / extension_step_m]
        return GaussianNoise(np.tile(per_tube, n_tubes), rng)
    if noise_type == "type4":
        # Eq. 14: rotation mean 0; extension long-term mean at the limit that extends the tubes
        # (+1 in normalised units: beta grows towards 0, which pushes the tube out).
        mean = np.tile([0.0, 1.0], n_tubes)
        sigma = np.tile([settings.sigma_rotation_rad / rotation_step_rad, settings.ou_sigma_extension_m / extension_step_m], n_tubes)
        return OrnsteinUhlenbeckNoise(mean, sigma, rng, theta=settings.ou_theta)
    return None
