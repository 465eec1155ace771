"""Goal samplers for evaluation: joint-uniform (the training distribution) and workspace-uniform.

* ``joint``: the tip of joints drawn uniformly from the valid joint space (Eqs. 4 and 5), what the
  environment, training and sim_node's ``sample_goal`` use. Its goals crowd near the insertion
  axis and the base, where many joint values map to nearby tips.
* ``workspace``: goals spread evenly over the reachable volume. Method (inverse-density
  resampling on a voxel histogram): draw a pool of ``pool_size`` joint-uniform tips, bin them into
  cubic voxels of ``voxel_m``, give every pool tip the weight 1 / (tips in its voxel) and draw the
  goals from the pool with these weights (without replacement). Every occupied voxel then carries
  the same total weight, so the goals are uniform over the occupied voxels, that is over the
  reachable volume at the voxel's resolution; within a voxel they follow the joint-uniform
  distribution. Voxels holding fewer than ``min_count`` pool tips (the ragged boundary, where the
  count is mostly sampling noise) are left out. Every goal is the tip of valid joints, so every
  goal is reachable. ``tests`` check that the voxel occupancy of workspace goals is flat.
"""

from __future__ import annotations

import numpy as np

from ctr_sim.kinematics import sample_joints, tip_positions
from ctr_sim.tubes import TubeSet, resolve_tubes

GOAL_SAMPLERS = ("joint", "workspace")
DEFAULT_POOL_SIZE = 400_000
DEFAULT_VOXEL_M = 0.005
DEFAULT_MIN_COUNT = 4


def voxel_ids(points_m: np.ndarray, voxel_m: float) -> np.ndarray:
    """An integer id per point (N,) for its cubic voxel of edge ``voxel_m`` (m)."""
    cells = np.floor(np.asarray(points_m, dtype=float) / voxel_m).astype(np.int64)
    cells -= cells.min(axis=0)
    flat = np.ravel_multi_index(cells.T, tuple(cells.max(axis=0) + 1))
    _, ids = np.unique(flat, return_inverse=True)
    return ids.reshape(-1)


def workspace_uniform_goals(tubes: TubeSet | str, count: int, rng: np.random.Generator, pool_size: int = DEFAULT_POOL_SIZE,
                            voxel_m: float = DEFAULT_VOXEL_M, min_count: int = DEFAULT_MIN_COUNT) -> np.ndarray:
    """``count`` goals (m, (count, 3)) uniform over the reachable volume (see the module docstring)."""
    tubes = resolve_tubes(tubes)
    if count < 1:
        raise ValueError(f"count: must be >= 1, got {count!r}")
    if not (np.isfinite(voxel_m) and voxel_m > 0.0):
        raise ValueError(f"voxel_m: must be a finite edge length > 0 m, got {voxel_m!r}")
    pool_size = max(int(pool_size), 4 * count)
    alpha, beta = sample_joints(tubes, rng, pool_size)
    pool = tip_positions(tubes, alpha, beta)
    ids = voxel_ids(pool, voxel_m)
    counts = np.bincount(ids)
    weight = np.where(counts[ids] >= min_count, 1.0 / counts[ids], 0.0)
    if np.count_nonzero(weight) < count:
        raise ValueError(f"count: {count} goals asked for but only {np.count_nonzero(weight)} pool tips are usable; raise pool_size")
    # weighted draw without replacement (Efraimidis and Spirakis): the ``count`` largest u^(1/w)
    with np.errstate(divide="ignore"):
        keys = np.where(weight > 0.0, np.log(rng.random(pool_size)) / np.maximum(weight, 1e-300), -np.inf)
    chosen = np.argpartition(-keys, count - 1)[:count]
    return pool[np.sort(chosen)]


def sample_goals(sampler: str, tubes, count: int, rng: np.random.Generator) -> np.ndarray:
    """Goals (m) from the named sampler (``joint`` or ``workspace``)."""
    if sampler == "joint":
        tubes = resolve_tubes(tubes)
        alpha, beta = sample_joints(tubes, rng, count)
        return tip_positions(tubes, alpha, beta)
    if sampler == "workspace":
        return workspace_uniform_goals(tubes, count, rng)
    raise ValueError(f"goal_sampler: must be one of {list(GOAL_SAMPLERS)}, got {sampler!r}")
