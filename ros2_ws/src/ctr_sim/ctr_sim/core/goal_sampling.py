"""Goals spread evenly over the reachable volume (workspace-uniform), for evaluation and training.

The paper's goals (and this package's default) are tips of joints drawn uniformly from the valid
joint space (Eqs. 4 and 5, :func:`ctr_sim.core.kinematics.sample_joints`). They crowd near the
insertion axis and the base, where many joint values map to nearby tips.

Workspace-uniform goals (inverse-density resampling on a voxel histogram): draw a pool of
``pool_size`` joint-uniform tips, bin them into cubic voxels of ``voxel_m``, give every pool tip
the weight 1 / (tips in its voxel) and draw the goals from the pool with these weights. Every
occupied voxel then carries the same total weight, so the goals are uniform over the occupied
voxels, that is over the reachable volume at the voxel's resolution; within a voxel they follow
the joint-uniform distribution. Voxels holding fewer than ``min_count`` pool tips (the ragged
boundary, where the count is mostly sampling noise) are left out. Every goal is the tip of valid
joints, so every goal is reachable.

* :func:`workspace_uniform_goals`: one set of distinct goals (weighted draw without replacement),
  what ``python -m ctr_policy.evaluate --goal-sampler workspace`` evaluates on.
* :class:`WorkspaceGoalPool`: the pool and its weights built once, then any number of draws with
  replacement from a caller's generator: what training uses for its share of workspace goals
  (``--workspace-goal-fraction``, :class:`ctr_sim.envs.env.BatchedCtrReach`).
"""

from __future__ import annotations

import numpy as np

from ctr_sim.core.kinematics import sample_joints, tip_positions
from ctr_sim.core.tubes import TubeSet, resolve_tubes

__all__ = ["DEFAULT_MIN_COUNT", "DEFAULT_POOL_SIZE", "DEFAULT_VOXEL_M", "WorkspaceGoalPool", "occupancy_spread", "voxel_ids",
           "workspace_uniform_goals", "workspace_weights"]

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


def occupancy_spread(goals_m: np.ndarray, reference_m: np.ndarray, voxel_m: float = 0.01, min_reference: int = 50) -> tuple[float, float]:
    """How evenly ``goals_m`` fill the reachable volume: ``(spread, poisson)``.

    ``spread`` is the coefficient of variation of the goal counts over the interior voxels of edge
    ``voxel_m``, those holding at least ``min_reference`` tips of ``reference_m`` (a large
    joint-uniform sample, so the ragged boundary is left out); ``poisson`` is the coefficient of
    variation that perfectly uniform goals would show from counting noise alone, 1 / sqrt(mean count).
    """
    goals_m, reference_m = np.asarray(goals_m, dtype=float), np.asarray(reference_m, dtype=float)
    ids = voxel_ids(np.concatenate([reference_m, goals_m]), voxel_m)
    inside = np.bincount(ids[:len(reference_m)]) >= min_reference
    counts = np.bincount(ids[len(reference_m):], minlength=len(inside))[inside]
    return float(counts.std() / counts.mean()), float(1.0 / np.sqrt(len(goals_m) / inside.sum()))


def workspace_weights(pool_m: np.ndarray, voxel_m: float = DEFAULT_VOXEL_M, min_count: int = DEFAULT_MIN_COUNT) -> np.ndarray:
    """The weight of every pool tip (N,): 1 / (tips in its voxel), 0 in voxels of fewer than ``min_count`` tips."""
    if not (np.isfinite(voxel_m) and voxel_m > 0.0):
        raise ValueError(f"voxel_m: must be a finite edge length > 0 m, got {voxel_m!r}")
    ids = voxel_ids(pool_m, voxel_m)
    counts = np.bincount(ids)
    return np.where(counts[ids] >= min_count, 1.0 / counts[ids], 0.0)


def _joint_uniform_pool(tubes: TubeSet, rng: np.random.Generator, pool_size: int, tips_fn=None) -> np.ndarray:
    alpha, beta = sample_joints(tubes, rng, pool_size)
    return tip_positions(tubes, alpha, beta) if tips_fn is None else tips_fn(alpha, beta)


