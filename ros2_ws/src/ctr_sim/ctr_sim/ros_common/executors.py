"""Which rclpy executor spins a node: the ``executor`` parameter of sim_node and policy_node.

* ``single_threaded`` (default): rclpy's ``SingleThreadedExecutor``, pure Python. Every wake-up
  rebuilds the wait set in Python, which costs a few hundred microseconds on a small machine and
  is what limits a loop of two nodes at 1 kHz (``docs/benchmarks.md``, "1 kHz control loop").
* ``events``: rclpy's ``EventsExecutor`` (``rclpy.experimental``, C++ event queue): callbacks,
  timers, services and actions are dispatched without the Python wait set.

The events executor is spun with ``spin_once`` in a loop that ends when the context shuts down
(Ctrl-C, SIGTERM, ``rclpy.shutdown``). Its own ``spin()`` in this rclpy (7.1.6, Jazzy) stopped
firing sim_node's timers after the first few calls, while ``spin_once`` keeps them firing
(checked by ``ctr_sim/test/test_executors.py``).

Before spinning, :func:`spin_node` collects once and freezes the garbage collector's view of every
object made at start-up (``gc.freeze``: modules, the node, its parameters and messages). Python's
periodic full collections then scan only what the loop itself created instead of every module,
tensor and message object of the process: a full pass over them is a stall of tens to hundreds
of milliseconds, which a 1 kHz loop cannot absorb (``benchmarks/gc_pause.py``; figures in
``docs/benchmarks.md``, "1 kHz control loop").

Then, if the node declares ``realtime_priority`` above 0, every thread of its process goes on
SCHED_FIFO (:mod:`ctr_sim.ros_common.realtime`; a refusal is logged and changes nothing).
"""

from __future__ import annotations

import gc

from ctr_sim.ros_common.node_parameters import NodeParameter
from ctr_sim.ros_common.realtime import apply_realtime_priority, process_thread_ids

EXECUTORS = ("single_threaded", "events")

EXECUTOR_PARAMETER = NodeParameter(
    "single_threaded",
    "rclpy executor: 'single_threaded' (Python wait set) or 'events' (rclpy.experimental.EventsExecutor, "
    "less CPU per callback: for control loops at 500 Hz-1 kHz); read-only",
    "str", choices=EXECUTORS, read_only=True)


def make_executor(name: str, context=None):
    """A new executor of kind ``name`` (one of :data:`EXECUTORS`)."""
    if name == "events":
        from rclpy.experimental import EventsExecutor

        return EventsExecutor(context=context)
    if name == "single_threaded":
        from rclpy.executors import SingleThreadedExecutor

        return SingleThreadedExecutor(context=context)
    raise ValueError(f"executor: must be one of {', '.join(EXECUTORS)}, got {name!r}")


def spin_node(node) -> None:
    """Spin ``node`` until its context shuts down, with the executor its ``executor`` parameter names."""
    name = node.get_parameter("executor").value
    executor = make_executor(name, context=node.context)
    executor.add_node(node)
    gc.collect()
    gc.freeze()  # start-up objects leave the collector's scans (module docstring)
    node.get_logger().info(f"spinning with the {name} executor ({gc.get_freeze_count()} start-up objects frozen)")
    priority = node.get_parameter("realtime_priority").value if node.has_parameter("realtime_priority") else 0
    if priority:
        refused = apply_realtime_priority(priority)
        if refused:
            node.get_logger().warning(refused)
        else:
            node.get_logger().info(f"realtime_priority: SCHED_FIFO priority {priority} on all {len(process_thread_ids())} threads")
    try:
        if name == "events":
            while node.context.ok():
                executor.spin_once(timeout_sec=0.1)
        else:
            executor.spin()
    finally:
        executor.remove_node(node)
