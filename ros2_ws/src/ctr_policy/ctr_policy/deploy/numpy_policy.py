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
  trailing 1), and the normalisers and the fine delta are one matrix-vector product over
  ``[obs, goal, 1]`` followed by their clip and tanh, so one call is about fourteen NumPy
  operations and allocates only the returned action. Where numba is installed (the default
  install), the same computation runs as one compiled call (:mod:`ctr_policy.deploy.mlp_kernel`;
  ``compiled=False`` keeps the NumPy calls; :attr:`NumpyPolicy.inference_path` says which runs).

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

from ctr_policy.deploy import mlp_kernel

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

    def __init__(self, policy, dtype=np.float64, compiled: bool | None = None):
        self.dtype = np.dtype(dtype)
        if self.dtype not in (np.float32, np.float64):
            raise ValueError(f"dtype: must be float32 or float64, got {self.dtype}")
        if compiled and not mlp_kernel.AVAILABLE:
            raise ValueError("compiled: numba is not installed (pip install -r requirements/python.txt)")
        if compiled and self.dtype != np.float64:
            raise ValueError(f"compiled: the compiled kernel computes in float64, not {self.dtype}")
        self._compiled_requested = compiled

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
    def from_policy(cls, policy, dtype=np.float64, compiled: bool | None = None) -> "NumpyPolicy":
        return cls(policy, dtype, compiled)

    @property
    def inference_path(self) -> str:
        """What :meth:`act_one` runs: ``"compiled"`` (:mod:`ctr_policy.deploy.mlp_kernel`), ``"numpy"``
        (the preallocated NumPy path) or ``"batched"`` (networks with LayerNorm or window inputs)."""
        if self._kernel is not None:
            return "compiled"
        return "numpy" if self._fast else "batched"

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
        """The one-sample path's constant matrices and buffers.

        The features before their clip / tanh are affine in ``v = [obs, goal, 1]``: the three
        normalisers ``(x - m) / s`` over ``[obs, goal, goal - tip]`` and the fine delta
        ``(goal - tip) / fine_delta_scale_m``. They are one matrix ``F`` (features x (obs + goal + 1)),
        so the whole input is one ``F @ v`` followed by the clip and the tanh. Every Linear layer's
        bias is folded into its weight matrix ``[W | b]``, and each layer's input buffer carries a
        trailing 1.
        """
        self._fast = not self._layer_norm and not self.extension_windows_m.size
        od, gd = self.obs_dim, self.goal_dim
        # One float32 buffer for the rounded inputs (obs then goal), one float64 copy with the 1.
        self._inputs32 = np.empty(od + gd, dtype=np.float32)
        self._obs32 = self._inputs32[:od]
        self._goal32 = self._inputs32[od:]
        self._trig = np.empty(self.n_tubes, dtype=float)
        self._kernel = None
        if not self._fast:
            if self._compiled_requested:
                raise ValueError(f"compiled: policy {self.source} has LayerNorm or extension-window inputs, "
                                 "which only the batched path computes")
            return
        n = self._norm_dim
        fine = gd if self.fine_delta_scale_m > 0 else 0
        feature = np.zeros((n + fine, od + gd + 1))
        inv_std = 1.0 / self._std.astype(np.float64)
        tip, goal, one = slice(od - gd, od), slice(od, od + gd), od + gd
        rows = np.arange(od + gd)
        feature[rows, rows] = inv_std[:od + gd]  # obs and goal normalisers
        if self.goal_delta_input:
            delta_rows = np.arange(od + gd, od + 2 * gd)
            feature[delta_rows, np.arange(goal.start, goal.stop)] = inv_std[od + gd:]
            feature[delta_rows, np.arange(tip.start, tip.stop)] = -inv_std[od + gd:]
        feature[:n, one] = -self._mean.astype(np.float64) * inv_std
        if fine:
            fine_rows = np.arange(n, n + gd)
            feature[fine_rows, np.arange(goal.start, goal.stop)] = 1.0 / self.fine_delta_scale_m
            feature[fine_rows, np.arange(tip.start, tip.stop)] = -1.0 / self.fine_delta_scale_m
        self._feature_matrix = feature.astype(self.dtype)
        self._v = np.ones(od + gd + 1, dtype=self.dtype)
        linears = [params for kind, params in self._layers if kind == "linear"]
        self._aug_weights = [np.ascontiguousarray(np.concatenate([w, b[:, None]], axis=1)) for w, b in linears]
        # Buffers: the input of each Linear, with a trailing 1 for the bias column.
        self._inputs = [np.ones(w.shape[1], dtype=self.dtype) for w in self._aug_weights]
        self._out = np.empty(self._aug_weights[-1].shape[0], dtype=self.dtype)
        x = self._inputs[0]
        self._normed, self._fine = x[:n], x[n:n + fine]
        self._clip_hi, self._clip_lo = self._clip.copy(), -self._clip
        use_kernel = self._compiled_requested
        if use_kernel is None:  # by default wherever it applies: numba installed, float64, the torch actor's float32 weights
            use_kernel = (mlp_kernel.AVAILABLE and self.dtype == np.float64
                          and not mlp_kernel.non_float32_weights(linears))
        if use_kernel:
            self._kernel = mlp_kernel.MlpKernel(feature, n, self._clip_lo, self._clip_hi, linears)

    def act_one(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The action (2n,) for one observation (3n+3,) and goal (3,), in metres; see the module docstring.

        About fourteen NumPy calls: the inputs rounded to float32 (as the torch policy receives
        them), one matrix-vector product for all features, their clip and tanh, then the MLP.
        Falls back to :meth:`act` for networks with LayerNorm or extension-window inputs.
        """
        if not self._fast:
            return self.act(np.asarray(obs, np.float32)[None], np.asarray(goal, np.float32)[None])[0]
        if obs is not self._obs32:
            self._obs32[:] = obs
        self._goal32[:] = goal
        if self._kernel is not None:
            return self._kernel.act(self._inputs32)
        v = self._v
        v[:-1] = self._inputs32
        x = self._inputs[0]
        np.dot(self._feature_matrix, v, out=x[:-1])
        np.minimum(self._normed, self._clip_hi, out=self._normed)
        np.maximum(self._normed, self._clip_lo, out=self._normed)
        if self._fine.size:
            np.tanh(self._fine, out=self._fine)
        return self._mlp_one()

    def act_state(self, rotation_rad: np.ndarray, extension_m: np.ndarray, tip_m: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        """:meth:`act_one` on joints (rad, m; (n,) each, innermost first), tip and goal (m): the Eq. 2
        observation (cos a_i, sin a_i, beta_i per tube, then the tip) is written in place, with the
        same float32 rounding as :func:`ctr_sim.envs.env.joint_observation`."""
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
