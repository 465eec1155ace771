"""The reachable workspace of a tube set, as a dense sample of reachable tips (ROS-free).

A point counts as inside the workspace when its distance to the nearest sampled reachable tip is
at most a margin (m). The sample is the tips of joints drawn uniformly from the valid joint space
(Eqs. 4 and 5), the same distribution the goals of training and of sim_node's ``sample_goal``
come from, drawn from a fixed seed so that every process builds the same sample.

Nearest-neighbour queries use a voxel hash with cells one margin wide: a point within the margin
of a sample lies in one of the 27 cells around its own, so each query looks at a few hundred
samples instead of all of them (no SciPy needed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ctr_sim.core.kinematics import sample_joints, tip_positions
from ctr_sim.core.tubes import TubeSet, resolve_tubes

DEFAULT_SAMPLES = 200_000
DEFAULT_SEED = 7_000_001
DEFAULT_MARGIN_M = 0.005


@dataclass(frozen=True)
class PlaneAnnulus:
    """The reachable radii (m) about the insertion axis within a slab around the plane ``z_m``."""

    z_m: float
    r_min_m: float
    r_max_m: float
    samples: int


class Workspace:
    """Reachable tips of ``tubes`` with nearest-distance queries within ``margin_m``.

    Args:
        tubes: the tube set (preset name, YAML path or TubeSet).
        samples: number of sampled reachable tips; more samples, a tighter boundary.
        margin_m: the largest distance (m) to the nearest sample that still counts as inside;
            also the voxel size. Should exceed the typical sample spacing (about 2 to 4 mm at
            200 000 samples for the Table 1 sets, denser near the base): at 5 mm about 1 in 3000
            reachable goals is refused, at 3 mm about 1 in 250.
        seed: seed of the joint sample.
    """

    def __init__(self, tubes, samples: int = DEFAULT_SAMPLES, margin_m: float = DEFAULT_MARGIN_M, seed: int = DEFAULT_SEED):
        if not (math.isfinite(margin_m) and margin_m > 0.0):
            raise ValueError(f"margin_m: must be a finite distance > 0 m, got {margin_m!r}")
        if samples < 1:
            raise ValueError(f"samples: must be >= 1, got {samples!r}")
        self.tubes: TubeSet = resolve_tubes(tubes)
        self.margin_m = float(margin_m)
        alpha, beta = sample_joints(self.tubes, np.random.default_rng(seed), samples)
        self.tips_m = tip_positions(self.tubes, alpha, beta)
        self._build_index()

    def set_margin(self, margin_m: float) -> None:
        """Change the margin (m); rebuilds the voxel index (a fraction of a second)."""
        if not (math.isfinite(margin_m) and margin_m > 0.0):
            raise ValueError(f"margin_m: must be a finite distance > 0 m, got {margin_m!r}")
        self.margin_m = float(margin_m)
        self._build_index()

    def _build_index(self) -> None:
        cells = np.floor(self.tips_m / self.margin_m).astype(np.int64)
        order = np.lexsort(cells.T[::-1])
        cells = cells[order]
        self._sorted_tips = self.tips_m[order]
        boundaries = np.flatnonzero(np.any(np.diff(cells, axis=0) != 0, axis=1)) + 1
        starts = np.concatenate([[0], boundaries])
        stops = np.concatenate([boundaries, [len(cells)]])
        self._cells = {tuple(cells[s]): (int(s), int(e)) for s, e in zip(starts, stops)}

    def nearest_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Distance (m) from each point (..., 3) to the nearest sampled tip; ``inf`` when none lies
        within about one margin (the exact distance is not needed beyond that)."""
        points = np.asarray(points_m, dtype=float)
        flat = points.reshape(-1, 3)
        out = np.full(len(flat), np.inf)
        finite = np.all(np.isfinite(flat), axis=1)
        for i in np.flatnonzero(finite):
            base = np.floor(flat[i] / self.margin_m).astype(np.int64)
            best = np.inf
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for dz in (-1, 0, 1):
                        span = self._cells.get((base[0] + dx, base[1] + dy, base[2] + dz))
                        if span is None:
                            continue
                        d = np.min(np.linalg.norm(self._sorted_tips[span[0]:span[1]] - flat[i], axis=1))
                        best = min(best, float(d))
            out[i] = best
        return out.reshape(points.shape[:-1])

    def contains(self, points_m: np.ndarray, margin_m: float | None = None) -> np.ndarray:
        """True where a point (..., 3) lies within ``margin_m`` (default: the workspace's margin,
        at most that) of a reachable tip."""
        margin = self.margin_m if margin_m is None else min(float(margin_m), self.margin_m)
        return self.nearest_distance_m(points_m) <= margin

    def plane_annulus(self, z_m: float, half_thickness_m: float = 0.001, quantile: float = 0.01) -> PlaneAnnulus:
        """Reachable radii about the insertion axis near the plane ``z_m``, trimmed by ``quantile``
        at both ends (the Table 1 sets are rotationally symmetric about that axis)."""
        near = self.tips_m[np.abs(self.tips_m[:, 2] - z_m) <= half_thickness_m]
        if len(near) < 20:
            raise ValueError(f"z_m: {z_m * 1e3:.1f} mm is (almost) outside the workspace of this tube set")
        radius = np.hypot(near[:, 0], near[:, 1])
        lo, hi = np.quantile(radius, [quantile, 1.0 - quantile])
        return PlaneAnnulus(float(z_m), float(lo), float(hi), int(len(near)))


@lru_cache(maxsize=8)
def _cached(tubes_key: str, samples: int, margin_m: float, seed: int) -> Workspace:
    return Workspace(tubes_key, samples, margin_m, seed)


def workspace_for(tubes, samples: int = DEFAULT_SAMPLES, margin_m: float = DEFAULT_MARGIN_M, seed: int = DEFAULT_SEED) -> Workspace:
    """A cached :class:`Workspace` for a preset name or YAML path (built once per process)."""
    if isinstance(tubes, TubeSet):
        return Workspace(tubes, samples, margin_m, seed)
    return _cached(str(tubes), int(samples), float(margin_m), int(seed))
