"""The test harness of the ctr packages: ROS domain ids, rclpy contexts, waits, installed executables.

A pytest plugin: each suite's ``conftest.py`` says ``pytest_plugins = ["ctr_sim.testing"]`` (ctr_policy's
adds ``"ctr_policy.testing.fixtures"``). Loading it needs neither rclpy (so ROS-free suites load it
too) nor, for the helpers alone, pytest; rclpy and the ament index are imported only by what uses them. The helpers also serve
:mod:`ctr_policy.testing.processes` (the demo, the benchmarks).

Fixtures: ``domain_id`` (a ROS domain id held for the test), ``ros_context`` (an rclpy Context on
one). The plugin also sets ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``: no test joins a DDS graph
beyond this machine.

Domain ids (:func:`allocate_domain_id`): 1..101 and 215..232, the ids that ROS 2 documents as safe on
Linux (their DDS ports lie outside the kernel's ephemeral ports 32768-60999; "The ROS_DOMAIN_ID",
docs.ros.org). 0, the id of every ROS graph that sets none, is left alone, and so is this process's
own ``ROS_DOMAIN_ID`` (scripts/env.sh gives each workspace one in 1..100: a demo started from the same
shell is not joined). An id is held with an exclusive ``flock`` on ``<temp dir>/ctr_ros_domain_ids/
<id>.lock``, so parallel test processes (colcon's packages, pytest-xdist, two users' runs) never
share one; the kernel drops the lock when the holder exits, even by SIGKILL. Each process walks the
ids round-robin from a start of its own, and an id released less than ``REUSE_AFTER_S`` ago is taken
only when no other is free (a node of the last test may still be shutting down on it).
"""

from __future__ import annotations

import contextlib
import fcntl
import importlib.util
import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Callable, Iterable

try:  # the fixtures need pytest; the helpers (used by the demo and benchmarks too) do not
    import pytest
except ImportError:  # pragma: no cover - pytest is pinned in requirements/python.txt
    pytest = None

DOMAIN_ID_RANGES = (range(1, 102), range(215, 233))
REUSE_AFTER_S = 5.0
LOCK_DIR_ENV = "CTR_TEST_DOMAIN_LOCK_DIR"
SETUP_HINT = "run scripts/setup.sh (it builds ros2_ws and installs the executables into ros2_ws/install) and source scripts/env.sh"

_cursor: dict[str, int] = {}  # lock folder -> where this process looks next


# --------------------------------------------------------------------------- domain ids
class DomainId:
    """A ROS domain id held exclusively until :meth:`release` (or the process's exit)."""

    def __init__(self, value: int, fd: int, path: Path):
        self.value, self._fd, self.path = value, fd, path

    def release(self) -> None:
        if self._fd is None:
            return
        with contextlib.suppress(OSError):
            os.utime(self.path)  # the release time: the id rests for REUSE_AFTER_S
        os.close(self._fd)  # drops the flock
        self._fd = None

    @property
    def held(self) -> bool:
        return self._fd is not None

    def __int__(self) -> int:
        return self.value

    def __enter__(self) -> "DomainId":
        return self

    def __exit__(self, *exc) -> None:
        self.release()

    def __repr__(self) -> str:
        return f"DomainId({self.value}{'' if self.held else ', released'})"


def domain_id_candidates() -> list[int]:
    """The ids :func:`allocate_domain_id` hands out: the documented ranges less this process's own ROS_DOMAIN_ID."""
    own = os.environ.get("ROS_DOMAIN_ID", "").strip()
    return [i for r in DOMAIN_ID_RANGES for i in r if str(i) != own]


def lock_dir() -> Path:
    """``$CTR_TEST_DOMAIN_LOCK_DIR`` or ``<temp dir>/ctr_ros_domain_ids``, shared by every user of the machine."""
    path = Path(os.environ.get(LOCK_DIR_ENV) or Path(tempfile.gettempdir()) / "ctr_ros_domain_ids")
    if not path.is_dir():
        path.mkdir(parents=True, exist_ok=True)
        with contextlib.suppress(OSError):
            path.chmod(0o1777)  # world-writable and sticky, like /tmp: other users' runs lock here too
    return path


