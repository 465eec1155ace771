"""policy_node's ``controller`` parameter: the Jacobian baseline drives the robot over DDS.

The stand-in policy is told to hold still (gain 0), so the goal is reached only if the node really
computes its commands with the selected controller.
"""

from __future__ import annotations

import pytest

rclpy = pytest.importorskip("rclpy")

from ctr_policy.nodes.policy_node import PolicyNode  # noqa: E402
from ctr_policy.testing.policy_graph import params  # noqa: E402
from ctr_sim.core.kinematics import paper_tubes, project_extensions, tip_positions  # noqa: E402

pytestmark = pytest.mark.timeout(120)


@pytest.fixture
def still_policy(stand_in_policy):
    stand_in_policy.gain = 0.0  # the stand-in holds still
    return stand_in_policy


def test_controller_jacobian_reaches_a_goal_the_policy_would_not(still_policy, policy_graph):
    graph = policy_graph(policy_path="stand-in", sim_seed=99, controller="jacobian")
    # a goal a few steps away (0.3 rad, 3 mm), so that a loaded machine still gets there in time
    tubes = paper_tubes(3)
    goal = tip_positions(tubes, graph.sim.rotation_rad + 0.3, project_extensions(tubes, graph.sim.extension_m - 0.003))
    status, result = graph.client.reach(tuple(goal), timeout_s=60.0)
    assert status == "succeeded" and result.success, result.message
    assert result.final_error_m < 1e-3 and graph.policy.commands_sent > 0


def test_unknown_controller_is_refused_naming_the_parameter(still_policy, ros_context):
    with pytest.raises(ValueError, match="controller: must be one of"):
        PolicyNode(context=ros_context, parameter_overrides=params(tubes="paper3", policy_path="stand-in", controller="pid"))


def test_hold_and_average_drives_the_robot_over_dds(still_policy, policy_graph):
    """``hold_and_average_window``: the controller behind the filter still reaches the goal on the graph."""
    from ctr_policy.control.measurement_averaging import HoldAndAverage

    graph = policy_graph(policy_path="stand-in", sim_seed=99, controller="jacobian", hold_and_average_window=4)
    assert isinstance(graph.policy.controller, HoldAndAverage)
    tubes = paper_tubes(3)
    goal = tip_positions(tubes, graph.sim.rotation_rad + 0.3, project_extensions(tubes, graph.sim.extension_m - 0.003))
    status, result = graph.client.reach(tuple(goal), timeout_s=60.0)
    assert status == "succeeded" and result.success, result.message