# Pool of the workspace sampler on a plant whose tips cost a solve each (the Cosserat model,
# ~0.3 ms a tip): a tenth of the default, so a 1000-goal draw takes seconds rather than minutes.
SOLVED_PLANT_POOL_SIZE = 40_000


def workspace_uniform_goals(tubes: TubeSet | str, count: int, rng: np.random.Generator, pool_size: int | None = None,
                            voxel_m: float = DEFAULT_VOXEL_M, min_count: int = DEFAULT_MIN_COUNT, tips_fn=None) -> np.ndarray:
    """``count`` distinct goals (m, (count, 3)) uniform over the reachable volume (see the module docstring).

    ``tips_fn(alpha, beta)`` gives the plant's tips (default: the dominant-stiffness model of
    ``tubes``); with one, the pool defaults to :data:`SOLVED_PLANT_POOL_SIZE`."""
    tubes = resolve_tubes(tubes)
    if count < 1:
        raise ValueError(f"count: must be >= 1, got {count!r}")
    if not (np.isfinite(voxel_m) and voxel_m > 0.0):
        raise ValueError(f"voxel_m: must be a finite edge length > 0 m, got {voxel_m!r}")
    if pool_size is None:
        pool_size = DEFAULT_POOL_SIZE if tips_fn is None else SOLVED_PLANT_POOL_SIZE
    pool_size = max(int(pool_size), 4 * count)
    pool = _joint_uniform_pool(tubes, rng, pool_size, tips_fn)
    weight = workspace_weights(pool, voxel_m, min_count)
    if np.count_nonzero(weight) < count:
        raise ValueError(f"count: {count} goals asked for but only {np.count_nonzero(weight)} pool tips are usable; raise pool_size")
    # weighted draw without replacement (Efraimidis and Spirakis): the ``count`` largest u^(1/w)
    with np.errstate(divide="ignore"):
        keys = np.where(weight > 0.0, np.log(rng.random(pool_size)) / np.maximum(weight, 1e-300), -np.inf)
    chosen = np.argpartition(-keys, count - 1)[:count]
    return pool[np.sort(chosen)]


class WorkspaceGoalPool:
    """A pool of reachable tips with workspace-uniform weights, drawn from with replacement.

    Built once from ``pool_rng`` (its ``pool_size`` joint-uniform tips, about 0.3 / 0.8 / 1.5 s for
    2 / 3 / 4 tubes at the default size); :meth:`draw` then costs one ``searchsorted`` per goal on
    the caller's generator, so a training env's goal stream stays in the generator it checkpoints.
    """

    def __init__(self, tubes: TubeSet | str, pool_rng: np.random.Generator, pool_size: int | None = None,
                 voxel_m: float = DEFAULT_VOXEL_M, min_count: int = DEFAULT_MIN_COUNT, tips_fn=None) -> None:
        self.tubes = resolve_tubes(tubes)
        if pool_size is None:  # a plant whose tips cost a solve each gets the smaller pool
            pool_size = DEFAULT_POOL_SIZE if tips_fn is None else SOLVED_PLANT_POOL_SIZE
        if int(pool_size) < 1:
            raise ValueError(f"pool_size: must be >= 1, got {pool_size!r}")
        self.pool_m = _joint_uniform_pool(self.tubes, pool_rng, int(pool_size), tips_fn)
        weight = workspace_weights(self.pool_m, voxel_m, min_count)
        if not np.any(weight > 0.0):
            raise ValueError(f"pool_size: no voxel of {voxel_m} m holds {min_count} of the {pool_size} pool tips; raise pool_size")
        self._cumulative = np.cumsum(weight)

    def draw(self, rng: np.random.Generator, count: int) -> np.ndarray:
        """``count`` goals (m, (count, 3)), independent draws of the workspace-uniform distribution."""
        u = rng.random(int(count)) * self._cumulative[-1]
        index = np.minimum(np.searchsorted(self._cumulative, u, side="right"), self._cumulative.size - 1)
        return self.pool_m[index].copy()
