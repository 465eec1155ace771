"""Hold still and average: a filter in front of any controller for a noisy tracker (rung 4 of the ladder).

A concentric tube robot is quasi-static: between commands its tip does not move, so the tip a
tracker reports while the robot holds still is the same point plus independent noise, and the mean
of ``k`` readings has 1/sqrt(k) of the noise (0.8 mm per axis, 16 readings: 0.2 mm). The same holds
for joint encoders. :class:`HoldAndAverage` wraps a controller (``act(obs, goal)`` on batches, as in
:mod:`ctr_policy.control.controllers`) and, per robot:

* shows the wrapped controller the mean of the observations received since the robot last moved
  (Eq. 2's cos / sin alpha_i averaged and put back on the unit circle, beta_i and the tip averaged);
  while the robot moves that is the latest observation, so far from the goal nothing changes;
* lets a command through once the averaged error is resolved (before the noise is known, from
  ``noise_m`` or ``min_noise_samples`` pooled readings, every command waits for ``window``): at least ``z`` standard errors of
  the averaged tip (the tracker's noise, estimated from the readings themselves while robots hold
  still, pooled over robots and time), or after ``window`` readings; far from the goal one reading
  resolves the error, so nothing waits there; a command starts a new average at the position it
  moves to;
* holds still, averaging on, while the error averaged over ``window`` readings or more is within
  ``hold_m``: a reading's noise is not a reason to move.

The wrapped controller is called on every step with the averaged observation, so its own state
(the fine stage's local Jacobian, which a step without motion does not change) stays consistent.
No kinematic model; the parameters are the tracker's noise level expressed as a window and radii.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctr_sim.core.mdp import OBSERVATION_PER_TUBE, goal_errors_m


@dataclass(frozen=True)
class AveragingSettings:
    """``window``: the most readings averaged before a command; ``z``: how many standard errors of
    the averaged tip the averaged error must exceed for a command before ``window``; ``hold_m``: the
    averaged error (m) within which a robot holds still; ``min_noise_samples``: pooled readings before
    the noise estimate is used (until then every command waits for ``window``); ``noise_m``: the
    tracker's noise when known (its data sheet), which skips the estimate."""

    window: int = 8
    z: float = 2.0
    hold_m: float = 0.5e-3
    min_noise_samples: int = 64
    noise_m: float | None = None  # the tracker's noise (m, per axis) when known; None: estimated from the readings

    def __post_init__(self) -> None:
        if not (isinstance(self.window, int) and self.window >= 1):
            raise ValueError(f"window: must be an integer >= 1, got {self.window!r}")
        if not (isinstance(self.min_noise_samples, int) and self.min_noise_samples >= 2):
            raise ValueError(f"min_noise_samples: must be an integer >= 2, got {self.min_noise_samples!r}")
        if self.noise_m is not None and not (np.isfinite(self.noise_m) and self.noise_m >= 0.0):
            raise ValueError(f"noise_m: must be a finite standard deviation >= 0 m or None, got {self.noise_m!r}")
        for name in ("z", "hold_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: must be finite and >= 0, got {value!r}")


class HoldAndAverage:
    """``inner`` behind the hold-and-average filter (see the module docstring)."""

    def __init__(self, inner, n_tubes: int, settings: AveragingSettings | None = None):
        self.inner, self.n_tubes = inner, int(n_tubes)
        self.settings = settings or AveragingSettings()
        self._noise_ss, self._noise_dof = 0.0, 0  # pooled squared deviations of still readings (m^2), degrees of freedom
        self._sum = self._tip_sq = self._count = None

    def reset(self, num_envs: int) -> None:
        """A new goal (or batch of goals): the averages start afresh; the noise estimate, the tracker's, is kept."""
        self._sum = None  # (N, obs_dim) sum of the observations since the robot last moved
        self._tip_sq = None  # (N,) sum of the squared tip readings (m^2, over the axes) since then
        self._count = None  # (N,) how many
        if hasattr(self.inner, "reset"):
            self.inner.reset(num_envs)

    @property
    def noise_m(self) -> float | None:
        """The tracker's noise (m, per axis): ``settings.noise_m``, else estimated from readings while still
        (None before ``min_noise_samples``)."""
        if self.settings.noise_m is not None:
            return float(self.settings.noise_m)
        if self._noise_dof < self.settings.min_noise_samples:
            return None
        return float(np.sqrt(self._noise_ss / self._noise_dof))

    def _averaged(self, obs: np.ndarray) -> np.ndarray:
        mean = self._sum / self._count[:, None]
        k = OBSERVATION_PER_TUBE * self.n_tubes
        cos, sin = mean[:, 0:k:3], mean[:, 1:k:3]
        norm = np.maximum(np.hypot(cos, sin), 1e-12)  # the circular mean of alpha_i, back on the unit circle
        mean[:, 0:k:3], mean[:, 1:k:3] = cos / norm, sin / norm
        return mean.astype(obs.dtype)

    def act(self, obs: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs)
        if self._sum is None or len(self._sum) != len(obs):
            self._sum, self._tip_sq, self._count = np.zeros(obs.shape, dtype=float), np.zeros(len(obs)), np.zeros(len(obs))
        tip = obs[:, -3:].astype(float)
        self._sum += obs
        self._tip_sq += np.einsum("ij,ij->i", tip, tip)
        self._count += 1
        seen = self._averaged(obs)
        action = np.array(self.inner.act(seen, goal_m), dtype=np.float32, copy=True)
        s = self.settings
        error_m = goal_errors_m(seen[:, -3:], np.asarray(goal_m, dtype=float))
        noise = self.noise_m
        if noise is None:
            resolved = np.zeros(len(obs), dtype=bool)
        else:  # the averaged tip's standard error (3 axes) against the averaged error
            resolved = error_m >= s.z * noise * np.sqrt(3.0 / self._count)
        full = self._count >= s.window
        action[~(resolved | full) | (full & (error_m <= s.hold_m))] = 0.0
        moved = np.any(action != 0.0, axis=1)
        if moved.any():  # the readings of the still period it ends: deviations from their mean, pooled
            mean_tip = self._sum[moved, -3:] / self._count[moved, None]
            self._noise_ss += float(np.sum(self._tip_sq[moved] - self._count[moved] * np.einsum("ij,ij->i", mean_tip, mean_tip)))
            self._noise_dof += int(3 * np.sum(self._count[moved] - 1))
            self._sum[moved], self._tip_sq[moved], self._count[moved] = 0.0, 0.0, 0
        return action
