"""Issue #32: a plain ``python -m ctr_policy.train --tubes X`` uses the best measured recipe for X's tube count,
the paper's Table 2 is one shipped ``--config`` away, and the best controller is every tool's default."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from ctr_policy.control.controllers import DEFAULT_CONTROLLER
from ctr_policy.learning.config import TrainConfig, config_from_args, parse_train_args
from ctr_policy.learning.recipes import RECIPES, recipe_for_tubes, shipped_config

SHIPPED = {"total_steps": 100_000, "hidden_sizes": "256,256,256", "workspace_goal_fraction": 0.5, "target_policy_noise": 0.2,
           "policy_delay": 2, "policy_average_tau": 0.0002, "action_l2": 0.1}


@pytest.mark.parametrize("tubes, recipe, width, goals", [("paper2", "td3-3x256-ws05-d30-b128", "256,256,256", 0.5),
                                                         ("paper3", "td3-3x256-ws05-d30-b128", "256,256,256", 0.5),
                                                         ("paper4", "td3-3x128-ws05", "128,128,128", 0.5)])
def test_plain_train_uses_the_measured_recipe_of_the_tube_count_and_says_so(tubes, recipe, width, goals):
    config, note = parse_train_args(["--tubes", tubes])
    assert note.startswith(f"recipe {recipe} (auto")
    assert (config.total_steps, config.hidden_sizes, config.workspace_goal_fraction) == (100_000, width, goals)
    assert (config.target_policy_noise, config.policy_delay, config.policy_average_tau, config.action_l2) == (0.2, 2, 0.0002, 0.1)


def test_the_shipped_2_and_3_tube_recipe_is_the_issues_option_set():
    config = config_from_args(["--tubes", "paper2", "--recipe", "td3-3x256-ws05"])
    assert {k: getattr(config, k) for k in SHIPPED} == SHIPPED
    assert config.tolerance_decay_steps_for_run() == 60_000  # the shipped policies' curriculum: 0.6 x 100k


def test_the_2_and_3_tube_default_is_the_shipped_set_with_the_curriculum_over_30_percent_of_the_budget_and_half_batches():
    config = config_from_args(["--tubes", "paper3"])
    assert {k: getattr(config, k) for k in SHIPPED} == SHIPPED
    assert (config.batch_size, config_from_args(["--tubes", "paper3", "--recipe", "td3-3x256-ws05-d30"]).batch_size) == (128, 256)
    assert config.tolerance_decay_steps_for_run() == 30_000  # as measured (--ours tolerance_decay_steps=30000 at 100k)
    assert config_from_args(["--tubes", "paper3", "--total-steps", "20000"]).tolerance_decay_steps_for_run() == 6_000  # follows the budget


def test_flags_and_config_files_override_the_recipe(tmp_path):
    config = config_from_args(["--tubes", "paper3", "--hidden-sizes", "64,64", "--total-steps", "5000"])
    assert (config.hidden_sizes, config.total_steps, config.workspace_goal_fraction) == ("64,64", 5000, 0.5)
    path = tmp_path / "c.yaml"
    path.write_text("policy_delay: 3\n")
    assert config_from_args(["--tubes", "paper4", "--config", str(path)]).policy_delay == 3
    path.write_text("recipe: base\n")  # a config file may pick the recipe
    assert config_from_args(["--tubes", "paper4", "--config", str(path)]) == TrainConfig(tubes="paper4")


def test_the_earlier_4_tube_recipe_stays_one_flag_away():
    config = config_from_args(["--tubes", "paper4", "--recipe", "td3-3x128"])
    assert (config.hidden_sizes, config.workspace_goal_fraction, config.total_steps) == ("128,128,128", 0.0, 100_000)


def test_recipe_base_is_the_pre_32_default():
    assert config_from_args(["--recipe", "base"]) == TrainConfig()
    assert RECIPES["base"] == {}
    with pytest.raises(SystemExit):
        config_from_args(["--recipe", "fastest"])


def test_unmeasured_tube_counts_take_the_nearest_measured_recipe():
    assert recipe_for_tubes(1)[0] == recipe_for_tubes(2)[0] == "td3-3x256-ws05-d30-b128"
    assert recipe_for_tubes(6) == ("td3-3x128-ws05", "6 tubes not measured; the recipe of 4 tubes")


def test_a_tube_file_picks_the_recipe_of_its_tube_count(tmp_path):
    path = tmp_path / "four.yaml"
    path.write_text(yaml.safe_dump({"tubes": [{"length_m": 0.2 - 0.03 * i, "curvature_per_m": 5.0 + i} for i in range(4)]}))
    config, note = parse_train_args(["--tubes", str(path)])
    assert "td3-3x128-ws05" in note and (config.hidden_sizes, config.workspace_goal_fraction) == ("128,128,128", 0.5)


def test_the_papers_table_2_is_a_shipped_config_by_name():
    config = config_from_args(["--config", "paper_table2", "--tubes", "paper3"])
    table2 = {"future_k": 4, "buffer_size": 10_000, "batch_size": 256, "gamma": 0.95, "tau": 0.001, "random_eps": 0.294,
              "learning_rate": 0.001, "hidden_sizes": "128,128,128"}
    assert {k: getattr(config, k) for k in table2} == table2
    assert (config.tolerance_schedule, config.twin_critics, config.goal_delta_input, config.total_steps) == ("constant", False, False, 2_000_000)
    assert shipped_config("paper_table2").is_file()
    with pytest.raises(SystemExit):
        config_from_args(["--config", "paper_table9"])


def test_grid_and_search_commands_stay_relative_to_trainconfig_defaults():
    from ctr_policy.learning import search

    command = search.train_command({"tubes": "paper2", "seed": 3})
    assert "--recipe base" in command
    assert config_from_args(command.split()[3:]) == TrainConfig(seed=3)


def test_policy_fine_is_the_default_controller_of_the_node_the_launch_file_and_the_parameter_file():
    from ctr_policy.nodes.policy_node import PARAMETERS

    assert DEFAULT_CONTROLLER == "policy+fine"
    assert PARAMETERS["controller"].default == DEFAULT_CONTROLLER
    bringup = Path(__file__).resolve().parents[2] / "ctr_bringup"
    params = yaml.safe_load((bringup / "config" / "policy.yaml").read_text())["/**"]["ros__parameters"]
    assert params["controller"] == DEFAULT_CONTROLLER
    launch = (bringup / "launch" / "sim_policy.launch.py").read_text()
    assert f'DeclareLaunchArgument("controller", default_value="{DEFAULT_CONTROLLER}"' in launch


def test_evaluate_runs_policy_fine_by_default(capsys):
    import json

    from ctr_policy.deploy.policy_paths import default_policy_for
    from ctr_policy.evaluation.evaluate import main

    assert main(["--policy", str(default_policy_for("paper2")), "--goals", "8", "--seed", "3"]) == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert result["controller"] == "policy+fine" and result["goals"] == 8


def test_a_plain_train_uses_every_core_it_may_run_on_and_an_explicit_count_is_kept():
    import os

    import torch

    from ctr_policy.learning.train import Trainer

    usable = len(os.sched_getaffinity(0))
    assert config_from_args(["--tubes", "paper2"]).torch_threads() == usable
    assert config_from_args(["--tubes", "paper2", "--threads", "3"]).torch_threads() == 3
    before = torch.get_num_threads()
    try:
        Trainer(TrainConfig(tubes="paper2", total_steps=64, hidden_sizes="8,8", eval_goals=2, progress=False, threads=0,
                            out_dir=""))
        assert torch.get_num_threads() == usable
    finally:
        torch.set_num_threads(before)


def test_torch_worker_threads_wait_passively_unless_the_user_says_otherwise():
    """With every core training, spinning OpenMP workers slowed a small run 20x beside any other process."""
    import os
    import subprocess
    import sys

    probe = "import ctr_policy.learning.train, torch, os; print(os.environ['OMP_WAIT_POLICY'])"
    env = {k: v for k, v in os.environ.items() if k != "OMP_WAIT_POLICY"}
    assert subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True).stdout.strip() == "PASSIVE"
    env["OMP_WAIT_POLICY"] = "ACTIVE"
    assert subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True).stdout.strip() == "ACTIVE"


def test_the_4_tube_default_keeps_its_60_percent_curriculum_and_the_30_percent_one_is_a_flag_away():
    assert config_from_args(["--tubes", "paper4"]).tolerance_decay_steps_for_run() == 60_000
    assert config_from_args(["--tubes", "paper4", "--recipe", "td3-3x128-ws05-d30"]).tolerance_decay_steps_for_run() == 30_000
