"""The training task apart from the driver (issue #30): sim_node with task_services:=false keeps the
driver contract only, and task_node beside it serves sample_goal and reset_robot through the
driver's set_joints, with the draws sim_node's in-process task services make for the same seed."""

from __future__ import annotations

import numpy as np
import pytest
from ctr_interfaces.srv import ResetRobot, SampleGoal
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter

from ctr_sim.core import kinematics
from ctr_sim.driver.contract import DRIVER_CONTRACT, driver_problems
from ctr_sim.driver.sim_node import SimNode
from ctr_sim.task.sampler import TaskSampler
from ctr_sim.task.task_node import TaskNode
from ctr_sim.testing import spin_until

pytest.importorskip("rclpy")
pytestmark = pytest.mark.timeout(90)
TUBES = kinematics.paper_tubes(3)


def _overrides(**values):
    return [Parameter(k, value=v) for k, v in values.items()]


class Graph:
    """Nodes on one executor, and a client node calling services and waiting on their futures."""

    def __init__(self, context, *nodes):
        self.client = Node("task_test_client", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        for node in (*nodes, self.client):
            self.executor.add_node(node)

    def call(self, srv_type, name, request, timeout_s=20.0):
        client = self.client.create_client(srv_type, name)
        assert spin_until(self.executor, client.service_is_ready, timeout_s), f"{name} not served"
        future = client.call_async(request)
        assert spin_until(self.executor, future.done, timeout_s), f"{name} not answered"
        return future.result()

    def names(self, node_name):
        wait = lambda: (node_name, "/") in self.client.get_node_names_and_namespaces()  # noqa: E731
        assert spin_until(self.executor, wait, 10.0)
        return dict(self.client.get_service_names_and_types_by_node(node_name, "/"))


def test_sim_node_without_task_services_keeps_the_driver_contract_only(ros_context):
    sim = SimNode(context=ros_context, parameter_overrides=_overrides(task_services=False))
    graph = Graph(ros_context, sim)
    services = graph.names("sim_node")
    assert "/set_joints" in services and "/sample_goal" not in services and "/reset_robot" not in services
    assert spin_until(graph.executor, lambda: not driver_problems(graph.client, "sim_node"), 10.0), driver_problems(graph.client, "sim_node")
    assert driver_problems(graph.client, "no_such_driver") == ["no node /no_such_driver on the graph"]


def test_driver_problems_names_what_a_driver_lacks(ros_context):
    """A node offering none of the contract gets one line per required endpoint."""
    lonely = Node("half_driver", context=ros_context)
    graph = Graph(ros_context, lonely)
    graph.names("half_driver")
    problems = driver_problems(graph.client, "half_driver", required_only=True)
    required = [e for e in DRIVER_CONTRACT if e.required]
    assert len(problems) == len(required)
    assert any(p.startswith("/set_joints: not served") for p in problems)
    assert any(p.startswith("/joint_delta: not subscribed") for p in problems)


def test_task_node_resets_the_driver_through_set_joints_with_sim_nodes_draws(ros_context):
    sim = SimNode(context=ros_context, parameter_overrides=_overrides(task_services=False, tubes="paper3"))
    task = TaskNode(context=ros_context, parameter_overrides=_overrides(tubes="paper3", seed=5))
    graph = Graph(ros_context, sim, task)
    expected = TaskSampler(TUBES, seed=5)  # the in-process services' draws, same seed

    reset = graph.call(ResetRobot, "reset_robot", ResetRobot.Request(randomize=True))
    rotation, extension = expected.random_joints()
    assert reset.success, reset.message
    np.testing.assert_allclose(reset.rotation_rad, rotation, atol=1e-12)
    np.testing.assert_allclose(reset.extension_m, extension, atol=1e-12)
    np.testing.assert_allclose(sim.rotation_rad, reset.rotation_rad)  # the driver moved there
    np.testing.assert_allclose([reset.tip.x, reset.tip.y, reset.tip.z], sim.tip_m)

    goal = graph.call(SampleGoal, "sample_goal", SampleGoal.Request())
    g_rotation, g_extension, g_tip = expected.goal()
    assert goal.success and goal.goal.header.frame_id == "ctr_base"
    np.testing.assert_array_equal(goal.rotation_rad, g_rotation)
    np.testing.assert_allclose([goal.goal.point.x, goal.goal.point.y, goal.goal.point.z], g_tip, atol=1e-12)
    np.testing.assert_allclose(sim.rotation_rad, reset.rotation_rad)  # sampling a goal does not move the robot

    initial = graph.call(ResetRobot, "reset_robot", ResetRobot.Request(randomize=False))
    assert initial.success and initial.message == "reset to initial joints"
    np.testing.assert_allclose(initial.extension_m, kinematics.default_initial_joints(TUBES)[1])


def test_in_process_task_services_draw_what_the_sampler_draws(ros_context):
    """sim_node's default (task_services:=true) and task_node share one sampler: same seed, same goals."""
    sim = SimNode(context=ros_context, parameter_overrides=_overrides(seed=9))
    graph = Graph(ros_context, sim)
    expected = TaskSampler(TUBES, seed=9)
    for _ in range(3):
        goal = graph.call(SampleGoal, "sample_goal", SampleGoal.Request())
        np.testing.assert_array_equal(goal.rotation_rad, expected.goal()[0])
    reset = graph.call(ResetRobot, "reset_robot", ResetRobot.Request(randomize=True))
    np.testing.assert_allclose(reset.rotation_rad, expected.random_joints()[0], atol=1e-12)


def test_task_node_without_a_driver_fails_the_reset_and_says_which_service(ros_context):
    task = TaskNode(context=ros_context, parameter_overrides=_overrides(tubes="paper2", driver_timeout_s=0.5))
    graph = Graph(ros_context, task)
    reset = graph.call(ResetRobot, "reset_robot", ResetRobot.Request(randomize=True))
    assert not reset.success and reset.message == "no driver serves /set_joints: nothing moved"
    goal = graph.call(SampleGoal, "sample_goal", SampleGoal.Request())  # still serving
    assert goal.success and len(goal.rotation_rad) == 2


def test_task_node_refuses_bad_parameters_naming_them(ros_context):
    with pytest.raises(ValueError, match="tubes"):
        TaskNode(context=ros_context, parameter_overrides=_overrides(tubes="paper9"))
    with pytest.raises(ValueError, match="initial_rotation_rad / initial_extension_m"):
        TaskNode(context=ros_context, parameter_overrides=_overrides(tubes="paper2", initial_extension_m=[0.5, 0.5]))
    with pytest.raises(ValueError, match="model"):
        TaskNode(context=ros_context, parameter_overrides=_overrides(model="rigid"))
