"""Training-time domain randomisation as TrainConfig options (dr_*): rules, the env Trainer builds, a tiny run."""

from __future__ import annotations

import csv
import dataclasses
import json
import math

import pytest

from ctr_policy.learning.config import TrainConfig, config_from_args, config_problems, field_problems
from ctr_sim.envs.env import BatchedCtrReach
from ctr_sim.envs.randomization import DomainRandomization, RandomizedCtrReach

DR_FIELDS = ("dr_curvature_scale", "dr_length_offset_mm", "dr_tip_noise_mm", "dr_command_delay_steps")


def test_the_options_are_off_by_default_and_convert_to_si_units():
    c = TrainConfig()
    assert all(getattr(c, name) == 0 for name in DR_FIELDS)
    assert c.domain_randomization() == DomainRandomization() and not c.domain_randomization().enabled
    on = TrainConfig(dr_curvature_scale=0.1, dr_length_offset_mm=2.0, dr_tip_noise_mm=0.25, dr_command_delay_steps=2)
    assert field_problems(on) == {}
    r = on.domain_randomization()
    assert (r.curvature_scale_range, r.length_offset_m, r.tip_noise_m, r.command_delay_steps) == pytest.approx((0.1, 2e-3, 2.5e-4, 2))


@pytest.mark.parametrize("field, value", [
    ("dr_curvature_scale", 1.0), ("dr_curvature_scale", -0.01), ("dr_curvature_scale", math.nan),
    ("dr_length_offset_mm", -1.0), ("dr_length_offset_mm", math.inf), ("dr_length_offset_mm", 25.5),  # paper2: at most 25 mm
    ("dr_tip_noise_mm", -0.1), ("dr_tip_noise_mm", math.nan),
    ("dr_command_delay_steps", -1), ("dr_command_delay_steps", 150),  # release episodes are 150 steps
])
def test_a_bad_option_is_named_by_the_config_refused_by_the_trainer_and_the_command_line(field, value, tmp_path, capsys):
    from ctr_policy.learning.train import Trainer

    config = dataclasses.replace(TrainConfig(out_dir=str(tmp_path)), **{field: value})
    assert list(field_problems(config)) == [field]
    flag = "--" + field.replace("_", "-")
    assert config_problems(config)[0].startswith(flag + ":")
    with pytest.raises(ValueError, match=flag):
        Trainer(config)
    assert not any(tmp_path.iterdir()), "a refused config wrote something"
    with pytest.raises(SystemExit):
        config_from_args([flag, str(value), "--out-dir", str(tmp_path)])
    assert f"error: {flag}:" in capsys.readouterr().err


def test_the_bounds_that_depend_on_the_tubes_and_the_episode():
    assert field_problems(TrainConfig(tubes="paper2", dr_length_offset_mm=25.0)) == {}
    assert field_problems(TrainConfig(tubes="paper4", dr_length_offset_mm=10.0)) == {}
    assert "at most 10 mm" in field_problems(TrainConfig(tubes="paper4", dr_length_offset_mm=10.5))["dr_length_offset_mm"]
    assert field_problems(TrainConfig(episode_steps=20, dr_command_delay_steps=19)) == {}
    assert "(20 steps)" in field_problems(TrainConfig(episode_steps=20, dr_command_delay_steps=20))["dr_command_delay_steps"]
    assert "(1100 steps)" in field_problems(TrainConfig(step_preset="paper", dr_command_delay_steps=1100))["dr_command_delay_steps"]


