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

from ctr_sim.ros_common import graph_checks
from ctr_sim.ros_common.graph_checks import UNKNOWN_NODE, publisher_name  # noqa: F401 - the names of publishers, re-exported

COMMAND_TOPIC = "joint_delta"


def other_publishers(node, topic: str = COMMAND_TOPIC) -> list[str]:
    """The other publishers of ``topic`` (:func:`ctr_sim.ros_common.graph_checks.other_publishers`, the one home of the graph query)."""
    return graph_checks.other_publishers(node, topic)


def joint_delta_conflict(node, topic: str = COMMAND_TOPIC) -> str:
    """A refusal message naming the other publishers of ``topic``, or "" when ``node`` may drive it."""
    others = other_publishers(node, topic)
    if not others:
        return ""
    name = node.resolve_topic_name(topic)
    return (f"{name}: already driven by {', '.join(others)}; refusing to publish there too (two controllers "
            f"would fight over the robot). Stop the other controller, or run this one on another robot namespace")
