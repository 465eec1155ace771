"""Issue #34, class 4: a burst of service requests is answered, or refused to the caller, never dropped.

Before, sim_node's services had rclpy's default request queue (keep-last 10): 2000 ``sample_goal``
and 500 ``reset_robot`` calls sent at once got 461 answers, the rest were lost without a word; a
keep-last queue of 5000 (the next default) lost what went beyond it. Now the queues keep all
(``service_queue_depth`` 0, :mod:`ctr_sim.ros_common.service_qos`). Here the whole burst is written
before sim_node takes a single request (one executor, not spun while sending), the worst case for
the queue. docs/faults.md; the process-to-process figure is benchmarks/service_burst.py.
"""

from __future__ import annotations

import time

import pytest

pytest.importorskip("rclpy")

pytestmark = pytest.mark.timeout(120)


def _burst(context, sample_goal: int, reset: int, quiet_s: float = 3.0, **sim_parameters) -> tuple[int, int]:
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
            elif time.monotonic() - quiet_since > quiet_s:
                break  # no answer for quiet_s: the rest were dropped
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


def test_a_keep_last_queue_loses_what_goes_beyond_it_the_documented_bound(ros_context):
    """service_queue_depth N > 0 is keep-last N: the old queue (10) loses almost the whole burst, without a word."""
    answered, sent = _burst(ros_context, 200, 50, service_queue_depth=10)
    assert answered <= 2 * 10 + 5 < sent, answered


