"""The request queues of this project's services and of its callers (issue #34).

A DDS service is a request topic and a response topic. With rclpy's default (keep-last 10) a burst
of requests that arrives faster than the server takes them overwrites the oldest unread ones, and
neither side is told: the caller waits for an answer that never comes.

* **Servers keep all** (:func:`request_qos` ``(0)``, the default of sim_node's and task_node's
  services, ``service_queue_depth`` 0). The server's reader keeps every request it has accepted; when
  its history is full (Fast DDS's resource limit, 5000 samples) it stops acknowledging, so the
  caller's reliable writer holds the rest and sends them again: no request is dropped by the
  server, a burst is answered more slowly (docs/faults.md, section 4). Within one process this
  holds with the nodes' Fast DDS profile (:mod:`ctr_sim.ros_common.dds_defaults`: intra-process
  delivery, which has no such flow control, off).
* **Callers keep the last** :data:`CALLER_DEPTH` (:data:`caller_qos`, GraphClient's and the ``ctr``
  CLI's): deep enough for any burst they make, and a keep-last reader never pushes back on the
  server. A call beyond it would be lost in the caller's own queue, and its time limit ends it with
  an error the caller sees.
* **A keep-all caller** pushes back: its send fails (``failed to send request: cannot publish
  data``) while the server is that far behind, and when it does not read its answers as fast as they
  come, the server's answer to it blocks (Fast DDS's blocking time, 100 ms) and then fails. Such an
  answer is lost and logged (:func:`serve`), the node keeps running; a Python caller whose sends
  block its own executor is such a caller (measured: docs/faults.md).
* **Action servers** (policy_node's ``reach_goal`` and ``follow_path``) keep all goal, result and
  cancel requests too (``action_queue_depth`` 0), through :class:`GuardedActionServer`.
"""

from __future__ import annotations

import functools

from rclpy.action import ActionServer
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

KEEP_ALL = 0  # ``service_queue_depth`` value (and :func:`request_qos` argument) for a keep-all queue
CALLER_DEPTH = 10_000


def request_qos(depth: int = KEEP_ALL) -> QoSProfile:
    """A service's QoS: keep-all reliable for ``depth`` 0, keep-last ``depth`` otherwise."""
    if depth == KEEP_ALL:
        return QoSProfile(history=HistoryPolicy.KEEP_ALL, reliability=ReliabilityPolicy.RELIABLE)
    if depth < 0:
        raise ValueError(f"service_queue_depth: must be 0 (keep all) or a depth >= 1, got {depth}")
    return QoSProfile(depth=int(depth), reliability=ReliabilityPolicy.RELIABLE)


caller_qos = request_qos(CALLER_DEPTH)  # a client's QoS (requests and answers): see the module docstring


def serve(node, srv_type, name: str, callback, qos: QoSProfile, **kwargs):
    """``node.create_service`` whose answers never stop the node: an answer DDS refuses (a keep-all
    caller that does not read its answers) is lost, counted in ``service.answers_lost`` and logged."""
    service = node.create_service(srv_type, name, callback, qos_profile=qos, **kwargs)
    send = service.send_response
    service.answers_lost = 0

    @functools.wraps(send)
    def send_response(response, header):
        try:
            send(response, header)
        except Exception as exc:  # rclpy's RCLError "failed to send response: cannot publish data"
            service.answers_lost += 1
            node.get_logger().error(f"{name}: an answer was lost ({service.answers_lost} so far; a caller does not read its "
                                    f"answers): {exc}", throttle_duration_sec=5.0)

    service.send_response = send_response  # the executor calls the instance's send_response
    return service


class GuardedActionServer(ActionServer):
    """rclpy's ActionServer, whose answers never stop the node either (for keep-all request queues).

    rclpy (Jazzy) itself catches a goal, cancel or result answer that DDS refuses and logs it, except
    the answer to a result request for a goal it does not know (a goal whose result has expired);
    that one would raise out of the executor. It is caught here, counted in ``answers_lost`` and logged."""

    answers_lost = 0

    async def _execute_get_result_request(self, request_header_and_message):
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        try:
            await super()._execute_get_result_request(request_header_and_message)
        except _rclpy.RCLError as exc:
            self.answers_lost += 1
            self._logger.error(f"an answer to a result request was lost ({self.answers_lost} so far): {exc}",
                               throttle_duration_sec=5.0)
