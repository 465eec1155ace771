"""Who else is on the ROS graph: other publishers of a topic, other nodes of one's own name.

A controller reads the robot state by topic name, so a second publisher of ``joint_states`` (a
second sim_node or driver, a bag played back) mixes the states of two robots into one stream:
policy_node once reported "succeeded, 0.87 mm" while the robot it commanded was 44 mm away. Two
nodes of one name also share their services and parameters. These helpers read the graph
(``get_publishers_info_by_topic``, ``get_node_names_and_namespaces``), so they see other processes
too; a publisher that appeared less than a discovery round-trip ago may still be missed, which is
why the nodes look again while they run (:class:`DuplicateWatch`, policy_node's
:class:`ctr_policy.nodes.robot_match.RobotMatch`). A process killed with SIGKILL stays listed until
its DDS lease ends (about 20 s): the graph reports, the state stream decides (robot_match).
"""

from __future__ import annotations

import time
from typing import Iterable


def other_publishers(node, topic: str) -> list[str]:
    """Fully qualified names of the publishers of ``topic`` other than ``node``'s own, one per publisher.

    ``node``'s own publishers are discounted one per publisher it created on the topic, so two
    nodes of the same name (two sim_node processes) still see each other.
    """
    name = node.resolve_topic_name(topic)
    infos = node.get_publishers_info_by_topic(name)
    own = sum(1 for p in node.publishers if p.topic_name == name)
    me = (node.get_name(), node.get_namespace())
    others = []
    for info in infos:
        if (info.node_name, info.node_namespace) == me and own > 0:
            own -= 1
            continue
        others.append(publisher_name(info.node_name, info.node_namespace))
    return sorted(others)


UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"  # what the rmw reports for an endpoint whose node is not discovered yet


def publisher_name(node_name: str, namespace: str) -> str:
    """``/ns/name`` of a publisher's node, or a readable stand-in while the graph has not named it yet.

    Right after start-up DDS may know a publisher before the node that owns it: the rmw then says
    ``_NODE_NAME_UNKNOWN_`` (namespace ``_NODE_NAMESPACE_UNKNOWN_``), which must not reach a user as a name.
    """
    if node_name == UNKNOWN_NODE or not node_name:
        return "a node not yet named by discovery (ros2 node list / ctr node-list shows it within a second)"
    return f"{namespace.rstrip('/')}/{node_name}"


def publisher_node_names(node, topic: str) -> list[str]:
    """Fully qualified names of the nodes other than ``node`` that publish ``topic``, each once; a
    publisher whose node discovery has not named yet is left out (it is named a moment later)."""
    infos = node.get_publishers_info_by_topic(node.resolve_topic_name(topic))
    names = {publisher_name(i.node_name, i.node_namespace) for i in infos if i.node_name and i.node_name != UNKNOWN_NODE}
    return sorted(names - {node.get_fully_qualified_name()})


def publishers_problem(node, topics: Iterable[str], allowed: int = 0) -> str:
    """A message naming each of ``topics`` that has more than ``allowed`` publishers besides ``node``'s
    own (with their node names), or "" when none has."""
    problems = []
    for topic in topics:
        others = other_publishers(node, topic)
        if len(others) > allowed:
            problems.append(f"{node.resolve_topic_name(topic)}: {len(others)} publishers ({', '.join(others)})")
    return "; ".join(problems)


def same_name_count(node) -> int:
    """How many nodes on the graph have ``node``'s name and namespace (``node`` included)."""
    me = (node.get_name(), node.get_namespace())
    return sum(1 for entry in node.get_node_names_and_namespaces() if tuple(entry) == me)


class DuplicateWatch:
    """A robot driver's check, once per ``period_s`` on the steady clock: a warning (and
    :attr:`problem`) while another node publishes one of ``topics`` or shares the node's name.

    The driver cannot know which of two is "the" robot, so it reports and keeps running; the
    controller (policy_node) refuses to act on a state topic with two publishers."""

    def __init__(self, node, topics: Iterable[str], period_s: float = 1.0):
        from rclpy.clock import Clock, ClockType

        self._node, self._topics = node, tuple(topics)
        self.problem = ""
        self.checks = 0
        node.create_timer(period_s, self.check, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def check(self) -> str:
        node = self._node
        problems = []
        count = same_name_count(node)
        if count > 1:
            problems.append(f"{count} nodes named {node.get_fully_qualified_name()} on this graph (their services and "
                            "parameters are shared)")
        others = publishers_problem(node, self._topics)
        if others:
            problems.append(f"another node publishes this robot's state: {others}")
        problem = "; ".join(problems)
        if problem and problem != self.problem:
            node.get_logger().error(f"{problem}: two drivers of one robot name? give each robot its own namespace "
                                    "(policy_node refuses goals while two publishers' states interleave; a driver killed "
                                    "less than a DDS lease ago, about 20 s, is still listed here)")
        elif problem:
            node.get_logger().error(problem, throttle_duration_sec=10.0)
        self.problem = problem
        self.checks += 1
        self.checked_s = time.monotonic()
        return problem
