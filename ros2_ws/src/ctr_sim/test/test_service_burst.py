"""Issue #34, class 4: a burst of service requests is queued and answered, not dropped.

Before, sim_node's services had rclpy's default request queue (keep-last 10): 2000 ``sample_goal``
and 500 ``reset_robot`` calls sent at once got 461 answers, the rest were lost without a word. Here
the whole burst is written before sim_node takes a single request (one executor, not spun while
sending), the worst case for the queue: every request must still be in it. The bound is the
read-only parameter ``service_queue_depth`` (docs/faults.md); the process-to-process figure is
benchmarks/service_burst.py.
"""

from __future__ import annotations

import time

import pytest

pytest.importorskip("rclpy")

pytestmark = pytest.mark.timeout(120)


def _burst(context, sample_goal: int, reset: int, **sim_parameters) -> tuple[int, int]:
    from ctr_interfaces.srv import ResetRobot, SampleGoal
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import QoSProfile

    from ctr_sim.driver.sim_node import SimNode
    from ctr_sim.testing import spin_until

    sim = SimNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in sim_parameters.items()])
    client = Node("burst_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    for node in (sim, client):
        executor.add_node(node)
    try:
        deep = QoSProfile(depth=sample_goal + reset + 10)  # every answer fits on the caller's side: the server's queue is tested
        calls = [(client.create_client(SampleGoal, "sample_goal", qos_profile=deep), SampleGoal.Request(), sample_goal),
                 (client.create_client(ResetRobot, "reset_robot", qos_profile=deep), ResetRobot.Request(), reset)]
        assert spin_until(executor, lambda: all(c.service_is_ready() for c, _, _ in calls), 20.0)
        futures = [c.call_async(request) for c, request, n in calls for _ in range(n)]
        # every request is in sim_node's queue before it takes one; then spin until all are answered
        # or nothing more comes
        answered, quiet_since = 0, None
        while answered < len(futures):
            executor.spin_once(timeout_sec=0.05)
            now_answered = sum(f.done() for f in futures)
            if now_answered != answered:
                answered, quiet_since = now_answered, time.monotonic()
            elif quiet_since is None:
                quiet_since = time.monotonic()
            elif time.monotonic() - quiet_since > 3.0:
                break  # no answer for 3 s: the rest were dropped
        assert all(f.result().success for f in futures if f.done())
        return answered, len(futures)
    finally:
        executor.shutdown()
        sim.destroy_node()
        client.destroy_node()


def test_a_burst_of_1000_calls_is_answered_in_full(ros_context):
    """(The issue's 2500 at once, process to process: benchmarks/service_burst.py, docs/faults.md.)"""
    answered, sent = _burst(ros_context, 800, 200)
    assert answered == sent == 1000


def test_beyond_service_queue_depth_requests_are_lost_the_documented_bound(ros_context):
    """The old queue (10) loses almost the whole burst: what the parameter bounds, and why the default is deep."""
    answered, sent = _burst(ros_context, 200, 50, service_queue_depth=10)
    assert answered <= 2 * 10 + 5 < sent, answered
