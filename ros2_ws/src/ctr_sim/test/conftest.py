"""Shared fixtures of the ctr_sim tests: DDS discovery kept on this machine, a domain id per test."""

from __future__ import annotations

import itertools
import os
import time

import pytest

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"

_COUNTER = itertools.count()


def unique_domain_id() -> int:
    """A ROS domain id in 1..101 that differs between consecutive tests and between processes."""
    return 1 + (os.getpid() * 17 + next(_COUNTER)) % 101


def spin_until(executor, predicate, timeout_s: float = 5.0) -> bool:
    """Spin ``executor`` until ``predicate()`` is true or ``timeout_s`` has passed; return predicate()."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=0.01)
    return bool(predicate())


@pytest.fixture
def ros_context():
    """A fresh rclpy Context on its own domain id, shut down after the test."""
    rclpy = pytest.importorskip("rclpy")
    context = rclpy.Context()
    domain_id = unique_domain_id()
    rclpy.init(context=context, domain_id=domain_id)
    context.test_domain_id = domain_id
    try:
        yield context
    finally:
        rclpy.try_shutdown(context=context)
