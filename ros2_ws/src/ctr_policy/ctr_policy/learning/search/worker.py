"""A search worker's loop: take the next trial while the study holds fewer than ``--n-trials``.

A worker that finds the study full closes dead workers' trials (their heartbeat older than the
grace period, :mod:`ctr_policy.work_queue`) before it exits.
"""

from __future__ import annotations

import time
from typing import Callable

import optuna
from optuna.trial import TrialState

from ctr_policy.learning.search.objective import SearchObjective, TrialFailed
from ctr_policy.learning.search.slot import TrialSlot
from ctr_policy.work_queue import has_heartbeat


def run_worker(study, objective: SearchObjective, n_trials: int, slot: TrialSlot, timeout_s: float = 0.0,
               log: Callable[[str], None] = lambda s: None, storage=None) -> int:
    """Run trials until the study holds ``n_trials`` (all states) or ``timeout_s``; the number run here.

    ``storage``: the study's storage as opened (an ``RDBStorage`` with a heartbeat makes this
    worker close dead workers' trials at the end, :func:`close_stale_trials`)."""
    objective.on_start = slot.release
    start, ran, full = time.monotonic(), 0, False
    callbacks = [optuna.study.MaxTrialsCallback(n_trials, states=None)]
    while True:
        if timeout_s > 0 and time.monotonic() - start > timeout_s:
            log(f"--timeout {timeout_s:g} s reached: no new trial")
            break
        slot.acquire()
        try:
            trials = study.get_trials(deepcopy=False)
            waiting = any(t.state == TrialState.WAITING for t in trials)
            if len(trials) >= n_trials and not waiting:
                full = True
                break
            study.optimize(objective, n_trials=1, catch=(TrialFailed,), callbacks=callbacks, gc_after_trial=False, show_progress_bar=False)
            ran += 1
        finally:
            slot.release()
    if full:  # no worker starts another trial: close dead workers' trials here
        close_stale_trials(study, storage, log)
    elif has_heartbeat(storage):
        optuna.storages.fail_stale_trials(study)
    return ran


def close_stale_trials(study, storage, log: Callable[[str], None] = lambda s: None) -> None:
    """For a full study, with a heartbeat: wait at most one grace period (plus a heartbeat) while trials are RUNNING,
    marking those of dead workers FAIL as soon as their heartbeat is older than the grace period,
    so that the study does not end with a dead worker's trial RUNNING forever. Trials of live
    workers just finish on their own (this worker stops waiting for them at the deadline)."""
    if not has_heartbeat(storage):
        return
    interval, grace = storage.get_heartbeat_interval(), storage.grace_period or 1
    deadline = time.monotonic() + grace + interval
    while True:
        optuna.storages.fail_stale_trials(study)
        running = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
        if not running or time.monotonic() > deadline:
            break
        log(f"{len(running)} trial(s) still RUNNING: checking their heartbeats until the grace period is over")
        time.sleep(min(interval, max(0.0, deadline - time.monotonic())) or 0.1)
