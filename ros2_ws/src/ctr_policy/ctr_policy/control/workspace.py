"""The reachable workspace of a tube set, as a dense sample of reachable tips (ROS-free).

A point counts as inside the workspace when its distance to the nearest sampled reachable tip is
at most a margin (m). The sample is the tips of joints drawn uniformly from the valid joint space
(Eqs. 4 and 5), the same distribution the goals of training and of sim_node's ``sample_goal``
come from, drawn from a fixed seed so that every process builds the same sample.

Nearest-neighbour queries use a voxel index with cells one margin wide (:class:`VoxelIndex`, the
samples sorted by voxel key, built once per margin and kept by the workspace): a point within the
margin of a sample lies in one of the 27 cells around its own, so each query looks at a few
hundred samples instead of all of them (no SciPy needed), for a whole batch of points in a few
NumPy calls. :meth:`Workspace.contains` and :meth:`Workspace.nearest_distance_m` answer the goal
checks (policy_node's ``check_goal``, trajectory checks), :meth:`Workspace.first_outside` the
check of a path's waypoints.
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


CHUNK_POINTS = 256  # points per vectorised nearest-sample query (bounds the gathered samples' memory)
_OFFSETS = np.array([(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)], dtype=np.int64)
_KEY_BITS = 21  # bits per axis of a voxel key
_KEY_OFFSET = np.int64(1 << (_KEY_BITS - 1))


def _cell_keys(cells: np.ndarray) -> np.ndarray:
    """One int64 per voxel (k, 3) (cells within +-2^20 of the origin per axis: +-5 km at a 5 mm margin)."""
    c = cells + _KEY_OFFSET
    return (c[:, 0] << (2 * _KEY_BITS)) | (c[:, 1] << _KEY_BITS) | c[:, 2]


@dataclass(frozen=True)
class VoxelIndex:
    """The samples sorted by voxel (cells ``margin_m`` wide), the cache behind every query of a
    :class:`Workspace` (its :attr:`Workspace.index`).

    ``keys`` are the sorted distinct voxel keys, ``starts``/``stops`` each voxel's span in ``tips_m``
    (the samples in voxel order). A voxel farther than 2^20 cells from the origin on an axis has no
    key; it holds no sample (the tips lie within a tube length of the base), so a point there is
    treated as having no sample near it.
    """

    margin_m: float
    keys: np.ndarray
    starts: np.ndarray
    stops: np.ndarray
    tips_m: np.ndarray

    @classmethod
    def build(cls, tips_m: np.ndarray, margin_m: float) -> "VoxelIndex":
        cells = np.floor(tips_m / margin_m).astype(np.int64)
        keys = _cell_keys(cells)
        order = np.argsort(keys, kind="stable")
        keys = keys[order]
        starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
        stops = np.r_[starts[1:], len(keys)]
        return cls(float(margin_m), keys[starts], starts, stops, tips_m[order])

    def lookup(self, cells: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """For voxels (k, 3) (integral floats or ints): their position in ``keys`` (clipped) and
        whether they hold samples."""
        cells = np.asarray(cells)
        in_range = np.all(np.abs(cells) < _KEY_OFFSET - 1, axis=1)
        wanted = _cell_keys(np.where(in_range[:, None], cells, 0).astype(np.int64))
        at = np.minimum(np.searchsorted(self.keys, wanted), len(self.keys) - 1)
        return at, (self.keys[at] == wanted) & in_range

    def nearest_m(self, points: np.ndarray) -> np.ndarray:
        """Distance (m) from each finite point (k, 3) to its nearest sample in the 27 voxels
        around its own, inf when they hold none."""
        out = np.full(len(points), np.inf)
        base = np.floor(points / self.margin_m)
        at, found = self.lookup((base[:, None, :] + _OFFSETS[None]).reshape(-1, 3))  # (k * 27,)
        if not found.any():
            return out
        owner = np.repeat(np.arange(len(points)), len(_OFFSETS))[found]
        at = at[found]
        lengths = self.stops[at] - self.starts[at]
        # Sample indices of every (point, voxel) pair, concatenated; one distance per gathered sample.
        sample = np.repeat(self.starts[at] - np.cumsum(lengths) + lengths, lengths) + np.arange(int(lengths.sum()))
        who = np.repeat(owner, lengths)  # non-decreasing: pairs are in point order
        distance = np.linalg.norm(self.tips_m[sample] - points[who], axis=1)
        group_starts = np.flatnonzero(np.r_[True, who[1:] != who[:-1]])
        out[who[group_starts]] = np.minimum.reduceat(distance, group_starts)
        return out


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

    @property
    def index(self) -> VoxelIndex:
        """The voxel index of the samples at the current margin (see :class:`VoxelIndex`).

        Built once per margin and kept (the cache of the queries): :meth:`set_margin` rebuilds
        it, and so does a query after ``margin_m`` or ``tips_m`` was assigned directly."""
        if self._index.margin_m != self.margin_m or self._index_tips is not self.tips_m:
            self._build_index()
        return self._index

    def _build_index(self) -> None:
        self._index = VoxelIndex.build(self.tips_m, self.margin_m)
        self._index_tips = self.tips_m

    def nearest_distance_m(self, points_m: np.ndarray) -> np.ndarray:
        """Distance (m) from each point (..., 3) to the nearest sampled tip; ``inf`` when no sample
        lies in the 27 voxels around the point (the exact distance is not needed beyond about one
        margin) or the point is not finite.

        Vectorised: the samples of the 27 neighbour voxels of every point are gathered with one
        index array and reduced with ``np.minimum.reduceat``, in chunks of :data:`CHUNK_POINTS`
        points (which bounds the memory of the gathered samples)."""
        points = np.asarray(points_m, dtype=float)
        flat = points.reshape(-1, 3)
        out = np.full(len(flat), np.inf)
        finite = np.all(np.isfinite(flat), axis=1)
        safe = np.where(finite[:, None], flat, 0.0)
        index = self.index
        for start in range(0, len(flat), CHUNK_POINTS):
            out[start:start + CHUNK_POINTS] = index.nearest_m(safe[start:start + CHUNK_POINTS])
        out[~finite] = np.inf
        return out.reshape(points.shape[:-1])

    def first_outside(self, points_m: np.ndarray, probe: int = 32) -> tuple[int | None, float]:
        """The index of the first point (k, 3) outside the workspace and its distance (m), or (None, 0.0).

        Same rule as :meth:`contains` (inside: a sampled reachable tip within the margin), in two
        vectorised stages: a point is inside at once when one of the first ``probe`` samples of its
        own voxel is within the margin (nearly every reachable point); only the rest get the full
        27-voxel search of :meth:`nearest_distance_m`, in order, stopping at the first chunk with a
        point outside. For a path of thousands of waypoints (policy_node's path check)."""
        points = np.asarray(points_m, dtype=float).reshape(-1, 3)
        index = self.index
        margin = index.margin_m
        finite = np.all(np.isfinite(points), axis=1)
        safe = np.where(finite[:, None], points, 0.0)
        at, found = index.lookup(np.floor(safe / margin))
        found &= finite
        sample = index.starts[at][:, None] + np.arange(probe)[None]
        valid = found[:, None] & (sample < index.stops[at][:, None])
        sample = np.where(valid, sample, 0)
        d = np.linalg.norm(index.tips_m[sample] - safe[:, None, :], axis=2)
        inside = np.any(valid & (d <= margin), axis=1)
        rest = np.flatnonzero(~inside)
        for start in range(0, len(rest), CHUNK_POINTS):
            chunk = rest[start:start + CHUNK_POINTS]
            distance = index.nearest_m(safe[chunk])
            distance[~finite[chunk]] = np.inf
            outside = np.flatnonzero(~(distance <= margin))
            if outside.size:
                return int(chunk[outside[0]]), float(distance[outside[0]])
        return None, 0.0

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
