"""Training's share of workspace-uniform goals (--workspace-goal-fraction): rules, the env Trainer builds, trainer_node."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ctr_policy.learning.config import TrainConfig, config_from_args, field_problems
from ctr_sim.envs.env import BatchedCtrReach


@pytest.mark.parametrize("value", [-0.01, 1.01, math.nan, math.inf])
def test_a_bad_fraction_is_named_by_the_config_and_the_command_line(value, tmp_path, capsys):
    assert list(field_problems(TrainConfig(workspace_goal_fraction=value))) == ["workspace_goal_fraction"]
    with pytest.raises(SystemExit):
        config_from_args(["--workspace-goal-fraction", str(value), "--out-dir", str(tmp_path)])
    assert "error: --workspace-goal-fraction:" in capsys.readouterr().err
    assert not any(tmp_path.iterdir())


def test_the_trainer_draws_that_share_of_its_goals_from_the_workspace_pool(tmp_path):
    from ctr_policy.learning.train import Trainer

    base = TrainConfig(tubes="paper2", num_envs=8, episode_steps=5, hidden_sizes="8,8", buffer_size=200, out_dir=str(tmp_path), seed=4)
    assert Trainer(base).env._workspace_pool is None
    env = Trainer(dataclasses.replace(base, workspace_goal_fraction=1.0)).env
    goals = env.sample_goals(64)
    assert np.isin(goals[:, 0], env._workspace_pool.pool_m[:, 0]).all()
    # an env given to the trainer (trainer_node's robot on the graph) draws its own goals
    with pytest.raises(ValueError, match="--workspace-goal-fraction"):
        Trainer(dataclasses.replace(base, workspace_goal_fraction=0.5), env=BatchedCtrReach("paper2", num_envs=8, max_episode_steps=5))


def test_trainer_node_has_no_such_parameter_and_refuses_one_given_naming_it(ros_context):
    from rclpy.parameter import Parameter

    from ctr_policy.nodes import trainer_node

    assert "workspace_goal_fraction" not in trainer_node.PARAMETERS
    with pytest.raises(ValueError, match=r"^workspace_goal_fraction: the share of workspace-uniform goals is an option of the simulated"):
        trainer_node.TrainerNode(context=ros_context, parameter_overrides=[Parameter("workspace_goal_fraction", value=0.5)])


def test_the_pool_of_nominal_tubes_is_refused_beside_a_randomised_plant(tmp_path):
    from ctr_sim.envs.randomization import DomainRandomization, RandomizedCtrReach

    for field, value in (("dr_curvature_scale", 0.1), ("dr_length_offset_mm", 2.0)):
        problems = field_problems(TrainConfig(workspace_goal_fraction=0.5, **{field: value}))
        assert list(problems) == ["workspace_goal_fraction"] and "nominal tubes" in problems["workspace_goal_fraction"]
    assert field_problems(TrainConfig(workspace_goal_fraction=0.5, dr_tip_noise_mm=0.25, dr_command_delay_steps=1)) == {}
    with pytest.raises(ValueError, match="^workspace_goal_fraction: the workspace-goal pool is of the nominal tubes"):
        RandomizedCtrReach("paper2", DomainRandomization(length_offset_m=0.002), workspace_goal_fraction=0.5)


@pytest.mark.parametrize("value", [True, "0.5", None])
def test_the_env_refuses_a_fraction_that_is_not_a_number(value):
    with pytest.raises(ValueError, match="^workspace_goal_fraction: must be a number in"):
        BatchedCtrReach("paper2", workspace_goal_fraction=value)


def test_a_resumed_run_draws_the_same_pool_and_the_same_next_goals(tmp_path):
    from ctr_policy.learning.train import Trainer

    config = TrainConfig(tubes="paper2", num_envs=4, episode_steps=20, total_steps=800, warmup_steps=160, eval_interval=800,
                         eval_goals=10, batch_size=16, hidden_sizes="8,8", buffer_size=2000, checkpoint_interval=800,
                         workspace_goal_fraction=0.5, progress=False, out_dir=str(tmp_path / "run"), seed=5)
    trainer = Trainer(config)
    trainer.run()
    resumed = Trainer(dataclasses.replace(config, resume=True))
    assert resumed.load_checkpoint()
    np.testing.assert_array_equal(resumed.env._workspace_pool.pool_m, trainer.env._workspace_pool.pool_m)
    np.testing.assert_array_equal(resumed.env.sample_goals(32), trainer.env.sample_goals(32))
