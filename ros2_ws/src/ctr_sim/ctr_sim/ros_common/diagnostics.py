"""Health on ``/diagnostics``: one diagnostic_msgs/DiagnosticArray per node per second.

What ``diagnostic_updater`` does in C++ and Python (it has no wheel here): each node builds one
DiagnosticStatus a second from a ``collect()`` callback, named after the node's fully qualified
name (``/robot1/sim_node``), ``hardware_id`` its frame prefix or namespace, with key/value pairs
(rates achieved, counters, the controller, the policy file, ...). Level WARN when ``collect`` says
so (a stale state, refusals in the last second, a missed rate), ERROR never from here. The timer
runs on the steady clock, so health still goes out under ``use_sim_time`` without ``/clock``.
``rqt_robot_monitor``, Foxglove's diagnostics panels and ``ctr echo /diagnostics`` read it.

:class:`RateMeter` counts events (state publications, commands) and reports their rate over the
last report period; :class:`CounterDelta` how much a counter grew since the last report.
"""

from __future__ import annotations

import time
from typing import Callable

OK, WARN, ERROR, STALE = 0, 1, 2, 3  # diagnostic_msgs/DiagnosticStatus levels
PERIOD_S = 1.0


class RateMeter:
    """Events counted between two :meth:`rate_hz` calls, as a rate over the time between them (Hz).

    ``periods``: how many rates it has reported. The first window starts at construction, so it
    holds the node's start-up (imports, the other nodes of a process) and is not a rate to warn on.
    """

    def __init__(self, clock=time.monotonic):
        self._clock = clock
        self.count = 0
        self.periods = 0
        self._since, self._since_count = clock(), 0

    def tick(self, n: int = 1) -> None:
        self.count += n

    def rate_hz(self) -> float:
        now = self._clock()
        elapsed = now - self._since
        rate = (self.count - self._since_count) / elapsed if elapsed > 0 else 0.0
        self._since, self._since_count = now, self.count
        self.periods += 1
        return rate


class CounterDelta:
    """How much a counter grew since the previous call (for "refusals in the last second")."""

    def __init__(self):
        self._last: dict[str, int] = {}

    def __call__(self, name: str, value: int) -> int:
        grown = value - self._last.get(name, value)
        self._last[name] = value
        return grown


def _text(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


class NodeDiagnostics:
    """Publishes ``collect()`` (level, message, {key: value}) as ``node``'s status on /diagnostics every second."""

    def __init__(self, node, collect: Callable[[], tuple[int, str, dict]], hardware_id: str = "", period_s: float = PERIOD_S):
        from diagnostic_msgs.msg import DiagnosticArray
        from rclpy.clock import Clock, ClockType
        from rclpy.qos import QoSProfile

        self.node, self.collect = node, collect
        self.hardware_id = hardware_id or node.get_namespace()
        self.published = 0
        self._pub = node.create_publisher(DiagnosticArray, "/diagnostics", QoSProfile(depth=10))
        self._timer = node.create_timer(period_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def status(self):
        """The DiagnosticStatus of this moment (``collect()`` in message form)."""
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

        level, message, values = self.collect()
        return DiagnosticStatus(level=bytes([int(level)]), name=self.node.get_fully_qualified_name(), message=message,
                                hardware_id=self.hardware_id, values=[KeyValue(key=k, value=_text(v)) for k, v in values.items()])

    def publish(self) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        msg = DiagnosticArray(status=[self.status()])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self._pub.publish(msg)
        self.published += 1
