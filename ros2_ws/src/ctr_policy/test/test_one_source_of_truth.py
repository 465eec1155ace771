"""One home per concept: step limits, training-config rules, and the checks built on them."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from ctr_policy.learning.config import TrainConfig, config_problems, field_problems
from ctr_sim.core.limits import DEFAULT_LIMITS, STEP_PRESETS_M, StepLimits


def test_every_user_of_the_step_limits_reads_the_same_values():
    from ctr_sim import EPISODE_STEPS
    from ctr_sim.driver.command_validation import validate_joint_delta
    from ctr_sim.envs.env import BatchedCtrReach
    from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS

    assert EPISODE_STEPS is DEFAULT_EPISODE_STEPS
    for preset, extension_m in STEP_PRESETS_M.items():
        env = BatchedCtrReach("paper2", step_preset=preset)
        assert env.limits == StepLimits.preset(preset) == StepLimits(math.radians(5.0), extension_m)
    # sim_node's command validation clips at the same default limits
    check = validate_joint_delta([1.0, -1.0], [1.0, -1.0], 2)
    np.testing.assert_allclose(check.rotation_rad, [DEFAULT_LIMITS.rotation_rad, -DEFAULT_LIMITS.rotation_rad])
    np.testing.assert_allclose(check.extension_m, [DEFAULT_LIMITS.extension_m, -DEFAULT_LIMITS.extension_m])


def test_step_limit_mismatch_names_both_sides_and_the_quantity():
    assert StepLimits().mismatch(StepLimits.preset("release"), "policy", "robot") is None
    message = StepLimits.preset("paper").mismatch(StepLimits.preset("release"), "policy", "robot")
    assert "extension step" in message and "policy" in message and "robot" in message and "rotation" not in message


@pytest.mark.parametrize("field, value", [
    ("noise_type", "type9"), ("tolerance_schedule", "cosine"), ("step_preset", "fast"), ("batch_size", 0),
    ("gamma", 1.5), ("tau", 0.0), ("random_eps", -0.1), ("learning_rate", math.nan), ("hidden_sizes", "128,,x"),
    ("policy_average_tau", 1.0), ("buffer_size", 0), ("seed", -1), ("tubes", "paper9"), ("action_l2", -1.0),
    # upper bounds (issue #34: every numeric input has a range; before, each of these was accepted)
    ("total_steps", 10**30), ("learning_rate", 50.0), ("batch_size", 10**9), ("buffer_size", 10**12), ("threads", 10**6),
    ("sigma_rotation_rad", 1e308), ("updates_per_step", 1e6), ("eval_tolerance_mm", 1e9), ("future_k", 10**6),
])
def test_a_bad_field_is_named_by_the_config_itself_and_refused_by_the_trainer(field, value, tmp_path):
    from ctr_policy.learning.train import Trainer

    config = dataclasses.replace(TrainConfig(out_dir=str(tmp_path)), **{field: value})
    assert list(field_problems(config)) == [field]
    assert config_problems(config)[0].startswith("--" + field.replace("_", "-") + ":")
    with pytest.raises(ValueError, match=field.replace("_", "-")):
        Trainer(config)
    assert not any(tmp_path.iterdir()), "a refused config wrote something"


def test_the_default_config_is_valid():
    assert field_problems(TrainConfig()) == {}


def test_every_numeric_field_has_both_bounds():
    from ctr_policy.learning.config import field_kind, field_range

    numeric = [f.name for f in dataclasses.fields(TrainConfig) if field_kind(f) in ("int", "float")]
    unbounded = [name for name in numeric if field_range(name) is None or field_range(name)[1] is None]
    assert numeric and unbounded == []


def test_policy_node_refuses_a_policy_trained_with_other_step_sizes(ros_context):
    from rclpy.parameter import Parameter

    from ctr_policy.nodes.policy_node import PolicyNode

    # the shipped policy was trained with 5 deg / 1 mm; a robot at 0.1 mm per step must not run it
    with pytest.raises(ValueError, match=r"policy_path: .*other step sizes.*extension step 0\.001 m \(policy\) != 0\.0001 m"):
        PolicyNode(context=ros_context, parameter_overrides=[Parameter("tubes", value="paper3"),
                                                             Parameter("max_extension_step_m", value=1e-4)])
    node = PolicyNode(context=ros_context, parameter_overrides=[Parameter("tubes", value="paper3")])
    try:
        assert node.step_sizes == pytest.approx((DEFAULT_LIMITS.rotation_rad, DEFAULT_LIMITS.extension_m))
    finally:
        node.destroy_node()


def test_node_parameter_rules_and_descriptors_come_from_one_table():
    from ctr_sim.ros_common.node_parameters import NodeParameter

    rate = NodeParameter(100.0, "rate", unit="Hz", low=0.0, high=10000.0, low_open=True)
    assert rate.problem("rate_hz", 50) is None and rate.problem("rate_hz", 10000.0) is None
    for bad in (0.0, -1.0, 1e5, math.nan, True, "fast"):
        assert rate.problem("rate_hz", bad).startswith("rate_hz: must be a finite number in (0, 10000] Hz")
    d = rate.descriptor("rate_hz")
    assert d.dynamic_typing and (d.floating_point_range[0].from_value, d.floating_point_range[0].to_value) == (0.0, 10000.0)
    assert "(0, 10000] Hz" in d.description
    count = NodeParameter(10, "count", "int", low=1, high=100)
    assert count.problem("n", 1.5).startswith("n: must be an integer") and count.problem("n", 0) and count.problem("n", 7) is None
    assert count.descriptor("n").integer_range[0].to_value == 100 and count.descriptor("n").dynamic_typing
    choice = NodeParameter("clip", "policy", "str", choices=("clip", "reject"))
    assert choice.problem("p", "drop") == "p: must be one of ['clip', 'reject'], got 'drop'"


def test_every_node_declares_from_its_table_with_ranges_where_bounds_are_closed():
    from ctr_policy.nodes import policy_node, trainer_node
    from ctr_sim.driver import sim_node

    for table in (sim_node.PARAMETERS, policy_node.PARAMETERS, trainer_node.PARAMETERS):
        for name, spec in table.items():
            assert spec.problem(name, spec.default) is None, (name, spec.default)  # every default passes its own rule
            d = spec.descriptor(name)
            assert d.description
            if spec.kind == "float" and spec.low is not None and spec.high is not None:
                assert d.floating_point_range, name
    # what spin_node reads (ctr_sim.ros_common.executors) is one definition in both robot-loop nodes
    for name in ("executor", "realtime_priority"):
        assert sim_node.PARAMETERS[name] is policy_node.PARAMETERS[name], name
    # trainer_node's training parameters are TrainConfig's fields with TrainConfig's rules
    gamma = trainer_node.PARAMETERS["gamma"]
    assert gamma.default == TrainConfig().gamma and gamma.read_only
    assert gamma.problem("gamma", 1.5).startswith("gamma: must be")
    assert trainer_node.PARAMETERS["noise_type"].problem("noise_type", "type9") == \
        "noise_type: " + field_problems(dataclasses.replace(TrainConfig(), noise_type="type9"))["noise_type"]
    # 0 = a fraction of the episode budget (trainer_node.train_config), as TrainConfig's 0 = a fraction of total_steps
    decay = trainer_node.PARAMETERS["tolerance_decay_steps"]
    assert decay.default == 0 and decay.problem("tolerance_decay_steps", 0) is None
    assert decay.problem("tolerance_decay_steps", -1).startswith("tolerance_decay_steps: must be")


def test_trainer_node_refuses_a_step_preset_other_than_the_robots_limits(ros_context):
    from rclpy.parameter import Parameter

    from ctr_policy.nodes.trainer_node import TrainerNode

    with pytest.raises(ValueError, match=r"step_preset: .*extension step 0\.0001 m \(step_preset 'paper'\) != 0\.001 m \(robot"):
        TrainerNode(context=ros_context, parameter_overrides=[Parameter("step_preset", value="paper")])
    node = TrainerNode(context=ros_context, parameter_overrides=[Parameter("step_preset", value="paper"),
                                                                 Parameter("max_extension_step_m", value=1e-4)])
    node.destroy_node()


def test_the_step_limit_parameters_are_one_declaration_in_the_three_nodes():
    """sim_node applies max_rotation_step_rad / max_extension_step_m; policy_node and trainer_node are told
    them: the same default, unit and bounds (ctr_sim.ros_common.node_parameters.step_limit_parameters)."""
    from ctr_policy.nodes import policy_node, trainer_node
    from ctr_sim.driver import sim_node

    for name, default in (("max_rotation_step_rad", DEFAULT_LIMITS.rotation_rad), ("max_extension_step_m", DEFAULT_LIMITS.extension_m)):
        driver, policy, trainer = (table[name] for table in (sim_node.PARAMETERS, policy_node.PARAMETERS, trainer_node.PARAMETERS))
        for spec in (driver, policy, trainer):
            assert (spec.default, spec.unit, spec.low, spec.high, spec.low_open) == (default, driver.unit, 0.0, driver.high, True), name
        assert not driver.read_only and policy.read_only and trainer.read_only
        assert "as set on the driver" in policy.description and "as set on the driver" in trainer.description