def test_the_trainer_builds_the_randomised_env_only_when_an_option_is_on(tmp_path):
    from ctr_policy.learning.train import Trainer, simulated_env

    base = TrainConfig(tubes="paper2", num_envs=2, episode_steps=5, hidden_sizes="8,8", buffer_size=200, out_dir=str(tmp_path))
    assert type(simulated_env(base)) is BatchedCtrReach
    for field, value in zip(DR_FIELDS, (0.1, 1.0, 0.1, 1)):
        env = Trainer(dataclasses.replace(base, **{field: value})).env
        assert type(env) is RandomizedCtrReach and getattr(env.randomization, {
            "dr_curvature_scale": "curvature_scale_range", "dr_length_offset_mm": "length_offset_m",
            "dr_tip_noise_mm": "tip_noise_m", "dr_command_delay_steps": "command_delay_steps"}[field]) > 0
    # an env given to the trainer (trainer_node's robot on the graph) cannot be randomised
    with pytest.raises(ValueError, match="domain randomisation"):
        Trainer(dataclasses.replace(base, dr_tip_noise_mm=0.1), env=BatchedCtrReach("paper2", num_envs=2, max_episode_steps=5))


def test_a_tiny_training_with_every_option_on_runs_evaluates_on_the_nominal_plant_and_writes_its_progress(tmp_path):
    from ctr_policy.learning.train import Trainer

    config = TrainConfig(tubes="paper2", num_envs=4, episode_steps=50, total_steps=2400, warmup_steps=400, eval_interval=1200,
                         eval_goals=20, batch_size=32, hidden_sizes="16,16", buffer_size=5000, checkpoint_interval=1200,
                         dr_curvature_scale=0.1, dr_length_offset_mm=2.0, dr_tip_noise_mm=0.2, dr_command_delay_steps=2,
                         progress=False, out_dir=str(tmp_path / "run"), seed=3)
    trainer = Trainer(config)
    evaluated_on = []
    summary = trainer.run(on_evaluation=lambda t, evaluation: evaluated_on.append(t.env.plant_tubes))
    env = trainer.env
    assert isinstance(env, RandomizedCtrReach) and env.plant_tubes != env.tubes  # trained on a perturbed plant
    assert env.tubes == BatchedCtrReach("paper2").tubes  # ... for the nominal model, which is saved and evaluated
    with open(tmp_path / "run" / "progress.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert [int(r["env_steps"]) for r in rows] == [1200, 2400]
    assert all(0.0 <= float(r["eval_success_rate"]) <= 1.0 and math.isfinite(float(r["eval_mean_error_mm"])) for r in rows)
    assert summary["env_steps"] == 2400 and len(evaluated_on) == 2
    stored = json.loads((tmp_path / "run" / "config.json").read_text())
    assert {name: stored[name] for name in DR_FIELDS} == {"dr_curvature_scale": 0.1, "dr_length_offset_mm": 2.0,
                                                          "dr_tip_noise_mm": 0.2, "dr_command_delay_steps": 2}
    # the evaluation during training is on the nominal plant: the same figure as a fresh evaluation of the saved actor there
    from ctr_policy.evaluation.rollout import evaluate_actions

    nominal = evaluate_actions(lambda obs, goal: trainer.agent.act(obs, goal, actor=trainer.agent.policy_actor), env.tubes,
                               goals=20, seed=config.eval_seed, tolerance_m=1e-3, episode_steps=50)
    assert float(rows[-1]["eval_mean_error_mm"]) == pytest.approx(nominal["mean_error_mm"], rel=1e-9)
    # a resume restores the randomisation's generators and the current plant
    resumed = Trainer(dataclasses.replace(config, resume=True))
    assert resumed.load_checkpoint()
    assert resumed.env.plant_tubes == env.plant_tubes
    assert resumed.env.randomization_state() == env.randomization_state()


def test_trainer_node_has_no_dr_parameters_and_refuses_one_given_naming_it(ros_context):
    from rclpy.parameter import Parameter

    from ctr_policy.nodes import trainer_node

    assert not set(DR_FIELDS) & set(trainer_node.PARAMETERS)
    with pytest.raises(ValueError, match=r"^dr_tip_noise_mm: domain randomisation is an option of the simulated training"):
        trainer_node.TrainerNode(context=ros_context, parameter_overrides=[Parameter("dr_tip_noise_mm", value=0.1)])
    node = trainer_node.TrainerNode(context=ros_context)
    try:
        assert not node.train_config().domain_randomization().enabled
    finally:
        node.destroy_node()
