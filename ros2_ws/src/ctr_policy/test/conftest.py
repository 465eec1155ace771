"""Fixtures of the ctr_policy tests: the shared harness (:mod:`ctr_sim.testing`, :mod:`ctr_policy.testing.fixtures`)
and, for this suite only, a real PostgreSQL server for the Optuna storages (test_search, test_experiments)."""

from __future__ import annotations

import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from pathlib import Path

import pytest

pytest_plugins = ["ctr_sim.testing", "ctr_policy.testing.fixtures"]


def _run_as(user: str | None, cmd: list[str], **kw):
    if user is not None:
        cmd = ["runuser", "-u", user, "--", *cmd]
    return subprocess.run(cmd, check=True, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=120, **kw)


@pytest.fixture
def postgres_url():
    """A real PostgreSQL server in a temporary folder, reachable only by its unix socket; its URL.

    The folder is a short ``/tmp/ctrpg-*`` (a unix socket path must stay under 108 bytes, and
    pytest's own tmp folders are private to root when the tests run as root, while initdb
    refuses to run as root: then the server runs as the ``postgres`` user via ``runuser``)."""
    if shutil.which("initdb") is None or shutil.which("pg_ctl") is None:
        pytest.skip("PostgreSQL server binaries (initdb, pg_ctl) are not on PATH")
    user = None
    if os.geteuid() == 0:
        candidates = [u for u in ("postgres", "nobody") if _has_user(u)]
        if not candidates or shutil.which("runuser") is None:
            pytest.skip("running as root, and no postgres/nobody user plus runuser to run initdb as")
        user = candidates[0]
    root = Path(tempfile.mkdtemp(prefix="ctrpg-", dir="/tmp"))
    data = root / "data"
    if user is not None:
        shutil.chown(root, user=user)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    started = False
    try:
        _run_as(user, ["initdb", "-D", str(data), "-A", "trust", "-U", "postgres", "--no-sync"])
        _run_as(user, ["pg_ctl", "-D", str(data), "-l", str(root / "server.log"), "-w", "-t", "60",
                       "-o", f"-k {root} -p {port} -c listen_addresses='' -c fsync=off", "start"])
        started = True
        _run_as(None, ["createdb", "-h", str(root), "-p", str(port), "-U", "postgres", "search"])
        yield f"postgresql://postgres@/search?host={root}&port={port}"
    finally:
        if started:
            subprocess.run((["runuser", "-u", user, "--"] if user else []) + ["pg_ctl", "-D", str(data), "stop", "-m", "fast"],
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60)
        shutil.rmtree(root, ignore_errors=True)


def _has_user(name: str) -> bool:
    try:
        pwd.getpwnam(name)
        return True
    except KeyError:
        return False
