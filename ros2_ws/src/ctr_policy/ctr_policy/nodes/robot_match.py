"""Is the robot on the state topics the one policy_node was started for, and the only one?

Two faults made policy_node drive a robot it did not match, with no word of why:

* a robot of another tube count (sim_node on paper4, policy_node on paper2): the joints were read by
  name, so the 4-tube state was taken as a 2-tube one, and the goal ended "timed out after 16
  commands" (sim_node rejected every 2-entry command); the reverse ended "no fresh robot state";
* two drivers publishing the state (two sim_nodes of one name): their states were mixed and the goal
  "succeeded" while the commanded robot was 44 mm away.

:class:`RobotMatch` holds the current reason not to drive, naming both sides: a state that names
the joints of another tube count (:class:`ctr_sim.ros_common.ros_conversions.JointSetMismatch`, or a RobotState
with another number of entries), and valid states of two publishers on one topic. The latter is
seen in the stream itself: each DDS writer numbers its messages, so the publication sequence numbers
of one publisher only grow, while two publishers' numbers interleave and step back again and again
(``INTERLEAVE_BACKSTEPS`` times within ``INTERLEAVE_WINDOW_S``). The graph alone cannot decide it: a
driver killed with SIGKILL stays listed until its DDS lease ends (about 20 s), and a restarted
sim_node must be driven at once (one step back, then growing again, is a restart, not a second
robot). The graph's publisher list (:func:`ctr_sim.ros_common.graph_checks.publishers_problem`, looked up at
most every ``GRAPH_CHECK_PERIOD_S``) names the publishers in the message. policy_node refuses goals
while :meth:`problem` is not empty and aborts the active one with it. A state of the right tube
count clears the mismatch (the right robot came back); the interleaving clears
``INTERLEAVE_HOLD_S`` after it stops.

A robot of the same tube count with other tubes is found by asking the driver for its ``tubes``
parameter (:class:`ctr_policy.nodes.driver_tubes.DriverTubes`, when ``tubes`` is given).

rclpy's EventsExecutor (``executor:=events``) cannot pass message info to a callback (it fails with
"SystemError: null argument to internal routine"), so there (``sequence_numbers=False``) the graph
decides alone: the safe side, at the price of refusing goals for up to a lease after a driver was
killed and restarted (docs/faults.md).
"""

from __future__ import annotations

import time
from collections import deque

from ctr_sim.ros_common.graph_checks import publishers_problem


class RobotMatch:
    """See the module docstring. ``topics``: the state topics the node reads; ``side``: how the
    node's own side is named in messages (e.g. "policy_node tubes:=paper2 (2 tubes)")."""

    GRAPH_CHECK_PERIOD_S = 0.5
    INTERLEAVE_WINDOW_S = 1.0
    INTERLEAVE_BACKSTEPS = 3
    INTERLEAVE_HOLD_S = 2.0

    def __init__(self, node, topics, n_tubes: int, side: str, sequence_numbers: bool = True, tubes=None):
        self._node, self._topics, self.n_tubes, self.side = node, tuple(topics), n_tubes, side
        self.driver_tubes = None
        if tubes is not None:  # a ctr_sim.core.tubes.TubeSet: the driver of the first state topic is asked for its own
            from ctr_policy.nodes.driver_tubes import DriverTubes

            self.driver_tubes = DriverTubes(node, self._topics[0], tubes, side)
        self.sequence_numbers = sequence_numbers
        self.mismatch = ""
        self.mismatches = 0
        self._graph_problem = ""
        self._graph_checked_s = -float("inf")
        self._last_sequence: dict[str, int] = {}
        self._backsteps: dict[str, deque] = {}
        self._interleaved: tuple[float, str] = (-float("inf"), "")  # (when, topic) of the last interleaving seen

    def on_sequence(self, topic: str, info, now_s: float) -> None:
        """A valid state on ``topic`` with rclpy's message ``info`` (its publication sequence number)."""
        sequence = info.get("publication_sequence_number") if info else None
        if not sequence:
            return
        last = self._last_sequence.get(topic)
        self._last_sequence[topic] = sequence
        if last is None or sequence > last:
            return
        steps = self._backsteps.setdefault(topic, deque(maxlen=self.INTERLEAVE_BACKSTEPS))
        steps.append(now_s)
        if len(steps) == self.INTERLEAVE_BACKSTEPS and now_s - steps[0] <= self.INTERLEAVE_WINDOW_S:
            self._interleaved = (now_s, topic)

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
        """The state topics with more than one publisher in the graph, with their names (cached for
        GRAPH_CHECK_PERIOD_S); a killed driver is listed until its lease ends."""
        now_s = time.monotonic() if now_s is None else now_s
        if now_s - self._graph_checked_s >= self.GRAPH_CHECK_PERIOD_S:
            self._graph_checked_s = now_s
            self._graph_problem = publishers_problem(self._node, self._topics, allowed=1)
        return self._graph_problem

    def duplicate_problem(self, now_s: float | None = None) -> str:
        """Two publishers' states interleave on a state topic (within INTERLEAVE_HOLD_S): the refusal."""
        now_s = time.monotonic() if now_s is None else now_s
        if not self.sequence_numbers:  # no message info (EventsExecutor): the graph decides
            graph = self.graph_problem(now_s)
            return (f"two robot state publishers: {graph}: the states of two robots (or two drivers of one name) would be "
                    "mixed; stop one, or give each robot its own namespace") if graph else ""
        when, topic = self._interleaved
        if now_s - when > self.INTERLEAVE_HOLD_S:
            return ""
        graph = self.graph_problem(now_s)
        return (f"two robot state publishers: the states on {self._node.resolve_topic_name(topic)} come from two publishers "
                f"(their sequence numbers interleave){f'; graph: {graph}' if graph else ''}: the states of two robots (or "
                "two drivers of one name) would be mixed; stop one, or give each robot its own namespace")

    def problem(self, now_s: float | None = None) -> str:
        """Why the node must not drive now ("" when it may)."""
        return self.mismatch or (self.driver_tubes.problem if self.driver_tubes else "") or self.duplicate_problem(now_s)
