"""Workspace-uniform goals (ctr_sim.core.goal_sampling) and the env's share of them (workspace_goal_fraction)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ctr_sim.envs.env import BatchedCtrReach
from ctr_sim.core.goal_sampling import WorkspaceGoalPool, occupancy_spread, workspace_weights
from ctr_sim.core.kinematics import sample_joints, tip_positions
from ctr_sim.core.tubes import resolve_tubes


def test_pool_draws_fill_the_reachable_volume_evenly_and_joint_goals_do_not():
    """Over the interior 10 mm voxels (>= 50 tips of an independent joint-uniform reference) the
    counts of pool draws vary about as Poisson counts do; those of joint-uniform goals do not."""
    tubes = resolve_tubes("paper2")
    pool = WorkspaceGoalPool(tubes, np.random.default_rng(1), pool_size=100_000)
    workspace = pool.draw(np.random.default_rng(5), 10_000)
    alpha, beta = sample_joints(tubes, np.random.default_rng(2), 100_000)
    reference = tip_positions(tubes, alpha, beta)
    spread = {"workspace": occupancy_spread(workspace, reference)[0]}
    spread["joint"], poisson = occupancy_spread(reference[:10_000], reference)
    assert spread["workspace"] < 2.0 * poisson < spread["joint"] / 3.0, spread


def test_every_drawn_goal_is_a_pool_tip_of_nonzero_weight():
    pool = WorkspaceGoalPool("paper3", np.random.default_rng(2), pool_size=20_000)
    weight = workspace_weights(pool.pool_m)
    goals = pool.draw(np.random.default_rng(3), 500)
    usable = {tuple(p) for p in pool.pool_m[weight > 0]}
    assert goals.shape == (500, 3) and all(tuple(g) in usable for g in goals)


def test_the_default_env_goal_stream_is_the_papers():
    """With the fraction 0 the env draws exactly the joint-uniform goals of before (every earlier run reproduces)."""
    env = BatchedCtrReach("paper2", num_envs=4, seed=11)
    rng = np.random.default_rng(11)
    alpha, beta = sample_joints(env.tubes, rng, 4)
    np.testing.assert_array_equal(env.sample_goals(4), tip_positions(env.tubes, alpha, beta))


@settings(max_examples=6, deadline=None)
@given(fraction=st.sampled_from([0.25, 0.5, 1.0]), seed=st.integers(0, 2**31 - 1))
def test_the_share_of_workspace_goals_follows_the_fraction_and_the_seed(fraction, seed):
    env = BatchedCtrReach("paper2", num_envs=8, seed=seed, workspace_goal_fraction=fraction)
    twin = BatchedCtrReach("paper2", num_envs=8, seed=seed, workspace_goal_fraction=fraction)
    goals = env.sample_goals(400)
    np.testing.assert_array_equal(goals, twin.sample_goals(400))  # a seed gives the same pool and the same draws
    from_pool = np.isin(goals.view([("", goals.dtype)] * 3).ravel(), env._workspace_pool.pool_m.view([("", goals.dtype)] * 3).ravel())
    share = from_pool.mean()
    assert abs(share - fraction) < 4.0 * math.sqrt(fraction * (1 - fraction) / 400) + 1e-9, share


@pytest.mark.parametrize("value", [-0.1, 1.5, math.nan, math.inf])
def test_a_bad_fraction_is_refused_naming_the_field(value):
    with pytest.raises(ValueError, match="workspace_goal_fraction"):
        BatchedCtrReach("paper2", workspace_goal_fraction=value)


def test_workspace_weights_refuse_a_bad_voxel():
    with pytest.raises(ValueError, match="voxel_m"):
        workspace_weights(np.zeros((4, 3)), voxel_m=0.0)
