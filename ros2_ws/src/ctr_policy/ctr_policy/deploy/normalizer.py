"""Running mean / standard deviation normalisation of observations and goals (as in baselines HER)."""

from __future__ import annotations

import numpy as np
import torch


class RunningNormalizer:
    """Normalises ``x`` to ``clip((x - mean) / max(std, eps), -clip_range, clip_range)``.

    Statistics accumulate in float64 sums (exact, order independent); the torch tensors used
    in the update loop are refreshed by :meth:`update` only, so applying the normaliser never
    synchronises with NumPy.
    """

    def __init__(self, size: int, eps: float = 1e-4, clip_range: float = 5.0):
        self.size = size
        self.eps = eps
        self.clip_range = clip_range
        self.total = np.zeros(size)
        self.total_sq = np.zeros(size)
        self.count = 0
        self.mean = torch.zeros(size)
        self.std = torch.ones(size)

    def update(self, x: np.ndarray) -> None:
        """Add samples of shape (..., size) to the statistics."""
        x = np.asarray(x, dtype=np.float64).reshape(-1, self.size)
        self.total += x.sum(axis=0)
        self.total_sq += np.square(x).sum(axis=0)
        self.count += x.shape[0]
        mean = self.total / self.count
        var = np.maximum(self.total_sq / self.count - np.square(mean), self.eps**2)
        self.mean = torch.as_tensor(mean, dtype=torch.float32)
        self.std = torch.as_tensor(np.sqrt(var), dtype=torch.float32)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        return torch.clamp((x - self.mean) / self.std, -self.clip_range, self.clip_range)

    def state_dict(self) -> dict:
        """Tensors only (safe for ``torch.load(weights_only=True)``)."""
        return {
            "total": torch.as_tensor(self.total),
            "total_sq": torch.as_tensor(self.total_sq),
            "count": torch.tensor(self.count, dtype=torch.int64),
            "mean": self.mean.clone(),
            "std": self.std.clone(),
            "eps": torch.tensor(self.eps),
            "clip_range": torch.tensor(self.clip_range),
        }

    def load_state_dict(self, state: dict) -> None:
        self.total = state["total"].double().numpy().copy()
        self.total_sq = state["total_sq"].double().numpy().copy()
        self.count = int(state["count"])
        self.mean = state["mean"].float().clone()
        self.std = state["std"].float().clone()
        self.eps = float(state["eps"])
        self.clip_range = float(state["clip_range"])
