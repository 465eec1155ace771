"""ROS-free command and parameter validation shared by sim_node and the policy node."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from ctr_sim.core import kinematics
from ctr_sim.driver.command_validation import (
    DEFAULT_LIMITS,
    StepLimits,
    parameter_problem,
    validate_joint_delta,
    validate_joints,
)

LIMITS = StepLimits(rotation_rad=math.radians(5.0), extension_m=1e-3)


def test_a_delta_within_the_limits_passes_unchanged():
    check = validate_joint_delta([0.01, -0.02, 0.0], [1e-4, 0.0, -5e-4], 3, LIMITS)
    assert check.accepted and not check.clipped and check.problems == []
    np.testing.assert_array_equal(check.rotation_rad, [0.01, -0.02, 0.0])
    np.testing.assert_array_equal(check.extension_m, [1e-4, 0.0, -5e-4])


def test_empty_arrays_mean_no_change():
    check = validate_joint_delta([], [2e-4, 0.0], 2, LIMITS)
    assert check.accepted
    np.testing.assert_array_equal(check.rotation_rad, [0.0, 0.0])


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_values_reject_the_command_and_name_the_field(bad):
    check = validate_joint_delta([0.0, bad, 0.0], [0.0, 0.0, 0.0], 3, LIMITS)
    assert not check.accepted and check.rotation_rad is None
    assert "rotation_delta_rad[1]" in check.message
    assert check.message.endswith(f"must be finite, got {bad!r}")  # a float, not np.float64(nan)
    check = validate_joint_delta([0.0] * 3, [bad, 0.0, 0.0], 3, LIMITS)
    assert not check.accepted and "extension_delta_m[0]" in check.message


def test_wrong_number_of_tubes_is_rejected():
    check = validate_joint_delta([0.0, 0.0], [0.0, 0.0, 0.0], 3, LIMITS)
    assert not check.accepted and "rotation_delta_rad" in check.message and "got 2" in check.message


def test_over_limit_is_clipped_or_rejected_by_policy():
    clip = validate_joint_delta([1.0, -1.0], [0.01, -0.0005], 2, LIMITS, policy="clip")
    assert clip.accepted and clip.clipped
    np.testing.assert_allclose(clip.rotation_rad, [LIMITS.rotation_rad, -LIMITS.rotation_rad])
    np.testing.assert_allclose(clip.extension_m, [1e-3, -0.0005])
    assert "rotation_delta_rad[0]" in clip.message and "extension_delta_m[0]" in clip.message
    reject = validate_joint_delta([0.0, 0.0], [0.01, 0.0], 2, LIMITS, policy="reject")
    assert not reject.accepted and "extension_delta_m[0]" in reject.message
    with pytest.raises(ValueError, match="over_limit_policy"):
        validate_joint_delta([0.0], [0.0], 1, LIMITS, policy="ignore")


def test_absolute_joints_are_wrapped_and_projected_or_rejected():
    tubes = kinematics.paper_tubes(3)
    check = validate_joints([4.0, 0.0, -4.0], [0.01, -0.05, -0.02], tubes, policy="clip")
    assert check.accepted and check.clipped and "extension_m" in check.message
    assert np.all(np.abs(check.rotation_rad) <= math.pi)
    assert kinematics.extensions_feasible(tubes, check.extension_m)
    assert not validate_joints([0.0] * 3, [0.01, -0.05, -0.02], tubes, policy="reject").accepted
    assert not validate_joints([0.0] * 3, [0.0] * 2, tubes).accepted
    assert "rotation_rad[2]" in validate_joints([0.0, 0.0, math.nan], [0.0] * 3, tubes).message


def test_default_start_is_half_extended_and_feasible():
    tubes = kinematics.paper_tubes(4)
    rotation, extension = kinematics.default_initial_joints(tubes)
    np.testing.assert_array_equal(rotation, 0.0)
    np.testing.assert_allclose(extension, -0.5 * np.asarray(tubes.lengths_m))
    assert kinematics.extensions_feasible(tubes, extension)


@pytest.mark.parametrize(
    "name,value",
    [("rate_hz", 0.0), ("rate_hz", -5), ("rate_hz", math.nan), ("rate_hz", "fast"), ("backbone_rate_hz", -1.0),
     ("max_rotation_step_rad", 0.0), ("max_extension_step_m", 1.0), ("command_timeout_s", -0.1),
     ("over_limit_policy", "ignore"), ("seed", -1)],
)
def test_bad_parameters_are_named(name, value):
    reason = parameter_problem(name, value)
    assert reason is not None and reason.startswith(name)


@pytest.mark.parametrize("name,value", [("rate_hz", 1000), ("rate_hz", 100.0), ("backbone_rate_hz", 0.0),
                                        ("command_timeout_s", 0.0), ("over_limit_policy", "reject"), ("seed", 3)])
def test_good_parameters_pass(name, value):
    assert parameter_problem(name, value) is None



def _commands(limit: float):
    """Lists of about one per tube, mostly within +-1.5 x the limit (both sides of it), with specials."""
    value = st.one_of(st.floats(-1.5, 1.5).map(lambda x: x * limit), st.sampled_from([limit, -limit, 0.0, -0.0]),
                      st.floats(allow_nan=True, allow_infinity=True))
    return st.lists(value, min_size=0, max_size=5)


@settings(max_examples=600, deadline=None)
@given(st.integers(1, 4), st.data(), st.sampled_from(["clip", "reject"]))
def test_the_python_float_path_of_usual_commands_decides_as_the_full_rules(n, data, policy):
    """validate_joint_delta's shortcut for n finite in-limit values (command_validation._within_limits)
    gives the same outcome, arrays and problems as the full NumPy rules on any input."""
    from ctr_sim.driver import command_validation

    lengths = st.sampled_from([n, n, n, 0, n + 1, max(n - 1, 0)])
    rotation = data.draw(_commands(DEFAULT_LIMITS.rotation_rad), label="rotation")
    extension = data.draw(_commands(DEFAULT_LIMITS.extension_m), label="extension")
    size_r, size_e = data.draw(lengths), data.draw(lengths)
    rotation = (rotation * (size_r // max(len(rotation), 1) + 1))[:size_r] if rotation else [0.0] * size_r
    extension = (extension * (size_e // max(len(extension), 1) + 1))[:size_e] if extension else [0.0] * size_e
    fast = validate_joint_delta(rotation, extension, n, DEFAULT_LIMITS, policy)
    shortcut = command_validation._within_limits
    command_validation._within_limits = lambda *args: None
    try:
        full = validate_joint_delta(rotation, extension, n, DEFAULT_LIMITS, policy)
    finally:
        command_validation._within_limits = shortcut
    assert (fast.accepted, fast.problems, fast.clipped) == (full.accepted, full.problems, full.clipped)
    for a, b in ((fast.rotation_rad, full.rotation_rad), (fast.extension_m, full.extension_m)):
        assert (a is None) == (b is None)
        if a is not None:
            assert a.dtype == b.dtype and a.tobytes() == b.tobytes()