@pytest.mark.timeout(240)
def test_across_processes_a_burst_of_8000_beyond_the_old_keep_last_5000_is_answered_in_full(domain_id):
    """sim_node as a process (its services keep all), a caller with GraphClient's QoS (deep keep-last)
    bursting 8000 requests while its executor spins: every call is answered. With the 2026-12-24 queue
    (``service_queue_depth:=5000``, keep-last) 5418 of 8000 were, and the rest were lost without a word.
    (Within one process, see the test below.)"""
    import subprocess
    import sys
    import threading

    import rclpy
    from ctr_interfaces.srv import SampleGoal
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from ctr_sim.ros_common.service_qos import caller_qos
    from ctr_sim.testing import python_env, ros_env, stop_processes, wait_until

    env = ros_env(int(domain_id))
    env["PYTHONPATH"] = python_env()["PYTHONPATH"]
    sim = subprocess.Popen([sys.executable, "-c", "from ctr_sim.driver.sim_node import main; main()"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    context = rclpy.Context()
    rclpy.init(context=context, domain_id=int(domain_id))
    client = Node("burst_caller", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(client)
    caller = client.create_client(SampleGoal, "sample_goal", qos_profile=caller_qos)
    stop = threading.Event()

    def spin():
        while not stop.is_set():
            executor.spin_once(timeout_sec=0.02)

    spinner = threading.Thread(target=spin, daemon=True)
    try:
        wait_until(caller.service_is_ready, 60.0, "sim_node's sample_goal", [sim], interval_s=0.05)
        spinner.start()
        futures = [caller.call_async(SampleGoal.Request()) for _ in range(8000)]
        wait_until(lambda: all(f.done() for f in futures), 150.0, lambda: f"{sum(f.done() for f in futures)} of 8000 answered",
                   [sim], interval_s=0.1)
        assert all(f.result().success for f in futures)
    finally:
        stop.set()
        if spinner.is_alive():
            spinner.join(5.0)
        executor.shutdown()
        client.destroy_node()
        context.try_shutdown()
        stop_processes(sim)


def test_within_one_process_a_burst_beyond_the_keep_all_history_is_answered_in_full(ros_context):
    """A keep-all server and its caller in one process (one DDS participant), 6000 requests written before
    the server takes one: beyond Fast DDS's 5000-sample history. With Fast DDS's intra-process delivery
    (its default) the rest were lost without a word (6400 of 7000 answered to sim_node); the nodes' Fast
    DDS profile turns it off (ctr_sim.ros_common.dds_defaults, applied by the test plugin as by every
    node executable), and every request is answered."""
    import os

    from ctr_interfaces.srv import ResetRobot
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    from ctr_sim.ros_common.dds_defaults import PROFILE_FILE
    from ctr_sim.ros_common.service_qos import caller_qos, request_qos, serve
    from ctr_sim.testing import spin_until

    assert os.environ.get("FASTRTPS_DEFAULT_PROFILES_FILE") == str(PROFILE_FILE)  # what this test is about
    server, caller_node = Node("bare_server", context=ros_context), Node("bare_caller", context=ros_context)

    def answer(request, response):
        response.success = True
        return response

    serve(server, ResetRobot, "bare_reset", answer, request_qos(0))
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (server, caller_node):
        executor.add_node(node)
    try:
        caller = caller_node.create_client(ResetRobot, "bare_reset", qos_profile=caller_qos)
        assert spin_until(executor, caller.service_is_ready, 20.0)
        done = []
        for _ in range(6000):
            caller.call_async(ResetRobot.Request()).add_done_callback(done.append)
        answered, quiet_since = 0, time.monotonic()
        while answered < 6000 and time.monotonic() - quiet_since < 5.0:
            executor.spin_once(timeout_sec=0.05)
            if len(done) != answered:
                answered, quiet_since = len(done), time.monotonic()
        assert answered == 6000, f"{answered} of 6000 answered, then none for 5 s"
    finally:
        executor.shutdown()
        server.destroy_node()
        caller_node.destroy_node()


def test_an_answer_dds_refuses_is_counted_and_logged_and_the_service_keeps_serving(ros_context):
    """ctr_sim.ros_common.service_qos.serve: an answer whose send fails (for a keep-all caller that does not
    read its answers, DDS's "cannot publish data") is lost, counted and logged; it does not stop the node."""
    from ctr_interfaces.srv import SampleGoal

    from ctr_sim.driver.sim_node import SimNode
    from ctr_sim.testing import spin_until
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    sim = SimNode(context=ros_context)
    client = Node("after_loss", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    for node in (sim, client):
        executor.add_node(node)
    try:
        (service,) = [s for s in sim.services if s.srv_name.rsplit("/", 1)[-1] == "sample_goal"]
        service.send_response(SampleGoal.Response(), None)  # rclpy refuses to send it (no request header)
        assert service.answers_lost == 1
        caller = client.create_client(SampleGoal, "sample_goal")
        assert spin_until(executor, caller.service_is_ready, 10.0)
        future = caller.call_async(SampleGoal.Request())
        assert spin_until(executor, future.done, 10.0) and future.result().success
    finally:
        executor.shutdown()
        sim.destroy_node()
        client.destroy_node()


def test_an_action_result_answer_dds_refuses_is_counted_and_logged_not_raised(ros_context):
    """service_qos.GuardedActionServer: rclpy raises out of the executor when its answer to a result request
    for an unknown goal cannot be sent (here: no request header); the guard counts and logs it instead."""
    import asyncio

    from ctr_interfaces.action import ReachGoal
    from rclpy.action import ActionServer
    from rclpy.node import Node

    from ctr_sim.ros_common.service_qos import GuardedActionServer, request_qos

    node = Node("action_guard", context=ros_context)
    try:
        qos = {f"{kind}_service_qos_profile": request_qos(0) for kind in ("goal", "result", "cancel")}
        request = (None, ReachGoal.Impl.GetResultService.Request())  # an unknown goal, an answer rcl refuses to send
        plain = ActionServer(node, ReachGoal, "plain", execute_callback=lambda handle: ReachGoal.Result(), **qos)
        with pytest.raises(Exception, match="result response"):
            asyncio.run(plain._execute_get_result_request(request))
        guarded = GuardedActionServer(node, ReachGoal, "guarded", execute_callback=lambda handle: ReachGoal.Result(), **qos)
        asyncio.run(guarded._execute_get_result_request(request))
        assert guarded.answers_lost == 1
    finally:
        node.destroy_node()
