"""Is the robot on the state topics the one policy_node was started for, and the only one?

Two faults made policy_node drive a robot it did not match, with no word of why:

* a robot of another tube count (sim_node on paper4, policy_node on paper2): the joints were read by
  name, so the 4-tube state was taken as a 2-tube one, and the goal ended "timed out after 16
  commands" (sim_node rejected every 2-entry command); the reverse ended "no fresh robot state";
* two drivers publishing the state (two sim_nodes of one name): their states were mixed and the goal
  "succeeded" while the commanded robot was 44 mm away.

:class:`RobotMatch` holds the current reason not to drive, naming both sides: a state that names
the joints of another tube count (:class:`ctr_sim.ros_conversions.JointSetMismatch`, or a RobotState
with another number of entries), and a state topic with more than one publisher (from the graph,
:func:`ctr_sim.graph_checks.publishers_problem`, looked up at most every ``GRAPH_CHECK_PERIOD_S``).
policy_node refuses goals while :meth:`problem` is not empty and aborts the active one with it.
A state of the right tube count clears the mismatch (the right robot came back).
"""

from __future__ import annotations

import time

from ctr_sim.graph_checks import publishers_problem


class RobotMatch:
    """See the module docstring. ``topics``: the state topics the node reads; ``side``: how the
    node's own side is named in messages (e.g. "policy_node tubes:=paper2 (2 tubes)")."""

    GRAPH_CHECK_PERIOD_S = 0.5

    def __init__(self, node, topics, n_tubes: int, side: str):
        self._node, self._topics, self.n_tubes, self.side = node, tuple(topics), n_tubes, side
        self.mismatch = ""
        self.mismatches = 0
        self._graph_problem = ""
        self._graph_checked_s = -float("inf")

    def on_state_tubes(self, topic: str, state_tubes: int, detail: str = "") -> str:
        """A state of ``state_tubes`` tubes arrived on ``topic``: "" when it matches, else the mismatch
        (kept until a matching state arrives)."""
        if state_tubes == self.n_tubes:
            self.mismatch = ""
            return ""
        self.mismatches += 1
        self.mismatch = (f"robot / policy mismatch: {topic} is the state of a {state_tubes}-tube robot, "
                         f"{self.side} drives {self.n_tubes} tubes{f' ({detail})' if detail else ''}; "
                         "start policy_node with the robot's tube set (parameter 'tubes' and its policy)")
        return self.mismatch

    def graph_problem(self, now_s: float | None = None) -> str:
        """Another publisher of a state topic (from the graph, cached for GRAPH_CHECK_PERIOD_S)."""
        now_s = time.monotonic() if now_s is None else now_s
        if now_s - self._graph_checked_s >= self.GRAPH_CHECK_PERIOD_S:
            self._graph_checked_s = now_s
            found = publishers_problem(self._node, self._topics, allowed=1)
            self._graph_problem = (f"two robot state publishers: {found}: the states of two robots (or two drivers "
                                   "of one name) would be mixed; stop one, or give each robot its own namespace") if found else ""
        return self._graph_problem

    def problem(self, now_s: float | None = None) -> str:
        """Why the node must not drive now ("" when it may)."""
        return self.mismatch or self.graph_problem(now_s)
