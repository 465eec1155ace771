"""Where a search's study lives: ``--storage`` as a journal file or a SQLAlchemy database URL.

A journal file (default ``runs/search/<study>.journal``) serves the workers of one machine; a
database (``postgresql://user@host:5432/db``, ``sqlite:///file.db``) serves several and runs the
heartbeat of :mod:`ctr_policy.work_queue`.
"""

from __future__ import annotations

import time
from pathlib import Path

import optuna

from ctr_policy.work_queue import SEARCH_MAX_RETRY, heartbeat_storage


class StorageError(ValueError):
    """A ``--storage`` value that cannot be used; the message names the flag."""


def hide_password(url) -> str:
    """The URL as text, its password replaced by ``***``."""
    return url.render_as_string(hide_password=True)


def storage_target(spec: str, study_name: str):
    """``("journal", Path)`` or ``("rdb", sqlalchemy URL)`` for a ``--storage`` value (default: journal file)."""
    if not spec:
        return "journal", Path("runs/search") / f"{study_name}.journal"
    if "://" not in spec:
        if spec.endswith((".journal", ".log")):
            return "journal", Path(spec)
        raise StorageError(f"--storage: {spec!r} is neither a SQLAlchemy URL (postgresql://user@host:5432/db, "
                           "sqlite:///file.db) nor a journal file path ending in .journal or .log")
    from sqlalchemy.engine import make_url

    try:
        url = make_url(spec)
    except Exception as exc:  # ArgumentError, ValueError (e.g. a port that is not a number)
        raise StorageError(f"--storage: malformed database URL ({exc})") from None
    try:
        url.get_dialect()
    except Exception:
        raise StorageError(f"--storage: unknown database kind {url.drivername!r} in {hide_password(url)!r} "
                           "(e.g. postgresql://, postgresql+psycopg2://, mysql+pymysql://, sqlite:///)") from None
    if url.drivername == "postgresql":
        # SQLAlchemy 2.1 defaults to psycopg 3; fall back to psycopg2 where only that is installed
        import importlib.util

        if importlib.util.find_spec("psycopg") is None and importlib.util.find_spec("psycopg2") is not None:
            url = url.set(drivername="postgresql+psycopg2")
    return "rdb", url


def open_storage(kind: str, target, heartbeat_interval: int, grace_period: int):
    """The Optuna storage of :func:`storage_target`'s ``(kind, target)``: a journal file, or a database with a heartbeat
    (:mod:`ctr_policy.work_queue`; a dead worker's trial ends FAIL, not retried)."""
    if kind == "journal":
        target.parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(target)))
    if target.get_backend_name() == "sqlite" and target.database not in (None, "", ":memory:"):
        Path(target.database).parent.mkdir(parents=True, exist_ok=True)
    last = None
    for attempt in range(3):  # fresh databases: concurrent workers may race creating the tables
        try:
            return heartbeat_storage(target.render_as_string(hide_password=False), heartbeat_interval, grace_period,
                                     SEARCH_MAX_RETRY, engine_kwargs={"pool_pre_ping": True})
        except Exception as exc:
            last = exc
            time.sleep(1.0 + attempt)
    first = str(last).strip().splitlines()[0] if str(last).strip() else type(last).__name__
    raise StorageError(f"--storage: cannot open {hide_password(target)!r}: {first}")
