"""Optuna studies as work queues: the one home of their heartbeat, grace period and failed-trial retry.

Two tools hand out work as the trials of an Optuna study in a database that several worker
processes share: the experiment grid (:mod:`ctr_policy.experiments.queue`, a trial is a claim on
one cell) and the hyperparameter search (:mod:`ctr_policy.learning.search`, a trial is one
training run). In both, a RUNNING trial records a heartbeat every ``heartbeat_interval`` seconds;
a trial whose heartbeat is older than ``grace_period`` belongs to a dead worker, and the next
worker that calls ``optuna.storages.fail_stale_trials`` marks it FAIL. What happens then is the
queue's retry setting: the grid re-enqueues a WAITING copy (``RetryHeartbeatStaleTrialCallback``,
``GRID_MAX_RETRY`` times: the cell resumes from its checkpoint), the search does not retry (the
failed trial counts towards ``--n-trials``). Only database storages (``RDBStorage``) have a
heartbeat; a journal file has none.
"""

from __future__ import annotations

import optuna
from optuna.storages import RDBStorage, RetryHeartbeatStaleTrialCallback

# the experiment grid: a cell is a long run, retried from its checkpoint when its worker died
GRID_HEARTBEAT_INTERVAL_S = 30
GRID_GRACE_PERIOD_S = 120
GRID_MAX_RETRY = 3
# the search (--heartbeat-interval, --grace-period): a dead worker's trial ends FAIL, not retried
SEARCH_HEARTBEAT_INTERVAL_S = 60
SEARCH_GRACE_PERIOD_S = 180
SEARCH_MAX_RETRY = None


def retry_callback(max_retry: int | None) -> RetryHeartbeatStaleTrialCallback | None:
    """The failed-trial callback of a queue: re-enqueue a failed trial up to ``max_retry`` times (None: never)."""
    return None if max_retry is None else RetryHeartbeatStaleTrialCallback(max_retry=max_retry)


def heartbeat_storage(url: str, heartbeat_interval_s: int, grace_period_s: int, max_retry: int | None,
                      engine_kwargs: dict | None = None) -> RDBStorage:
    """An ``RDBStorage`` on the SQLAlchemy ``url`` with a heartbeat and the queue's retry of stale trials."""
    return RDBStorage(url, heartbeat_interval=heartbeat_interval_s, grace_period=grace_period_s,
                      heartbeat_stale_trial_callback=retry_callback(max_retry), engine_kwargs=engine_kwargs)


def retry_failed(study: optuna.Study, trial_id: int, max_retry: int | None) -> None:
    """Apply the queue's retry to a trial told FAIL (as a stale one is): a WAITING copy, up to ``max_retry`` times."""
    callback = retry_callback(max_retry)
    if callback is not None:
        callback(study, study._storage.get_trial(trial_id))


def has_heartbeat(storage) -> bool:
    """Whether ``storage`` (as opened) runs a heartbeat: an ``RDBStorage`` with a heartbeat interval."""
    return isinstance(storage, RDBStorage) and bool(storage.get_heartbeat_interval())
