"""The shared test harness (ctr_sim.testing): domain ids exclusive across processes, waits that fail
with a message, installed-executable lookup, and a module that loads without rclpy."""

from __future__ import annotations

import fcntl
import os
import signal
import subprocess
import sys
import time

import pytest

from ctr_sim import testing

HOLDER = "import sys; from ctr_sim.testing import allocate_domain_id; d = allocate_domain_id(); print(d.value, flush=True); sys.stdin.read()"


def test_the_harness_loads_without_rclpy():
    code = "import sys, ctr_sim.testing; sys.exit('rclpy' in sys.modules)"
    assert subprocess.run([sys.executable, "-c", code], env=testing.python_env(), timeout=60).returncode == 0


def test_domain_ids_are_exclusive_across_processes_and_freed_when_the_holder_dies(tmp_path, monkeypatch):
    monkeypatch.setenv(testing.LOCK_DIR_ENV, str(tmp_path / "locks"))
    monkeypatch.setenv("ROS_DOMAIN_ID", "7")  # this shell's own id: never handed out
    candidates = testing.domain_id_candidates()
    assert 0 not in candidates and 7 not in candidates and len(candidates) == 101 + 18 - 1
    assert all(1 <= i <= 101 or 215 <= i <= 232 for i in candidates)
    child = subprocess.Popen([sys.executable, "-c", HOLDER], env=testing.python_env(), stdin=subprocess.PIPE,
                             stdout=subprocess.PIPE, text=True)
    held = []
    try:
        theirs = int(child.stdout.readline())
        held = [testing.allocate_domain_id() for _ in range(len(candidates) - 1)]
        ours = [d.value for d in held]
        assert len(set(ours)) == len(ours) and theirs not in ours and set(ours) | {theirs} == set(candidates)
        with pytest.raises(RuntimeError, match="all 118 ROS domain ids are held"):
            testing.allocate_domain_id()
        child.send_signal(signal.SIGKILL)  # no clean-up runs: the kernel drops the lock
        child.wait(timeout=10)
        with testing.allocate_domain_id() as again:
            assert again.value == theirs
    finally:
        if child.poll() is None:
            child.kill()
        for d in held:
            d.release()


def test_a_released_id_rests_while_others_are_free(tmp_path, monkeypatch):
    monkeypatch.setenv(testing.LOCK_DIR_ENV, str(tmp_path / "locks"))
    with testing.allocate_domain_id() as first:
        pass
    assert not first.held
    # point the round-robin back at the id just released: it is passed over while it rests ...
    start = {str(testing.lock_dir()): testing.domain_id_candidates().index(first.value)}
    monkeypatch.setattr(testing, "_cursor", dict(start))
    with testing.allocate_domain_id() as second:
        assert second.value != first.value
    # ... and handed out again once it has rested
    monkeypatch.setattr(testing, "_cursor", dict(start))
    with testing.allocate_domain_id(reuse_after_s=0.0) as third:
        assert third.value == first.value


def test_ros_context_holds_its_domain_id(ros_context):
    fd = os.open(testing.lock_dir() / f"{ros_context.test_domain_id}.lock", os.O_RDONLY)
    try:
        with pytest.raises(BlockingIOError):
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    finally:
        os.close(fd)


def test_wait_until_returns_the_value_or_fails_naming_what_it_waited_for():
    assert testing.wait_until(lambda: [1], 1.0, "a list") == [1]
    with pytest.raises(AssertionError, match=r"waiting for the log line: timed out after 0.2 s"):
        testing.wait_until(lambda: False, 0.2, "the log line")
    with pytest.raises(AssertionError, match="waiting for log text 42"):
        testing.wait_until(lambda: None, 0.1, lambda: f"log text {6 * 7}")
    calls = []

    def flaky():
        calls.append(1)
        if len(calls) < 3:
            raise FileNotFoundError("not yet")
        return "ready"

    assert testing.wait_until(flaky, 5.0, "a file", retry_on=(FileNotFoundError,), interval_s=0.01) == "ready"
    with pytest.raises(FileNotFoundError):
        testing.wait_until(lambda: open("/nonexistent/x"), 5.0, "a file")  # not retried unless asked


def test_wait_until_fails_at_once_when_a_process_it_needs_has_exited():
    proc = subprocess.Popen([sys.executable, "-c", "raise SystemExit(3)"])
    proc.wait(timeout=30)
    started = time.monotonic()
    with pytest.raises(AssertionError, match=rf"waiting for the node: process {proc.pid} \(.*\) exited with 3"):
        testing.wait_until(lambda: False, 60.0, "the node", procs=[proc])
    assert time.monotonic() - started < 5.0


def test_run_bounded_returns_raises_or_fails_on_a_hang():
    assert testing.run_bounded(lambda: 5) == 5
    with pytest.raises(ZeroDivisionError):
        testing.run_bounded(lambda: 1 / 0)
    with pytest.raises(AssertionError, match="did not return within 0.1 s"):
        testing.run_bounded(lambda: time.sleep(1.0), 0.1)


def test_installed_executable_says_how_to_install_what_is_missing():
    pytest.importorskip("ament_index_python")
    with pytest.raises(FileNotFoundError, match=r"no_such_node: no such installed executable: run scripts/setup.sh"):
        testing.installed_executable("ctr_sim", "no_such_node")
    with pytest.raises(FileNotFoundError, match=r"package 'no_such_package' is not in the ament index.*scripts/setup.sh"):
        testing.installed_executable("no_such_package", "sim_node")


def test_child_environments():
    env = testing.ros_env(42, EXTRA="1")
    assert (env["ROS_DOMAIN_ID"], env["ROS_AUTOMATIC_DISCOVERY_RANGE"], env["EXTRA"]) == ("42", "LOCALHOST", "1")
    leading = testing.python_env()["PYTHONPATH"].split(os.pathsep)[:2]  # ctr_policy's folder, then ctr_sim's
    assert any(os.path.samefile(p, os.path.dirname(os.path.dirname(testing.__file__))) for p in leading)
