"""A small filesystem for disk-full tests: a tmpfs of a few hundred kB mounted on a test's folder.

Mounting needs root (CAP_SYS_ADMIN); where it is refused :func:`mount_small_fs` raises
:class:`SmallFsUnavailable` and the tests that need a real full disk skip, saying so, while the
write-wrapper tests (:class:`FullAfter`) still run. :func:`fill` leaves a chosen number of bytes free.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import subprocess
from pathlib import Path


class SmallFsUnavailable(RuntimeError):
    """Mounting a tmpfs is not allowed here (not root, or no mount in this container)."""


@contextlib.contextmanager
def mount_small_fs(where: str | Path, size_bytes: int):
    """A tmpfs of ``size_bytes`` mounted on ``where`` (created) for the ``with`` block, unmounted after."""
    where = Path(where)
    where.mkdir(parents=True, exist_ok=True)
    if shutil.which("mount") is None or os.geteuid() != 0:
        raise SmallFsUnavailable("mounting a tmpfs needs root and mount(8)")
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={int(size_bytes)}", "tmpfs", str(where)],
                          capture_output=True, text=True)
    if done.returncode != 0:
        raise SmallFsUnavailable(f"mount -t tmpfs refused: {done.stderr.strip()}")
    try:
        yield where
    finally:
        subprocess.run(["umount", "-l", str(where)], capture_output=True)


def fill(folder: str | Path, leave_bytes: int, name: str = "filler") -> Path:
    """Write a file in ``folder`` that leaves about ``leave_bytes`` free on its filesystem."""
    path = Path(folder) / name
    free = shutil.disk_usage(folder).free
    size = max(free - int(leave_bytes), 0)
    with open(path, "wb") as fh:
        with contextlib.suppress(OSError):
            fh.write(b"\0" * size)
    return path


class FullAfter:
    """A binary file object that accepts ``budget`` bytes and then fails every write with ENOSPC,
    as a full disk does: the write wrapper where no small filesystem can be mounted."""

    def __init__(self, fh, budget: int):
        self._fh, self.budget = fh, int(budget)

    def write(self, data) -> int:
        data = bytes(data)
        if len(data) > self.budget:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        self.budget -= len(data)
        return self._fh.write(data)

    def __getattr__(self, name):
        return getattr(self._fh, name)
