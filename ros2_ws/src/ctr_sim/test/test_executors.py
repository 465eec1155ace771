"""ctr_sim.ros_common.executors.spin_node: both executors keep a node's timers firing until its context shuts down,
and start-up objects are frozen out of the garbage collector's scans before the first callback."""

from __future__ import annotations

import gc
import threading

import pytest

from ctr_sim.ros_common.executors import EXECUTOR_PARAMETER, EXECUTORS, make_executor, spin_node


@pytest.mark.parametrize("executor", EXECUTORS)
def test_spin_node_fires_timers_until_shutdown_with_startup_objects_frozen(ros_context, executor):
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    node = Node("spin_check", context=ros_context, parameter_overrides=[Parameter("executor", value=executor)])
    node.declare_parameter("executor", EXECUTOR_PARAMETER.default)
    ticks, enough = [], threading.Event()
    frozen_at_first_tick = []

    def tick():
        if not ticks:
            frozen_at_first_tick.append(gc.get_freeze_count())
        ticks.append(1)
        if len(ticks) >= 200:  # well past the "first few calls" after which EventsExecutor.spin() stopped firing
            enough.set()

    node.create_timer(0.001, tick)
    errors = []

    def spin():
        from rclpy.executors import ExternalShutdownException

        try:
            spin_node(node)
        except ExternalShutdownException:  # how a spin ends on shutdown; run_node catches it
            pass
        except BaseException as exc:  # noqa: BLE001 - reported by the test
            errors.append(exc)

    gc.unfreeze()
    spinner = threading.Thread(target=spin, daemon=True)
    try:
        spinner.start()
        assert enough.wait(30.0), f"{executor}: only {len(ticks)} timer ticks in 30 s"
        assert frozen_at_first_tick[0] > 1000, frozen_at_first_tick  # the modules, the node, the test's own objects
    finally:
        rclpy.try_shutdown(context=ros_context)
        spinner.join(10.0)
        gc.unfreeze()
        node.destroy_node()
    assert not spinner.is_alive(), f"{executor}: spin_node did not return after the context shut down"
    assert not errors, errors


def test_an_unknown_executor_is_refused_naming_the_parameter():
    with pytest.raises(ValueError, match="^executor: must be one of single_threaded, events"):
        make_executor("multi")
