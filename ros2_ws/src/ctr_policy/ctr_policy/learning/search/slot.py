"""The lock that keeps concurrent workers from starting more than ``--n-trials`` trials.

A worker counts the study's trials and starts one under this lock, so two workers finishing at
the same moment cannot both start the last trial.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Callable


class TrialSlot:
    """Serialises "count the study's trials, then start one" across the workers of a study.

    PostgreSQL: a session advisory lock (released by the server if the worker dies); journal and
    SQLite files: ``flock`` on a file next to them; other storages: no lock (the count alone).
    The lock is taken before the count and released once the trial exists (the objective's
    first line), so the study never holds more than ``--n-trials`` trials.
    """

    def __init__(self, kind: str, target, study_name: str):
        self._acquire: Callable[[], None] = lambda: None
        self._release: Callable[[], None] = lambda: None
        self.held = False
        self.kind = "none"
        if kind == "journal":
            self._file_lock(Path(str(target) + ".trials.lock"))
        elif kind == "rdb" and target.get_backend_name() == "sqlite" and target.database not in (None, "", ":memory:"):
            self._file_lock(Path(target.database + ".trials.lock"))
        elif kind == "rdb" and target.get_backend_name() == "postgresql":
            self._advisory_lock(target, study_name)

    def _file_lock(self, path: Path) -> None:
        import fcntl

        self.kind = f"file lock {path}"
        handle = {}

        def acquire():
            handle["fh"] = open(path, "a")
            fcntl.flock(handle["fh"], fcntl.LOCK_EX)

        def release():
            fh = handle.pop("fh", None)
            if fh is not None:
                fcntl.flock(fh, fcntl.LOCK_UN)
                fh.close()

        self._acquire, self._release = acquire, release

    def _advisory_lock(self, url, study_name: str) -> None:
        import sqlalchemy as sa
        from sqlalchemy.pool import NullPool

        key = int.from_bytes(hashlib.sha256(f"ctr_policy.learning.search:{study_name}".encode()).digest()[:8], "big", signed=True)
        engine = sa.create_engine(url, poolclass=NullPool)
        self.kind = f"PostgreSQL advisory lock {key}"
        handle = {}

        def acquire():
            conn = engine.connect()
            conn.execute(sa.text("SELECT pg_advisory_lock(:k)"), {"k": key})
            conn.commit()
            handle["conn"] = conn

        def release():
            conn = handle.pop("conn", None)
            if conn is not None:
                try:
                    conn.execute(sa.text("SELECT pg_advisory_unlock(:k)"), {"k": key})
                    conn.commit()
                finally:
                    conn.close()  # NullPool: the session ends, so the lock is gone in any case

        self._acquire, self._release = acquire, release

    def acquire(self) -> None:
        self._acquire()
        self.held = True

    def release(self) -> None:
        if self.held:
            self.held = False
            self._release()
