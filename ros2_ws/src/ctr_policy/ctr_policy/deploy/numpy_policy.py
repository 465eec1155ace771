"""The deployed policy as a NumPy MLP: the torch actor's computation without torch or autograd.

:class:`NumpyPolicy` holds the same numbers as a :class:`ctr_policy.deploy.policy_io.Policy` (actor
weights, the three running normalisers, the goal-delta and fine-delta features, the optional
extension-window coordinates) as arrays and evaluates exactly what
``Actor(GoalFeatures(obs, goal))`` evaluates (:mod:`ctr_policy.deploy.actor`):

    x = [clip((obs - m_o) / s_o), clip((g - m_g) / s_g), clip((g - tip - m_d) / s_d),
         tanh((g - tip) / fine_delta_scale_m), window coordinates of beta (Eqs. 4, 5)]
    a = tanh(W_L relu(... relu(W_1 x + b_1) ...) + b_L)

(Eq. 6's state of obs and goal, Eq. 2's joint layout; the actor mu(s | theta_mu) of the paper's
"Policy learning"). The clip range is each normaliser's (5 by default).

Two entry points:

* :meth:`NumpyPolicy.act`: batched, (..., 3n + 3) observations and (..., 3) goals, the same
  signature as ``Policy.act``.
* :meth:`NumpyPolicy.act_one`: one observation and goal, written for the control loop: all
  buffers are preallocated, every bias is folded into its weight matrix (the input carries a
  trailing 1), and the three normalisers are one subtract / multiply / clip over the stacked
  input, so one call is about a dozen NumPy operations and allocates only the returned action.

Precision: inputs are rounded to float32 (what the torch policy receives), then everything is
computed in float64 by default. The float32 torch actor is itself only accurate to about 2e-5 in
the action on the shipped policies (its batched and one-sample kernels differ by that much), so
the reference that the NumPy policy matches to 1e-6 is the same torch computation in float64
(``test_numpy_policy.py``: agreement to about 1e-15); ``dtype=np.float32`` matches the float32
torch actor to its own rounding (about 3e-5).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["NumpyPolicy", "load_numpy_policy"]


def _window_coordinates(beta_m: np.ndarray, lengths_m: np.ndarray) -> np.ndarray:
    """NumPy twin of :func:`ctr_policy.learning.ddpg.extension_window_coordinates` (in ``lengths_m``'s dtype)."""
    upper = np.concatenate([beta_m[..., 1:], np.zeros_like(beta_m[..., :1])], axis=-1)
    width = np.concatenate([lengths_m[:-1] - lengths_m[1:], lengths_m[-1:]])
    safe = np.where(width > 0, width, 1.0).astype(lengths_m.dtype)
    coordinate = 2.0 * (beta_m - (upper - width)) / safe - 1.0
    return np.where(width > 0, coordinate, 0.0).astype(lengths_m.dtype)


class NumpyPolicy:
    """A trained deterministic policy evaluated with NumPy: ``act(obs, goal)`` -> actions in [-1, 1].

    Built from a loaded torch :class:`~ctr_policy.deploy.policy_io.Policy` (:meth:`from_policy`) or from
    a policy file (:func:`load_numpy_policy`); exposes the same metadata (``tubes``, ``env``,
    ``extra``, ``source``, ``obs_dim``, ``action_dim``, ``n_tubes``).
    """

    def __init__(self, policy, dtype=np.float64):
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.float32, np.float64):
            raise ValueError(f"dtype: must be float32 or float64, got {self.dtype}")

        def _np(tensor) -> np.ndarray:
            return tensor.detach().cpu().numpy().astype(self.dtype)

        features = policy.features
        self.source = policy.source
        self.tubes = policy.tubes
        self.env = policy.env
        self.extra = policy.extra
        self.obs_dim = int(policy.obs_dim)
        self.action_dim = int(policy.action_dim)
        self.goal_dim = int(features.goal_dim)
        self.goal_delta_input = bool(features.goal_delta_input)
        self.fine_delta_scale_m = float(features.fine_delta_scale_m)
        self.extension_windows_m = np.asarray(features.extension_windows_m, dtype=self.dtype)

        norms = [features.obs_norm, features.goal_norm] + ([features.delta_norm] if self.goal_delta_input else [])
        self._mean = np.concatenate([_np(n.mean) for n in norms])
        self._std = np.concatenate([_np(n.std) for n in norms])
        self._clip = np.concatenate([np.full(n.size, n.clip_range, dtype=self.dtype) for n in norms])
        self._norm_dim = self._mean.size

        # Layers of actor.body in order: Linear, [LayerNorm], ReLU, ..., Linear (tanh applied after).
        from torch import nn

        self._layers: list[tuple[str, tuple]] = []
        for module in policy.actor.body:
            if isinstance(module, nn.Linear):
                self._layers.append(("linear", (_np(module.weight), _np(module.bias))))
            elif isinstance(module, nn.LayerNorm):
                self._layers.append(("layer_norm", (_np(module.weight), _np(module.bias), float(module.eps))))
            elif isinstance(module, nn.ReLU):
                self._layers.append(("relu", ()))
            else:
                raise TypeError(f"policy {self.source}: actor layer {type(module).__name__} has no NumPy equivalent")
        self.in_dim = self._layers[0][1][0].shape[1]
        if self.in_dim != features.dim:
            raise ValueError(f"policy {self.source}: the actor takes {self.in_dim} inputs, the features give {features.dim}")
        self._layer_norm = any(kind == "layer_norm" for kind, _ in self._layers)
        self._build_single_sample_path()

    @classmethod
    def from_policy(cls, policy, dtype=np.float64) -> "NumpyPolicy":
        return cls(policy, dtype)

    @property
    def n_tubes(self) -> int:
        return self.action_dim // 2

    # --- batched --------------------------------------------------------------------------------
    def _features(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        delta = goal - obs[..., -self.goal_dim:]
        raw = [obs, goal] + ([delta] if self.goal_delta_input else [])
        normed = np.clip((np.concatenate(raw, axis=-1) - self._mean) / self._std, -self._clip, self._clip)
        parts = [normed]
        if self.fine_delta_scale_m > 0:
            parts.append(np.tanh(delta * self.dtype.type(1.0 / self.fine_delta_scale_m)))
        if self.extension_windows_m.size:
            beta_m = obs[..., 2: 3 * self.extension_windows_m.size: 3]
            parts.append(_window_coordinates(beta_m, self.extension_windows_m))
        return np.concatenate(parts, axis=-1).astype(self.dtype, copy=False)

    def act(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Actions (..., 2n) in [-1, 1] for observations (..., 3n+3) and goals (..., 3) in metres."""
        obs = np.asarray(obs, np.float32).astype(self.dtype, copy=False)  # the torch policy's input precision
        goal = np.asarray(goal, np.float32).astype(self.dtype, copy=False)
        if obs.shape[-1] != self.obs_dim:
            raise ValueError(f"obs: expected last dimension {self.obs_dim}, got {obs.shape}")
        if goal.shape[-1] != 3:
            raise ValueError(f"goal: expected last dimension 3, got {goal.shape}")
        x = self._features(obs, goal)
        for kind, params in self._layers:
            if kind == "linear":
                weight, bias = params
                x = x @ weight.T + bias
            elif kind == "relu":
                x = np.maximum(x, 0.0)
            else:
                weight, bias, eps = params
                mean = x.mean(axis=-1, keepdims=True)
                var = np.square(x - mean).mean(axis=-1, keepdims=True)
                x = (x - mean) / np.sqrt(var + eps) * weight + bias
        return np.tanh(x)

    # --- one sample, preallocated ---------------------------------------------------------------
    def _build_single_sample_path(self) -> None:
        """Augmented weights [W | b] and buffers whose last entry is a constant 1."""
        self._fast = not self._layer_norm
        self._obs32 = np.empty(self.obs_dim, dtype=np.float32)
        self._goal32 = np.empty(self.goal_dim, dtype=np.float32)
        self._trig = np.empty(self.n_tubes, dtype=float)
        if not self._fast:
            return
        linears = [params for kind, params in self._layers if kind == "linear"]
        self._aug_weights = [np.ascontiguousarray(np.concatenate([w, b[:, None]], axis=1)) for w, b in linears]
        # Buffers: the input of each Linear, with a trailing 1 for the bias column.
        self._inputs = [np.ones(w.shape[1], dtype=self.dtype) for w in self._aug_weights]
        self._out = np.empty(self._aug_weights[-1].shape[0], dtype=self.dtype)
        self._raw = np.empty(self._norm_dim, dtype=self.dtype)
        self._neg_clip = -self._clip
        self._fine_scale = self.dtype.type(1.0 / self.fine_delta_scale_m) if self.fine_delta_scale_m > 0 else None

    def act_one(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The action (2n,) for one observation (3n+3,) and goal (3,), in metres; see the module docstring.

        Falls back to :meth:`act` for networks with LayerNorm.
        """
        if not self._fast:
            return self.act(np.asarray(obs, np.float32)[None], np.asarray(goal, np.float32)[None])[0]
        od, gd = self.obs_dim, self.goal_dim
        raw = self._raw
        if obs is not self._obs32:
            self._obs32[:] = obs  # rounded to float32 first, as the torch policy's input is
        self._goal32[:] = goal
        raw[:od] = self._obs32
        raw[od:od + gd] = self._goal32
        x = self._inputs[0]
        if self.goal_delta_input:
            np.subtract(raw[od:od + gd], raw[od - gd:od], out=raw[od + gd:od + 2 * gd])
        # (raw - mean) / std as torch computes it: a true division, not a multiply by 1/std
        n = self._norm_dim
        np.subtract(raw, self._mean, out=x[:n])
        np.divide(x[:n], self._std, out=x[:n])
        np.clip(x[:n], self._neg_clip, self._clip, out=x[:n])
        end = n
        if self._fine_scale is not None:
            np.multiply(np.subtract(raw[od:od + gd], raw[od - gd:od], out=x[end:end + gd]), self._fine_scale, out=x[end:end + gd])
            np.tanh(x[end:end + gd], out=x[end:end + gd])
            end += gd
        if self.extension_windows_m.size:
            k = self.extension_windows_m.size
            x[end:end + k] = _window_coordinates(raw[2:3 * k:3], self.extension_windows_m)
        return self._mlp_one()

    def act_state(self, rotation_rad: np.ndarray, extension_m: np.ndarray, tip_m: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        """:meth:`act_one` on joints (rad, m; (n,) each, innermost first), tip and goal (m): the Eq. 2
        observation (cos a_i, sin a_i, beta_i per tube, then the tip) is written in place, with the
        same float32 rounding as :func:`ctr_sim.env.joint_observation`."""
        obs = self._obs32
        k = 3 * self.n_tubes
        np.cos(rotation_rad, out=self._trig)
        obs[0:k:3] = self._trig
        np.sin(rotation_rad, out=self._trig)
        obs[1:k:3] = self._trig
        obs[2:k:3] = extension_m
        obs[k:] = tip_m
        return self.act_one(obs, goal_m)

    def _mlp_one(self) -> np.ndarray:
        weights, inputs = self._aug_weights, self._inputs
        last = len(weights) - 1
        for i in range(last):
            h = inputs[i + 1][:-1]
            np.dot(weights[i], inputs[i], out=h)
            np.maximum(h, 0.0, out=h)
        np.dot(weights[last], inputs[last], out=self._out)
        return np.tanh(self._out)


def load_numpy_policy(path: str | Path) -> NumpyPolicy:
    """Load a policy file (:func:`ctr_policy.deploy.policy_io.load_policy`, weights only) as a :class:`NumpyPolicy`."""
    from ctr_policy.deploy.policy_io import load_policy

    return NumpyPolicy(load_policy(path))
