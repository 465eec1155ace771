"""policy_node's ``controller`` parameter: the Jacobian baseline drives the robot over DDS.

The stand-in policy is told to hold still (gain 0), so the goal is reached only if the node really
computes its commands with the selected controller.
"""

from __future__ import annotations

import pytest

rclpy = pytest.importorskip("rclpy")

from policy_fakes import JacobianPolicy  # noqa: E402
from test_policy_node import Graph, params, unique_domain_id  # noqa: E402

import ctr_policy.policy_io  # noqa: E402
from ctr_policy.policy_node import PolicyNode  # noqa: E402
from ctr_sim.kinematics import paper_tubes, project_extensions, tip_positions  # noqa: E402

pytestmark = pytest.mark.timeout(120)


@pytest.fixture
def still_context(monkeypatch):
    monkeypatch.setattr(ctr_policy.policy_io, "load_policy", lambda path: JacobianPolicy(paper_tubes(3), gain=0.0))
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=unique_domain_id())
    yield ctx
    rclpy.try_shutdown(context=ctx)


def test_controller_jacobian_reaches_a_goal_the_policy_would_not(still_context):
    graph = Graph(still_context, controller="jacobian")
    try:
        # a goal a few steps away (0.3 rad, 3 mm), so that a loaded machine still gets there in time
        tubes = paper_tubes(3)
        goal = tip_positions(tubes, graph.sim.rotation_rad + 0.3, project_extensions(tubes, graph.sim.extension_m - 0.003))
        status, result = graph.client.reach(tuple(goal), timeout_s=60.0)
        assert status == "succeeded" and result.success, result.message
        assert result.final_error_m < 1e-3 and graph.policy.commands_sent > 0
    finally:
        graph.close()


def test_unknown_controller_is_refused_naming_the_parameter(still_context):
    with pytest.raises(ValueError, match="controller: must be one of"):
        PolicyNode(context=still_context, parameter_overrides=params(tubes="paper3", policy_path="stand-in", controller="pid"))
