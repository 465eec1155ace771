"""Writes that meet a full disk: one clear error naming the file, and nothing half-written kept.

A run on a full filesystem used to end in chained tracebacks: torch's checkpoint writer failed with
``RuntimeError: basic_ios::clear: iostream error``, the bag's close failed inside ``finish()``, so
the last checkpoint was never tried and ``summary.json`` never written, and a half-written
``checkpoints/step_*.tmp`` folder kept the disk full (issue #34). The writers now turn a failed
write into a :class:`StorageError` whose message names the file, says whether its filesystem is
full (and how much is free), and they remove what they had half written
(:func:`ctr_policy.learning.checkpoint_io.save_unit`, :class:`ctr_policy.bags.writer.BagWriter`).
:class:`SpaceReserve` holds a few kB from the start of a run so that the run's last small file
(trainer_node's ``summary.json``) can still be written when the disk fills.
:func:`atomic_replace` is the one home of the small files' atomic write (a temporary file beside
the target, then ``os.replace``): policies, ``progress.csv``, ``summary.json`` and the search's
results. ROS-free.
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from pathlib import Path

OUT_OF_SPACE_ERRNOS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG}
# torch's zip writer reports a failed write as a RuntimeError with one of these, without an errno
TORCH_WRITE_FAILURES = ("basic_ios::clear", "iostream error", "unexpected pos", "PytorchStreamWriter failed")
LOW_SPACE_BYTES = 1 << 20  # a failed write on a filesystem with less than this free is reported as "full"


class StorageError(OSError):
    """A write that failed; ``path`` is the file, ``out_of_space`` whether its filesystem was full."""

    def __init__(self, message: str, path: Path, out_of_space: bool):
        super().__init__(errno.ENOSPC if out_of_space else errno.EIO, message)
        self.message, self.path, self.out_of_space = message, Path(path), out_of_space

    def __str__(self) -> str:
        return self.message


def free_bytes(path: str | Path) -> int | None:
    """Free bytes on the filesystem of ``path`` (or of its nearest existing parent); None if unknown."""
    path = Path(path)
    for candidate in (path, *path.parents):
        if candidate.exists():
            try:
                return shutil.disk_usage(candidate).free
            except OSError:
                return None
    return None


def is_write_failure(exc: BaseException) -> bool:
    """An OSError, or torch's RuntimeError of a failed write (it carries no errno)."""
    return isinstance(exc, OSError) or (isinstance(exc, RuntimeError) and any(t in str(exc) for t in TORCH_WRITE_FAILURES))


def storage_error(path: str | Path, exc: BaseException, what: str = "writing") -> StorageError:
    """The :class:`StorageError` of ``exc`` raised while ``what`` ``path``, with the free space of its filesystem."""
    if isinstance(exc, StorageError):
        return exc
    free = free_bytes(path)
    out_of_space = (isinstance(exc, OSError) and exc.errno in OUT_OF_SPACE_ERRNOS) or (free is not None and free < LOW_SPACE_BYTES)
    if out_of_space:
        reason = f"no space left on its filesystem ({free if free is not None else '?'} bytes free)"
    else:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc).splitlines()[0] if str(exc) else type(exc).__name__
    return StorageError(f"{what} {str(path)!r} failed: {reason}", Path(path), out_of_space)


def remove_quietly(path: str | Path) -> None:
    """Remove a file or folder that a failed write left; errors are ignored (it may not exist)."""
    path = Path(path)
    if path.is_dir() and not path.is_symlink():
        shutil.rmtree(path, ignore_errors=True)
    else:
        try:
            path.unlink()
        except OSError:
            pass


@contextlib.contextmanager
def atomic_replace(path: str | Path, suffix: str = ".tmp", unique: bool = False):
    """Yield a temporary path beside ``path`` to write; when the block ends, rename it onto ``path``.

    ``os.replace`` in the same folder is atomic: a reader sees the old file or the new one, never
    half of one. The temporary file is ``<name><suffix>`` (``progress.csv.tmp``: the names that
    :data:`ctr_policy.learning.checkpoint_io.TEMP_PATTERNS` sweeps up), or with ``unique`` a fresh
    ``<name>.<random>.tmp`` (``tempfile.mkstemp``, made 0644 before the rename: policies are shared
    files), for writers that may run at the same time. A block that raises leaves ``path`` as it was,
    removes the temporary file and re-raises the same exception (the caller's error handling is
    its own)."""
    path = Path(path)
    if unique:
        fd, name = tempfile.mkstemp(prefix=path.name + ".", suffix=".tmp", dir=path.parent)
        os.close(fd)
        tmp = Path(name)
    else:
        tmp = path.with_name(path.name + suffix)
    try:
        yield tmp
        if unique:
            os.chmod(tmp, 0o644)  # mkstemp makes 0600
        os.replace(tmp, path)
    except BaseException:
        remove_quietly(tmp)
        raise


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (:func:`atomic_replace`)."""
    with atomic_replace(path) as tmp:
        tmp.write_text(text)


class SpaceReserve:
    """``nbytes`` held in the file ``path`` until :meth:`release`: room for a run's last small writes.

    Written at the start of a run (when there is room), deleted just before the final writes
    (trainer_node's summary), so a run that filled its disk can still say how it ended. A reserve
    that cannot be written (already full) is simply absent."""

    def __init__(self, path: str | Path, nbytes: int = 64 * 1024):
        self.path = Path(path)
        try:
            with open(self.path, "wb") as fh:
                fh.write(b"\0" * nbytes)
                fh.flush()
                os.fsync(fh.fileno())
            self.held = True
        except OSError:
            remove_quietly(self.path)
            self.held = False

    def release(self) -> None:
        remove_quietly(self.path)
        self.held = False
