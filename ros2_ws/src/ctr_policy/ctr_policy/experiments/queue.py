"""The grid's work queue: an Optuna study whose trials are claims on cells.

Each cell not yet finished is enqueued once as a WAITING trial (user attribute ``cell``). A
worker claims a cell by moving a WAITING trial to RUNNING with
``storage.set_trial_state_values``, which succeeds for exactly one caller (the same atomic pop
that ``Study.ask`` uses), records a heartbeat while the cell trains, and tells the trial COMPLETE
with the cell's final evaluation success rate (or FAIL). A worker that dies stops beating; the
next worker to look for work calls ``optuna.storages.fail_stale_trials``, which marks the trial
FAIL and enqueues a WAITING copy of it (the heartbeat and retry settings: :mod:`ctr_policy.work_queue`),
so the cell is taken again and resumes from its checkpoint.

Storage: ``sqlite:///<grid root>/study.db`` by default (one machine, several processes); any
SQLAlchemy URL with ``--storage`` (``postgresql://user@host/db`` for several machines). The
journal-file storage has no heartbeat, so it is not offered here.
"""

from __future__ import annotations

import contextlib
import fcntl
import threading
import warnings
from dataclasses import dataclass

import optuna
from optuna.trial import TrialState

from ctr_policy.experiments.grid import Cell, Grid
from ctr_policy.work_queue import GRID_GRACE_PERIOD_S as GRACE_PERIOD_S
from ctr_policy.work_queue import GRID_HEARTBEAT_INTERVAL_S as HEARTBEAT_INTERVAL_S
from ctr_policy.work_queue import GRID_MAX_RETRY as MAX_RETRY
from ctr_policy.work_queue import heartbeat_storage, retry_failed


@dataclass(frozen=True)
class Claim:
    trial_id: int
    number: int
    cell_key: str


def default_storage_url(grid: Grid) -> str:
    grid.root.mkdir(parents=True, exist_ok=True)
    return f"sqlite:///{(grid.root / 'study.db').resolve()}"


def open_study(grid: Grid, storage_url: str = "", heartbeat_interval_s: int = HEARTBEAT_INTERVAL_S,
               grace_period_s: int = GRACE_PERIOD_S) -> optuna.Study:
    """The grid's study ``grid-<name>`` on ``storage_url`` (created if missing)."""
    optuna.logging.set_verbosity(optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    storage = heartbeat_storage(storage_url or default_storage_url(grid), heartbeat_interval_s, grace_period_s, MAX_RETRY)
    return optuna.create_study(study_name=f"grid-{grid.name}", storage=storage, direction="maximize", load_if_exists=True)


def enqueue_cells(study: optuna.Study, grid: Grid) -> int:
    """Enqueue every cell that is neither finished on disk nor queued, running or complete; the number enqueued."""
    live = {t.user_attrs.get("cell") for t in study.get_trials(deepcopy=False)
            if t.state in (TrialState.WAITING, TrialState.RUNNING, TrialState.COMPLETE)}
    added = 0
    # seed-major order: a grid cut short still has every configuration at its first seeds
    for cell in sorted(grid.cells(), key=lambda c: c.config.seed):
        if cell.key in live or grid.is_done(cell):
            continue
        study.enqueue_trial({}, user_attrs={"cell": cell.key, "blocks": list(cell.blocks)}, skip_if_exists=False)
        added += 1
    return added


@contextlib.contextmanager
def _claim_lock(study: optuna.Study):
    """Hold the queue's claim lock: an exclusive ``flock`` on ``<study.db>.claim-lock`` for a SQLite
    queue, nothing for a server database.

    Optuna moves a trial from WAITING to RUNNING under ``SELECT ... FOR UPDATE``, a row lock on
    PostgreSQL and MySQL but a no-op on SQLite: two processes that claim at the same moment can
    both read WAITING and both take the trial (seen on 2026-12-21, when a grid's two workers
    started together and trained its first cell twice). A SQLite queue is a file on one machine,
    so a file lock beside it serialises the claims."""
    url = getattr(getattr(study._storage, "_backend", study._storage), "url", "") or ""
    if not url.startswith("sqlite:///") or url == "sqlite:///:memory:":
        yield
        return
    with open(url[len("sqlite:///"):] + ".claim-lock", "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def claim_next(study: optuna.Study, worker: str) -> Claim | None:
    """Fail stale trials (re-enqueueing them), then take the oldest WAITING trial; None if none is left.
    One claimant at a time (:func:`_claim_lock`), so a trial is never taken twice."""
    storage = study._storage
    with _claim_lock(study):
        optuna.storages.fail_stale_trials(study)
        for trial in study.get_trials(deepcopy=False, states=(TrialState.WAITING,)):
            if storage.set_trial_state_values(trial._trial_id, state=TrialState.RUNNING):
                storage.set_trial_user_attr(trial._trial_id, "worker", worker)
                storage.record_heartbeat(trial._trial_id)
                return Claim(trial._trial_id, trial.number, trial.user_attrs["cell"])
    return None


def others_running(study: optuna.Study) -> bool:
    return bool(study.get_trials(deepcopy=False, states=(TrialState.RUNNING,)))


class Heartbeat:
    """Records the trial's heartbeat every ``interval_s`` seconds in a daemon thread while in a ``with``."""

    def __init__(self, study: optuna.Study, trial_id: int, interval_s: float):
        self._storage, self._trial_id, self._interval_s = study._storage, trial_id, interval_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._beat, daemon=True)

    def _beat(self) -> None:
        while not self._stop.wait(self._interval_s):
            self._storage.record_heartbeat(self._trial_id)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        self._thread.join()


def _summary_value(grid: Grid, cell: Cell) -> float:
    try:
        return float(grid.summary(cell)["success_rate"])
    except (KeyError, TypeError, ValueError):
        return float("nan")


def finish(study: optuna.Study, claim: Claim, grid: Grid, cell: Cell, ok: bool) -> None:
    """Tell the claim COMPLETE with the cell's final success rate, or FAIL (retried up to MAX_RETRY times)."""
    value = _summary_value(grid, cell)
    if ok and value == value:  # a finished cell with a readable summary
        study.tell(claim.number, value)
    else:
        study.tell(claim.number, state=TrialState.FAIL)
        retry_failed(study, claim.trial_id, MAX_RETRY)
