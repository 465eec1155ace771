"""Issue #34, classes 2 and 3: policy_node refuses to drive a robot it does not match, naming both sides.

* a robot of another tube count (sim_node on paper4 under a policy_node on paper2, and the reverse):
  before, the 4-tube state was read as a 2-tube one and the goal ended "timed out after N commands";
  the reverse ended "no fresh robot state", the mismatch only in the log;
* two drivers of one name (two sim_nodes): before, their states were mixed and a goal "succeeded"
  while the commanded robot was elsewhere. Now goals are refused (and an active one aborted) while a
  state topic has two publishers, and each sim_node reports the other.
"""

from __future__ import annotations

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from ctr_policy.testing.policy_graph import params  # noqa: E402
from ctr_sim.core import kinematics  # noqa: E402
from ctr_sim.core.tubes import resolve_tubes  # noqa: E402

pytestmark = pytest.mark.timeout(120)


def _graph_with_sim(policy_graph, stand_in_policy, policy_tubes: str, sim_tubes: str, **policy_parameters):
    """policy_node on ``policy_tubes`` (a stand-in policy of that tube count) beside a sim_node on ``sim_tubes``."""
    from ctr_sim.driver.sim_node import SimNode

    stand_in_policy.n_tubes = resolve_tubes(policy_tubes).n_tubes
    g = policy_graph(sim=False, tubes=policy_tubes, policy_path="stand-in", **policy_parameters)
    g.sim = SimNode(context=g.client.node.context, parameter_overrides=params(tubes=sim_tubes, seed=5))
    g.client.executor.add_node(g.sim)
    return g


def _reachable(tubes_name: str, seed: int = 2) -> tuple:
    tubes = resolve_tubes(tubes_name)
    rotation, extension = kinematics.sample_joints(tubes, np.random.default_rng(seed))
    return tuple(kinematics.tip_positions(tubes, rotation[None], extension[None])[0])


@pytest.mark.parametrize("policy_tubes, sim_tubes, state_topic", [
    ("paper2", "paper4", "joint_states"),  # more joints than the policy's: before, read as a 2-tube state
    ("paper4", "paper2", "joint_states"),  # fewer: before, "no fresh robot state"
    ("paper2", "paper4", "robot_state"),
])
def test_a_robot_of_another_tube_count_is_refused_naming_both_sides(policy_graph, stand_in_policy, policy_tubes, sim_tubes, state_topic):
    g = _graph_with_sim(policy_graph, stand_in_policy, policy_tubes, sim_tubes, state_topic=state_topic)
    n_policy, n_sim = resolve_tubes(policy_tubes).n_tubes, resolve_tubes(sim_tubes).n_tubes
    assert g.client.spin_until(lambda: g.policy.robot_match.mismatch, 20.0), "policy_node never saw the robot's state"
    status, result = g.client.reach(_reachable(policy_tubes), timeout_s=5.0)
    assert status == "aborted" and not result.success
    assert f"{state_topic} is the state of a {n_sim}-tube robot" in result.message, result.message
    assert f"drives {n_policy} tubes" in result.message and f"tubes:={policy_tubes}" in result.message, result.message
    assert g.policy.commands_sent == 0 and g.sim.commands_rejected == 0


def test_a_goal_in_progress_is_aborted_when_the_robot_changes_tube_count(policy_graph, stand_in_policy):
    """A goal accepted on a matching robot ends at the first state of another tube count, with the reason."""
    from sensor_msgs.msg import JointState

    from ctr_sim.ros_common.ros_conversions import joint_names

    stand_in_policy.n_tubes = 3
    g = policy_graph(sim=False, policy_path="stand-in", goal_timeout_s=60.0)
    g.publish_goal(_reachable("paper3"))
    assert g.client.spin_until(lambda: g.policy.task is not None, 10.0), g.policy.last_refusal
    pub = g.publisher(JointState, "joint_states")
    pub.publish(JointState(name=joint_names(2), position=[0.0, 0.0, -0.05, -0.02]))
    assert g.client.spin_until(lambda: g.policy.task is None, 10.0)
    assert "joint_states is the state of a 2-tube robot" in g.policy.last_outcome, g.policy.last_outcome
    assert "'tube_3_rotation' missing" in g.policy.last_outcome


def _tube_file(folder, change=None, rename: bool = False):
    """paper3 as a tube file, with ``change(spec)`` applied and, with ``rename``, other tube names."""
    import yaml

    spec = resolve_tubes("paper3").to_dict()
    if change:
        change(spec)
    if rename:
        for i, tube in enumerate(spec["tubes"]):
            tube["name"] = f"nitinol_{i}"
    path = folder / ("renamed.yaml" if rename else "other.yaml")
    path.write_text(yaml.safe_dump(spec, sort_keys=False))
    return path


