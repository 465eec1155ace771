"""Installed node executables as child processes (``ros2 run`` and launch, for a machine without them).

Used by the demo, the closed-loop benchmark and the end-to-end tests: each node runs as its own
process from ``<prefix>/lib/<package>/<executable>`` (what ``ros2 run`` starts), on the caller's
``ROS_DOMAIN_ID`` with discovery kept on this machine, with its output in a log file. Stopping
sends SIGINT, then SIGKILL after a grace period, to the whole process group (the wheels'
bootstrapper re-executes Python once, so the node may be a child of the started process).
The executable lookup, the child's environment and the waits are :mod:`ctr_sim.testing`'s.
"""

from __future__ import annotations

import os
import signal
import subprocess
from pathlib import Path

from ctr_sim.testing import installed_executable, ros_env


class NodeProcess:
    """One node started from its installed executable; use as a context manager or call :meth:`stop`."""

    def __init__(self, package: str, name: str, parameters: dict | None = None, domain_id: int = 0,
                 log_path: str | Path | None = None, log_level: str = "info", ros_args: list[str] | None = None,
                 cwd: str | Path | None = None):
        self.name = name
        args = [str(installed_executable(package, name)), "--ros-args", "--log-level", log_level, *(ros_args or [])]
        for key, value in (parameters or {}).items():
            args += ["-p", f"{key}:={value}"]
        self.log_path = Path(log_path) if log_path else None
        if self.log_path:
            self.log_path.parent.mkdir(parents=True, exist_ok=True)
            self._log = open(self.log_path, "ab")
        else:
            self._log = subprocess.DEVNULL
        self.process = subprocess.Popen(args, env=ros_env(domain_id), stdout=self._log, stderr=subprocess.STDOUT,
                                        start_new_session=True, cwd=cwd)

    @property
    def pid(self) -> int:
        return self.process.pid

    def running(self) -> bool:
        return self.process.poll() is None

    def poll(self) -> int | None:
        """The exit code, or None while running (as Popen.poll: for ctr_sim.testing.wait_until's procs)."""
        return self.process.poll()

    def log_text(self) -> str:
        if not self.log_path or not self.log_path.exists():
            return ""
        return self.log_path.read_text(errors="replace")

    def kill9(self) -> None:
        """SIGKILL the process group at once (a crash: no shutdown code runs)."""
        self._signal(signal.SIGKILL)
        self.process.wait(timeout=10)

    def _signal(self, sig) -> None:
        try:
            os.killpg(self.process.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self, grace_s: float = 5.0) -> int | None:
        """SIGINT, wait up to ``grace_s``, then SIGKILL; returns the exit code."""
        if self.running():
            self._signal(signal.SIGINT)
            try:
                self.process.wait(timeout=grace_s)
            except subprocess.TimeoutExpired:
                self._signal(signal.SIGKILL)
                self.process.wait(timeout=5)
        else:
            self._signal(signal.SIGKILL)  # a surviving re-executed child, if any
        if self._log is not subprocess.DEVNULL:
            self._log.close()
            self._log = subprocess.DEVNULL
        return self.process.returncode

    def __enter__(self) -> "NodeProcess":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

