"""One controller at a time on ``joint_delta``: who else publishes there (from the ROS graph).

Every increment on ``joint_delta`` moves the robot (sim_node applies each message once), so two
controllers publishing there at once would both drive it: the training data of the trainer would
be corrupted and neither goal would be reached. A controller calls :func:`joint_delta_conflict`
before each goal (policy_node) or episode (trainer_node) and refuses while it returns a message.
The check uses the graph (``get_publishers_info_by_topic``), so it also sees publishers of other
processes and of ``ros2 topic pub``; a publisher that appeared less than a discovery round-trip
ago may still be missed.
"""

from __future__ import annotations

COMMAND_TOPIC = "joint_delta"


def other_publishers(node, topic: str = COMMAND_TOPIC) -> list[str]:
    """Fully qualified names of the nodes other than ``node`` with a publisher on ``topic``.

    ``node``'s own publishers are discounted one per publisher it created on the topic, so two
    nodes of the same name (two policy_node processes) still see each other.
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


def joint_delta_conflict(node, topic: str = COMMAND_TOPIC) -> str:
    """A refusal message naming the other publishers of ``topic``, or "" when ``node`` may drive it."""
    others = other_publishers(node, topic)
    if not others:
        return ""
    name = node.resolve_topic_name(topic)
    return (f"{name}: already driven by {', '.join(others)}; refusing to publish there too (two controllers "
            f"would fight over the robot). Stop the other controller, or run this one on another robot namespace")
