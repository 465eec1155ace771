"""The ``realtime_priority`` parameter of sim_node and policy_node: SCHED_FIFO for a node's threads.

At 1 kHz a control loop has one millisecond per cycle. Under Linux's default scheduler (CFS) any
other runnable process on the machine (a training run, a compiler, the process recording the
loop) may take the core a node is about to wake on for a few milliseconds, and that delay lands
on the command in full. The usual cure in robotics is the one ros2_control's controller_manager
applies to its update thread (its ``thread_priority``, 50 by default): the real-time policy
SCHED_FIFO, under which a thread that becomes runnable takes the core from every normal process
at once.

* ``0`` (the default): normal scheduling; nothing is changed.
* ``1``-``99``: when :func:`ctr_sim.ros_common.executors.spin_node` starts spinning, every thread of the node's
  process (the executor's, and the middleware's receive and event threads, which deliver the
  messages) is switched to SCHED_FIFO at that priority. Threads started later by one of them
  inherit it. Start-up (loading a policy, building messages) runs before, at normal priority.

The OS allows it to a process with CAP_SYS_NICE (root; ``docker run --cap-add SYS_NICE``) or one
whose RLIMIT_RTPRIO is at least the priority (``ulimit -r``; ``rtprio`` in
/etc/security/limits.conf). Where it is refused, the node logs why and keeps normal scheduling on
every thread (none is left half switched), as controller_manager does. Linux's real-time
throttling (``/proc/sys/kernel/sched_rt_runtime_us``, 95 % of each second by default) keeps a
runaway FIFO thread from locking up the machine. Figures: ``docs/benchmarks.md``, "1 kHz control
loop".
"""

from __future__ import annotations

import contextlib
import errno
import os

from ctr_sim.ros_common.node_parameters import NodeParameter

REALTIME_PRIORITY_PARAMETER = NodeParameter(
    0,
    "SCHED_FIFO priority of every thread of the node once it spins (1-99, higher first; ros2_control uses 50); "
    "0 = normal scheduling. Needs CAP_SYS_NICE or ulimit -r >= the priority, else a warning and normal "
    "scheduling; read-only",
    "int", low=0, high=99, read_only=True, note="(0 = normal scheduling)")


def process_thread_ids() -> list[int]:
    """The kernel thread ids of this process (``/proc/self/task``)."""
    return sorted(int(entry) for entry in os.listdir("/proc/self/task"))


def apply_realtime_priority(priority: int, thread_ids: list[int] | None = None) -> str | None:
    """Put every thread of ``thread_ids`` (default: all of this process's) on SCHED_FIFO at ``priority``.

    Returns None when done (or ``priority`` is 0: nothing to do), else why the OS refused; then
    every thread already switched is put back on the policy and priority it had. A thread that
    ended meanwhile is skipped.
    """
    if priority == 0:
        return None
    problem = REALTIME_PRIORITY_PARAMETER.problem("realtime_priority", priority)
    if problem:
        raise ValueError(problem)
    if not hasattr(os, "sched_setscheduler"):
        return f"realtime_priority: SCHED_FIFO is not available on this OS ({os.name}); normal scheduling kept"
    switched: list[tuple[int, int, os.sched_param]] = []
    try:
        for tid in process_thread_ids() if thread_ids is None else thread_ids:
            try:
                before = (os.sched_getscheduler(tid), os.sched_getparam(tid))
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
            except ProcessLookupError:
                continue  # the thread ended between the listing and here
            switched.append((tid, *before))
    except OSError as exc:
        for tid, policy, param in reversed(switched):
            with contextlib.suppress(ProcessLookupError):
                os.sched_setscheduler(tid, policy, param)
        hint = (f"; it needs CAP_SYS_NICE (e.g. docker run --cap-add SYS_NICE) or ulimit -r >= {priority}"
                if exc.errno == errno.EPERM else "")
        return f"realtime_priority: SCHED_FIFO priority {priority} refused by the OS ({exc.strerror}{hint}); normal scheduling kept"
    return None


def thread_policies(thread_ids: list[int] | None = None) -> dict[int, tuple[int, int]]:
    """``{tid: (policy, priority)}`` of this process's threads (``os.SCHED_FIFO`` is 1, ``os.SCHED_OTHER`` 0)."""
    policies = {}
    for tid in process_thread_ids() if thread_ids is None else thread_ids:
        with contextlib.suppress(ProcessLookupError):
            policies[tid] = (os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority)
    return policies
