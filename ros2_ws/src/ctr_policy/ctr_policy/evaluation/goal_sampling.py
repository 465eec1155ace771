"""Goal samplers for evaluation: joint-uniform (the training distribution) and workspace-uniform.

* ``joint``: the tip of joints drawn uniformly from the valid joint space (Eqs. 4 and 5), what the
  environment, training and sim_node's ``sample_goal`` use by default. Its goals crowd near the
  insertion axis and the base, where many joint values map to nearby tips.
* ``workspace``: goals spread evenly over the reachable volume, by inverse-density resampling on
  a voxel histogram (:mod:`ctr_sim.core.goal_sampling`, the one home of the method, which training's
  ``--workspace-goal-fraction`` uses too). ``tests`` check that the voxel occupancy of workspace
  goals is flat.
"""

from __future__ import annotations

import numpy as np

from ctr_sim.core.goal_sampling import DEFAULT_MIN_COUNT, DEFAULT_POOL_SIZE, DEFAULT_VOXEL_M, voxel_ids, workspace_uniform_goals
from ctr_sim.core.kinematics import sample_joints, tip_positions
from ctr_sim.core.tubes import resolve_tubes

__all__ = ["DEFAULT_MIN_COUNT", "DEFAULT_POOL_SIZE", "DEFAULT_VOXEL_M", "GOAL_SAMPLERS", "sample_goals", "voxel_ids",
           "workspace_uniform_goals"]

GOAL_SAMPLERS = ("joint", "workspace")


def sample_goals(sampler: str, tubes, count: int, rng: np.random.Generator, tips_fn=None) -> np.ndarray:
    """Goals (m) from the named sampler (``joint`` or ``workspace``); ``tips_fn(alpha, beta)`` gives
    the plant's tips (default: the dominant-stiffness model of ``tubes``)."""
    if sampler == "joint":
        tubes = resolve_tubes(tubes)
        alpha, beta = sample_joints(tubes, rng, count)
        return tip_positions(tubes, alpha, beta) if tips_fn is None else tips_fn(alpha, beta)
    if sampler == "workspace":
        return workspace_uniform_goals(tubes, count, rng, tips_fn=tips_fn)
    raise ValueError(f"goal_sampler: must be one of {list(GOAL_SAMPLERS)}, got {sampler!r}")
