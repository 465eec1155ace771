"""Issue #34, class 6: every numeric input has a physical range, and a wrong parameter type is named.

Before: ``set_joints`` with a rotation of 1e308 rad was answered "applied" with a meaningless wrapped
angle (and a 1e308 increment was clipped and applied), and an integer parameter set to 1.5 got
rclpy's "Wrong parameter type, expected 'Type.INTEGER' got 'Type.DOUBLE'" without the parameter's name.
"""

from __future__ import annotations

import math

import pytest

from ctr_sim.core import kinematics
from ctr_sim.driver.command_validation import MAX_ABS_ROTATION_RAD, SIM_NODE_PARAMETERS, validate_joint_delta, validate_joints

TUBES = kinematics.paper_tubes(3)
GOOD_EXTENSION = [-0.05, -0.03, -0.01]


@pytest.mark.parametrize("rotation, extension, field", [
    ([1e308, 0.0, 0.0], GOOD_EXTENSION, "rotation_rad[0]"),
    ([0.0, 90.0, 0.0], GOOD_EXTENSION, "rotation_rad[1]"),  # degrees sent as radians
    ([0.0, 0.0, -7.0], GOOD_EXTENSION, "rotation_rad[2]"),
    ([0.0, 0.0, 0.0], [-50.0, -30.0, -10.0], "extension_m[0]"),  # millimetres sent as metres
    ([0.0, 0.0, 0.0], [0.0, 0.0, 1e308], "extension_m[2]"),
])
def test_absolute_joints_outside_their_physical_range_are_refused_under_either_policy(rotation, extension, field):
    for policy in ("clip", "reject"):
        check = validate_joints(rotation, extension, TUBES, policy)
        assert not check.accepted, (rotation, extension, policy)
        assert check.message.startswith(field) and "physical range" in check.message, check.message


def test_absolute_joints_inside_the_range_are_still_wrapped_and_projected():
    check = validate_joints([MAX_ABS_ROTATION_RAD, -4.0, 3.0], [0.01, -0.03, -0.01], TUBES, "clip")
    assert check.accepted and check.clipped  # a positive extension is projected, as before
    assert all(-math.pi < a <= math.pi for a in check.rotation_rad)


@pytest.mark.parametrize("rotation, extension, field", [
    ([1e308, 0.0, 0.0], [], "rotation_delta_rad[0]"),
    ([], [0.0, -2.0, 0.0], "extension_delta_m[1]"),
])
def test_an_increment_outside_its_physical_range_is_rejected_not_clipped(rotation, extension, field):
    check = validate_joint_delta(rotation, extension, 3, policy="clip")
    assert not check.accepted and check.message.startswith(field), check.message
    assert validate_joint_delta([1.0, 0.0, 0.0], [], 3, policy="clip").clipped  # an over-limit step is still clipped


def test_every_numeric_sim_node_parameter_has_both_bounds():
    unbounded = [n for n, p in SIM_NODE_PARAMETERS.items() if p.kind in ("int", "float") and (p.low is None or p.high is None)]
    assert unbounded == []


def test_policy_node_numeric_parameters_have_both_bounds():
    policy_node = pytest.importorskip("ctr_policy.nodes.policy_node")
    unbounded = [n for n, p in policy_node.PARAMETERS.items() if p.kind in ("int", "float") and (p.low is None or p.high is None)]
    assert unbounded == []


def test_set_joints_service_refuses_1e308_rad_and_a_float_for_an_integer_parameter_names_it(ros_context):
    from ctr_interfaces.srv import SetJoints
    from rcl_interfaces.srv import SetParameters
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from ctr_sim.driver.sim_node import SimNode
    from ctr_sim.testing import spin_until

    sim = SimNode(context=ros_context)
    client = Node("range_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (sim, client):
        executor.add_node(node)
    try:
        def call(srv_type, name, request):
            c = client.create_client(srv_type, name)
            assert spin_until(executor, c.service_is_ready, 10.0)
            future = c.call_async(request)
            assert spin_until(executor, future.done, 10.0)
            return future.result()

        before = sim.rotation_rad.copy()
        answer = call(SetJoints, "set_joints", SetJoints.Request(rotation_rad=[1e308, 0.0, 0.0], extension_m=GOOD_EXTENSION))
        assert not answer.success and answer.message.startswith("rotation_rad[0]"), answer.message
        assert (sim.rotation_rad == before).all()
        # over the parameter service, as `ros2 param set /sim_node seed 1.5` sends it
        request = SetParameters.Request(parameters=[Parameter("seed", value=1.5).to_parameter_msg()])
        result = call(SetParameters, "sim_node/set_parameters", request).results[0]
        assert not result.successful and result.reason.startswith("seed: must be an integer"), result.reason
        assert sim.get_parameter("seed").value == 0
        assert call(SetParameters, "sim_node/set_parameters", SetParameters.Request(
            parameters=[Parameter("seed", value=5).to_parameter_msg()])).results[0].successful
        assert sim.get_parameter("seed").value == 5
    finally:
        executor.shutdown()
        sim.destroy_node()
        client.destroy_node()


@pytest.mark.parametrize("name, value, accepted", [("rate_hz", 3.4386724268220124e-159, False), ("rate_hz", 0.009, False), ("rate_hz", 0.01, True),
                                                   ("backbone_rate_hz", 1e-9, False), ("backbone_rate_hz", 0.0, True)])
def test_a_rate_too_slow_for_a_timer_is_refused_and_nothing_is_applied(ros_context, name, value, accepted):
    """3.4e-159 Hz (found by test_fuzz_nodes) passed the old '> 0' bound, was applied, and then made rclpy's
    create_timer raise: a refused-looking value that stayed. Rates start at 0.01 Hz (0 still turns the backbone off)."""
    from rclpy.parameter import Parameter

    from ctr_sim.driver.sim_node import SimNode

    sim = SimNode(context=ros_context)
    try:
        before = sim.get_parameter(name).value
        result = sim.set_parameters([Parameter(name, value=value)])[0]
        assert result.successful == accepted, result.reason
        assert sim.get_parameter(name).value == (value if accepted else before)
        if not accepted:
            assert name in result.reason, result.reason
    finally:
        sim.destroy_node()
