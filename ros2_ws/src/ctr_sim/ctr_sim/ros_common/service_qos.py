"""The request queues of this project's services and action servers, and of its clients (issue #34).

A DDS service is a request topic and a response topic. With rclpy's default (keep-last 10) a burst
of requests that arrives faster than the server takes them overwrites the oldest unread ones, and
neither side is told: the caller waits for an answer that never comes. With **keep-all**
(:func:`request_qos` ``(0)``, the default of every server here) the server's reader keeps every
request it has accepted, and when its history is full (Fast DDS's resource limits) it stops
acknowledging, so the reliable writer of the client holds the rest and sends them again: nothing is
dropped by the server. A client that is itself keep-all then blocks in its send while the server
is that far behind, and after Fast DDS's blocking time its send fails with ``RCLError: failed to
send request: cannot publish data``: the explicit rejection of a request beyond the bound, seen by
the caller. A keep-last client shorter than its own burst still loses its oldest requests or
answers in its own queues (its choice; :class:`ctr_policy.nodes.graph_client.GraphClient` and the
``ctr`` CLI use keep-all). Measured in docs/faults.md (section 4).
"""

from __future__ import annotations

from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

KEEP_ALL = 0  # ``service_queue_depth`` value (and :func:`request_qos` argument) for a keep-all queue


def request_qos(depth: int = KEEP_ALL) -> QoSProfile:
    """A service's (or a client's) QoS: keep-all reliable for ``depth`` 0, keep-last ``depth`` otherwise."""
    if depth == KEEP_ALL:
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    if depth < 0:
        raise ValueError(f"service_queue_depth: must be 0 (keep all) or a depth >= 1, got {depth}")
    return QoSProfile(depth=int(depth), reliability=ReliabilityPolicy.RELIABLE)