def test_a_robot_of_the_same_tube_count_with_other_tubes_is_refused_naming_both_sides(policy_graph, stand_in_policy, tmp_path):
    """Before, a 3-tube robot with other tubes than policy_node's paper3 sent states that read as valid and
    was driven without a word; now its driver's own ``tubes`` parameter is asked for (ctr_policy.nodes.driver_tubes)."""
    path = _tube_file(tmp_path, lambda spec: spec["tubes"][1].update(curvature_per_m=spec["tubes"][1]["curvature_per_m"] * 1.2))
    g = _graph_with_sim(policy_graph, stand_in_policy, "paper3", str(path))
    assert g.client.spin_until(lambda: g.policy.robot_match.problem(), 20.0), "the driver's tubes were never compared"
    status, result = g.client.reach(_reachable("paper3"), timeout_s=5.0)
    assert status == "aborted" and not result.success, result.message
    assert f"robot driver /sim_node has tubes:={path}" in result.message, result.message
    assert "policy_node tubes:=paper3" in result.message and "curvatures" in result.message, result.message
    assert g.policy.commands_sent == 0


def test_the_same_tubes_under_another_file_and_other_names_are_the_same_robot(policy_graph, stand_in_policy, tmp_path):
    g = _graph_with_sim(policy_graph, stand_in_policy, "paper3", str(_tube_file(tmp_path, rename=True)))
    assert g.client.spin_until(lambda: g.policy.robot_match.driver_tubes.answers > 0, 20.0), "the driver was never asked"
    assert g.policy.robot_match.problem() == ""
    status, result = g.client.reach(_reachable("paper3"), timeout_s=20.0)
    assert status == "succeeded", result.message


def _second_sim(g, tubes: str = "paper3"):
    from ctr_sim.driver.sim_node import SimNode

    second = SimNode(context=g.client.node.context, parameter_overrides=params(tubes=tubes, seed=77))  # same name: /sim_node
    g.client.executor.add_node(second)
    return second


def test_two_drivers_of_one_name_are_refused_and_reported(policy_graph, stand_in_policy):
    g = policy_graph(policy_path="stand-in", sim_seed=99)
    second = _second_sim(g)
    try:
        assert g.client.spin_until(lambda: g.policy.robot_match.problem(), 10.0), "the second publisher was never seen"
        status, result = g.client.reach(g.sampled(), timeout_s=10.0)
        assert status == "aborted" and not result.success, result.message
        assert "two robot state publishers" in result.message and "interleave" in result.message, result.message
        assert "/sim_node, /sim_node" in result.message, result.message  # the graph names them
        assert g.policy.commands_sent == 0
        # each driver reports the other (its own check, once a second, on the steady clock)
        assert g.client.spin_until(lambda: g.sim.duplicates.problem and second.duplicates.problem, 10.0)
        assert "2 nodes named /sim_node" in g.sim.duplicates.problem and "joint_states" in g.sim.duplicates.problem
    finally:
        g.client.executor.remove_node(second)
        second.destroy_node()
    # the second one gone, goals are served again
    assert g.client.spin_until(lambda: not g.policy.robot_match.problem(), 10.0)
    status, result = g.client.reach(g.sampled(), timeout_s=20.0)
    assert status == "succeeded", result.message


def test_a_goal_in_progress_is_aborted_when_a_second_driver_appears(policy_graph, stand_in_policy):
    stand_in_policy.gain = 1e-3  # creeps: the goal stays active until the second driver is seen
    g = policy_graph(policy_path="stand-in", sim_seed=99, goal_timeout_s=60.0)
    g.publish_goal(g.sampled())
    assert g.client.spin_until(lambda: g.policy.task is not None, 10.0), g.policy.last_refusal
    second = _second_sim(g)
    try:
        assert g.client.spin_until(lambda: g.policy.task is None, 15.0), "the goal went on with two drivers"
        assert "two robot state publishers" in g.policy.last_outcome, g.policy.last_outcome
    finally:
        g.client.executor.remove_node(second)
        second.destroy_node()


def test_a_silent_second_publisher_is_not_a_second_robot(policy_graph, stand_in_policy):
    """A driver killed with SIGKILL stays in the graph until its DDS lease ends (~20 s); a restarted
    sim_node must be driven at once. A publisher that sends nothing (the stale entry) refuses nothing;
    one that sends valid states beside sim_node does."""
    from sensor_msgs.msg import JointState

    from ctr_sim.ros_common.ros_conversions import joint_names

    g = policy_graph(policy_path="stand-in", sim_seed=99)
    silent = g.publisher(JointState, "joint_states")
    assert g.client.spin_until(lambda: g.policy.robot_match.graph_problem(), 10.0)  # the graph lists two
    status, result = g.client.reach(g.sampled(), timeout_s=20.0)
    assert status == "succeeded", result.message
    # the same publisher now streams valid states of its own: refused
    state = JointState(name=joint_names(3), position=[0.0, 0.0, 0.0, -0.05, -0.03, -0.01])
    assert g.client.spin_until(lambda: silent.publish(state) or g.policy.robot_match.problem(), 10.0)
