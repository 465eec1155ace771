"""Does the robot driver say it has the tubes policy_node drives? (issue #34, class 2, same tube count)

A robot with the tube count of policy_node's but other tubes (sim_node on a 3-tube YAML set under a
policy_node on paper3) sends states that read as valid, so the policy drove a robot it was not
trained for without a word. A state carries no tube parameters, but sim_node, and any driver that
keeps its convention, has a ``tubes`` parameter (a preset name or a tube file). Every
``CHECK_PERIOD_S``, :class:`DriverTubes` asks each publisher of the state topic for it over that
node's parameter service (asynchronously; an unanswered question is asked again after
``ANSWER_S``), resolves it and compares its geometry (lengths, curvatures, straight lengths; names
and diameters aside) with policy_node's tube set. A mismatch names both sides and is the node's reason not to drive
(:class:`ctr_policy.nodes.robot_match.RobotMatch`) until the driver answers with matching tubes or
leaves the graph. A driver without the parameter (a hardware driver), or whose tube file cannot be
read here, is reported once in the log and not refused: the tube-count check on the state itself
(:class:`~ctr_policy.nodes.robot_match.RobotMatch`) still holds for it.
"""

from __future__ import annotations

import time
from functools import partial

from ctr_sim.core.tubes import TubeSet, TubeSetError, resolve_tubes
from ctr_sim.ros_common.graph_checks import publisher_node_names

PARAMETER = "tubes"


def tube_summary(tubes: TubeSet) -> str:
    """``n tubes: lengths (mm) / curvatures (1/m)``, innermost first: enough to see where two sets differ."""
    rows = tubes.to_dict()["tubes"]
    lengths = ", ".join(f"{row['length_m'] * 1e3:.1f}" for row in rows)
    curvatures = ", ".join(f"{row['curvature_per_m']:.2f}" for row in rows)
    return f"{tubes.n_tubes} tubes, lengths {lengths} mm, curvatures {curvatures} 1/m"


def tube_geometry(tubes: TubeSet) -> list[dict]:
    """What two robots must share for one policy: :meth:`TubeSet.kinematic_dict` without the tube names."""
    return [{k: v for k, v in row.items() if k != "name"} for row in tubes.kinematic_dict()["tubes"]]


class DriverTubes:
    """See the module docstring. ``topic``: the state topic whose publishers are the drivers; ``side``:
    how the node's own side is named in messages (e.g. "policy_node tubes:=paper3 (policy ...)")."""

    CHECK_PERIOD_S = 1.0
    ANSWER_S = 5.0

    def __init__(self, node, topic: str, tubes: TubeSet, side: str):
        from rcl_interfaces.srv import GetParameters

        self._node, self._topic, self.tubes, self.side = node, topic, tubes, side
        self._srv = GetParameters
        self._clients: dict[str, object] = {}
        self._asked_s: dict[str, float] = {}  # driver -> when the question in flight was sent
        self._mismatches: dict[str, str] = {}  # driver -> the mismatch it answered with
        self._noted: set[tuple[str, str]] = set()  # (driver, note) already logged
        self.answers = 0
        self._timer = node.create_timer(self.CHECK_PERIOD_S, self.check)

    @property
    def problem(self) -> str:
        """The mismatch of a driver on the graph ("" when every driver that told its tubes matches)."""
        return next((self._mismatches[name] for name in sorted(self._mismatches)), "")

    def check(self) -> None:
        """Ask every driver on the graph that has no question in flight (see the module docstring)."""
        drivers = set(publisher_node_names(self._node, self._topic))
        for name in set(self._clients) - drivers:  # left the graph: forget it and its answer
            self._node.destroy_client(self._clients.pop(name))
            self._asked_s.pop(name, None)
            self._mismatches.pop(name, None)
        now = time.monotonic()
        for name in sorted(drivers):
            if now - self._asked_s.get(name, -float("inf")) < self.ANSWER_S:
                continue
            client = self._clients.get(name)
            if client is None:
                client = self._clients[name] = self._node.create_client(self._srv, f"{name}/get_parameters")
            if not client.service_is_ready():
                continue
            self._asked_s[name] = now
            client.call_async(self._srv.Request(names=[PARAMETER])).add_done_callback(partial(self._on_answer, name))

    def _on_answer(self, name: str, future) -> None:
        from rcl_interfaces.msg import ParameterType

        self._asked_s.pop(name, None)
        if name not in self._clients or future.cancelled() or future.exception() is not None:
            return
        self.answers += 1
        values = future.result().values
        if not values or values[0].type != ParameterType.PARAMETER_STRING:
            self._note(name, f"robot driver {name} has no string parameter '{PARAMETER}': its tube set is not checked "
                             "(only its tube count, on the state)")
            self._mismatches.pop(name, None)
            return
        spec = values[0].string_value
        try:
            theirs = resolve_tubes(spec)
        except TubeSetError as exc:
            self._note(name, f"robot driver {name} {PARAMETER}:={spec!r} cannot be read here, so its tube set is not checked: {exc}")
            self._mismatches.pop(name, None)
            return
        if tube_geometry(theirs) == tube_geometry(self.tubes):
            if self._mismatches.pop(name, None):
                self._node.get_logger().info(f"robot driver {name} now has policy_node's tubes ({PARAMETER}:={spec})")
            return
        text = (f"robot / policy mismatch: robot driver {name} has {PARAMETER}:={spec} ({tube_summary(theirs)}), "
                f"{self.side} drives other tubes ({tube_summary(self.tubes)}); start policy_node with the robot's tube set "
                "(parameter 'tubes' and its policy)")
        if self._mismatches.get(name) != text:
            self._node.get_logger().error(text)
        self._mismatches[name] = text

    def _note(self, name: str, note: str) -> None:
        if (name, note) not in self._noted:
            self._noted.add((name, note))
            self._node.get_logger().info(note)
