"""ctr_sim.ros_common.realtime: the ``realtime_priority`` parameter puts every thread of a node's process on
SCHED_FIFO, or, where the OS refuses, changes nothing and says why; bad values are refused by name."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys

import pytest

from ctr_sim.ros_common.realtime import REALTIME_PRIORITY_PARAMETER, apply_realtime_priority, thread_policies
from ctr_sim.testing import installed_executable, python_env, ros_env, stop_processes, wait_until


def _fifo_allowed() -> bool:
    """Whether this process may use SCHED_FIFO (tried in a child, so this process keeps its scheduling)."""
    code = "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"
    return subprocess.run([sys.executable, "-c", code], capture_output=True).returncode == 0


needs_fifo = pytest.mark.skipif(not _fifo_allowed(), reason="this user may not use SCHED_FIFO (no CAP_SYS_NICE, ulimit -r 0)")
needs_setpriv = pytest.mark.skipif(os.geteuid() != 0 or shutil.which("setpriv") is None,
                                   reason="dropping CAP_SYS_NICE for a child needs root and util-linux setpriv")

# A child with three extra threads: applies the priority to the listed threads (plus EXTRA) and prints the outcome.
CHILD = r"""
import json, sys, threading
from ctr_sim.ros_common.realtime import apply_realtime_priority, process_thread_ids, thread_policies
release = threading.Event()
threads = [threading.Thread(target=release.wait) for _ in range(3)]
for t in threads:
    t.start()
ids = process_thread_ids()
refused = apply_realtime_priority(int(sys.argv[1]), ids + [int(x) for x in sys.argv[2:]])
print(json.dumps({"refused": refused, "policies": thread_policies(ids)}))
release.set()
"""


def _child(priority: int, *extra_ids: int, prefix: tuple[str, ...] = ()) -> dict:
    out = subprocess.run([*prefix, sys.executable, "-c", CHILD, str(priority), *map(str, extra_ids)],
                         env=python_env(), capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert len(result["policies"]) >= 4, result  # the main thread and the three waiting ones
    return result


def test_priority_zero_changes_nothing():
    before = thread_policies()
    assert apply_realtime_priority(0) is None
    assert thread_policies() == before


@needs_fifo
def test_every_thread_goes_on_fifo_at_the_priority():
    result = _child(50)
    assert result["refused"] is None
    assert set(map(tuple, result["policies"].values())) == {(os.SCHED_FIFO, 50)}, result


@needs_fifo
def test_a_refusal_part_way_puts_the_switched_threads_back():
    result = _child(50, -5)  # the threads first, then an id the kernel refuses (EINVAL)
    assert result["refused"].startswith("realtime_priority: SCHED_FIFO priority 50 refused by the OS (Invalid argument)"), result
    assert set(map(tuple, result["policies"].values())) == {(os.SCHED_OTHER, 0)}, result


@needs_setpriv
def test_without_the_privilege_it_says_why_and_keeps_normal_scheduling():
    result = _child(50, prefix=("setpriv", "--bounding-set", "-sys_nice"))
    assert "refused by the OS (Operation not permitted; it needs CAP_SYS_NICE" in result["refused"], result
    assert "normal scheduling kept" in result["refused"]
    assert set(map(tuple, result["policies"].values())) == {(os.SCHED_OTHER, 0)}, result


@pytest.mark.parametrize("value", [-1, 100, 1.5, True, "50"])
def test_bad_values_are_refused_naming_the_parameter(value):
    problem = REALTIME_PRIORITY_PARAMETER.problem("realtime_priority", value)
    assert problem == f"realtime_priority: must be an integer in [0, 99] (0 = normal scheduling), got {value!r}"
    if isinstance(value, int) and not isinstance(value, bool):
        with pytest.raises(ValueError, match="^realtime_priority: must be an integer in"):
            apply_realtime_priority(value)


def test_sim_node_declares_it():  # policy_node's table: ctr_policy/test/test_policy_node_parameters.py
    from ctr_sim.driver.command_validation import SIM_NODE_PARAMETERS

    assert SIM_NODE_PARAMETERS["realtime_priority"] is REALTIME_PRIORITY_PARAMETER


def _node_threads(root_pid: int) -> dict[int, tuple[int, int]]:
    """Scheduling of every thread of ``root_pid`` and its children (the executable may re-execute Python)."""
    pids = [root_pid] + [int(e) for e in os.listdir("/proc") if e.isdigit() and _parent(int(e)) == root_pid]
    return thread_policies([int(tid) for pid in pids for tid in os.listdir(f"/proc/{pid}/task")])


def _parent(pid: int) -> int | None:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return int(f.read().rsplit(")", 1)[1].split()[1])
    except (OSError, ValueError, IndexError):
        return None


def _start_sim_node(domain_id: int, log_path, priority, prefix=()):
    log = open(log_path, "w")
    proc = subprocess.Popen([*prefix, str(installed_executable("ctr_sim", "sim_node")), "--ros-args",
                             "-p", f"realtime_priority:={priority}", "-p", "tubes:=paper2"],
                            env=ros_env(domain_id), stdout=log, stderr=subprocess.STDOUT, text=True)
    return proc, log


@needs_fifo
def test_sim_node_runs_every_thread_on_fifo(domain_id, tmp_path):
    log_path = tmp_path / "sim_node.log"
    proc, log = _start_sim_node(domain_id, log_path, 50)
    try:
        wait_until(lambda: "realtime_priority: SCHED_FIFO priority 50 on all" in log_path.read_text(), 60,
                   lambda: f"sim_node's realtime line; log:\n{log_path.read_text()}", procs=[proc])
        policies = _node_threads(proc.pid)
        assert len(policies) > 3, policies  # the executor's thread and the middleware's
        assert set(policies.values()) == {(os.SCHED_FIFO, 50)}, policies
    finally:
        stop_processes(proc)
        log.close()
    assert proc.returncode == 0, log_path.read_text()


@needs_setpriv
def test_sim_node_without_the_privilege_warns_and_runs_as_before(domain_id, tmp_path):
    log_path = tmp_path / "sim_node.log"
    proc, log = _start_sim_node(domain_id, log_path, 50, prefix=("setpriv", "--bounding-set", "-sys_nice"))
    try:
        wait_until(lambda: "normal scheduling kept" in log_path.read_text(), 60,
                   lambda: f"sim_node's refusal warning; log:\n{log_path.read_text()}", procs=[proc])
        assert "needs CAP_SYS_NICE" in log_path.read_text()
        assert set(_node_threads(proc.pid).values()) == {(os.SCHED_OTHER, 0)}
        assert proc.poll() is None  # still running
    finally:
        stop_processes(proc)
        log.close()
    assert proc.returncode == 0, log_path.read_text()


# an out-of-range value at start-up: test_sim_node.py, test_installed_executable_refuses_a_bad_configuration


if __name__ == "__main__":
    sys.exit(pytest.main([__file__, "-v"]))