def _try_lock(path: Path) -> int | None:
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o666)
    except PermissionError:  # another user's lock file: a read-only descriptor locks as well
        fd = os.open(path, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(fd)
        return None
    return fd


def allocate_domain_id(reuse_after_s: float = REUSE_AFTER_S) -> DomainId:
    """A free ROS domain id, held until released (use as a context manager) or until this process exits.

    Raises RuntimeError when every id is held."""
    ids = domain_id_candidates()
    folder = lock_dir()
    key = str(folder)
    start = _cursor.get(key, (os.getpid() * 7919) % len(ids))
    order = [ids[(start + k) % len(ids)] for k in range(len(ids))]
    for patient in (True, False):  # first pass: skip ids released a moment ago
        for value in order:
            path = folder / f"{value}.lock"
            if patient:
                with contextlib.suppress(OSError):
                    if time.time() - path.stat().st_mtime < reuse_after_s:
                        continue
            fd = _try_lock(path)
            if fd is not None:
                _cursor[key] = (ids.index(value) + 1) % len(ids)
                return DomainId(value, fd, path)
    raise RuntimeError(f"all {len(ids)} ROS domain ids are held (lock files in {folder})")


@contextlib.contextmanager
def open_ros_context():
    """An rclpy Context on a domain id of its own (``context.test_domain_id``), shut down on exit."""
    import rclpy

    with allocate_domain_id() as domain:
        context = rclpy.Context()
        rclpy.init(context=context, domain_id=domain.value)
        context.test_domain_id = domain.value
        try:
            yield context
        finally:
            rclpy.try_shutdown(context=context)


def ros_env(domain_id: int, **extra: str) -> dict:
    """The environment of a child node or ROS tool: this one plus the domain id, localhost-only
    discovery and unbuffered Python output."""
    return dict(os.environ, ROS_DOMAIN_ID=str(int(domain_id)), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
                PYTHONUNBUFFERED="1", **extra)


def python_env(**extra: str) -> dict:
    """The environment of a Python child process that imports ctr_sim and ctr_policy from where this
    process imports them (the source trees in a test run): their folders lead PYTHONPATH."""
    roots = []
    for name in ("ctr_policy", "ctr_sim"):
        spec = importlib.util.find_spec(name)
        if spec is not None and spec.submodule_search_locations:
            root = str(Path(list(spec.submodule_search_locations)[0]).resolve().parent)
            if root not in roots:
                roots.append(root)
    env = dict(os.environ, **extra)
    env["PYTHONPATH"] = os.pathsep.join([*roots, *filter(None, [env.get("PYTHONPATH", "")])])
    return env


# --------------------------------------------------------------------------- installed executables
def installed_executable(package: str, name: str) -> Path:
    """``<install prefix of package>/lib/<package>/<name>``: what ``ros2 run <package> <name>`` starts.

    Raises FileNotFoundError, saying how to install it, when the package or the file is missing."""
    try:
        from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    except ImportError:
        raise FileNotFoundError(f"{package}/{name}: ament_index_python does not import (no ROS 2 here): {SETUP_HINT}") from None
    try:
        prefix = get_package_prefix(package)
    except PackageNotFoundError:
        raise FileNotFoundError(f"package {package!r} is not in the ament index (AMENT_PREFIX_PATH): {SETUP_HINT}") from None
    path = Path(prefix) / "lib" / package / name
    if not path.is_file() or not os.access(path, os.X_OK):
        raise FileNotFoundError(f"{path}: no such installed executable: {SETUP_HINT}")
    return path


def stop_processes(*procs: subprocess.Popen, grace_s: float = 10.0) -> None:
    """SIGINT each process still running, wait up to ``grace_s`` each, then SIGKILL (for ``finally:``)."""
    for proc in procs:
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait(timeout=10)


# --------------------------------------------------------------------------- waits
def spin_until(executor, predicate: Callable[[], object], timeout_s: float = 5.0) -> bool:
    """Spin ``executor`` until ``predicate()`` is true or ``timeout_s`` has passed; return predicate()."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        executor.spin_once(timeout_sec=0.01)
    return bool(predicate())


def spin_for(executor, duration_s: float) -> None:
    """Spin ``executor`` for ``duration_s``: for a window that is itself under test (a rate, or
    "nothing may arrive"); to wait for something, use :func:`spin_until`."""
    spin_until(executor, lambda: False, duration_s)


def _exited(proc) -> str | None:
    code = proc.poll()
    if code is None:
        return None
    name = getattr(proc, "name", None) or (proc.args[0] if isinstance(getattr(proc, "args", None), (list, tuple)) else "")
    return f"process {proc.pid} ({Path(str(name)).name}) exited with {code}"


def wait_until(condition: Callable[[], object], timeout_s: float, what: str | Callable[[], str] = "the condition",
               procs: Iterable = (), interval_s: float = 0.05, retry_on: tuple[type[BaseException], ...] = ()):
    """Poll ``condition()`` (spinning nothing) until it is truthy, and return that value.

    Fails (AssertionError) naming ``what`` at the deadline, or at once when one of ``procs`` (objects
    with ``poll()``: subprocess.Popen, NodeProcess) has exited. ``what`` may be a callable giving the
    text (a log, read only on failure). Exceptions of a type in ``retry_on`` count as "not yet"
    (a file or a database that does not exist yet); the last one is named in the failure."""
    deadline = time.monotonic() + timeout_s
    procs = list(procs)
    last_error = None
    while True:
        # exits are read before the look: a process that made the condition true and then exited is
        # seen succeeding, not failing
        exited = next(filter(None, (_exited(p) for p in procs)), None)
        try:
            result = condition()
        except retry_on as exc:
            result, last_error = None, exc
        if result:
            return result
        if exited or time.monotonic() > deadline:
            text = what() if callable(what) else what
            reason = exited or f"timed out after {timeout_s:g} s"
            raise AssertionError(f"waiting for {text}: {reason}" + (f" (last error: {last_error!r})" if last_error else ""))
        time.sleep(interval_s)


def run_bounded(fn: Callable[[], object], timeout_s: float = 10.0):
    """Run ``fn`` in a thread and return its value (or raise its exception); fail, instead of
    hanging the suite, when it does not return within ``timeout_s``."""
    out = {}

    def target():
        try:
            out["value"] = fn()
        except BaseException as exc:  # noqa: BLE001 - re-raised in the caller's thread
            out["error"] = exc

    thread = threading.Thread(target=target, daemon=True)
    thread.start()
    thread.join(timeout_s)
    assert not thread.is_alive(), f"did not return within {timeout_s} s (a hang)"
    if "error" in out:
        raise out["error"]
    return out.get("value")


def import_script(path: str | Path, name: str | None = None):
    """Import a script file (scripts/, examples/) as a module, registered in sys.modules under ``name``."""
    path = Path(path)
    name = name or path.stem
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


# --------------------------------------------------------------------------- pytest plugin
def pytest_configure(config) -> None:
    from ctr_sim.ros_common.dds_defaults import apply_fastdds_profile_default

    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    apply_fastdds_profile_default()  # the nodes' Fast DDS settings also for nodes created in the test process


if pytest is not None:
    @pytest.fixture
    def domain_id():
        """A ROS domain id (int) held for this test: for child processes (with :func:`ros_env`)."""
        with allocate_domain_id() as domain:
            yield domain.value

    @pytest.fixture
    def ros_context():
        """A fresh rclpy Context on a domain id of its own (``ros_context.test_domain_id``), shut down after the test."""
        pytest.importorskip("rclpy")
        with open_ros_context() as context:
            yield context
