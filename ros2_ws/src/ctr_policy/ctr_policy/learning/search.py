"""``python -m ctr_policy.search``: Optuna hyperparameter search over training runs.

The paper (Iyengar et al. 2020, "hyperparameter search" paragraph of the method section) found
its base DDPG + HER hyperparameters (Table 2) with "a full hyperparameter search with 1000
trials, 20,000 episodes per trial, a median pruner and a random sampler. The cost function was
negative mean cumulative reward in evaluation" (cost 50.6 on one tube), and then tuned each
exploration strategy's sigmas the same way on two tubes (costs 60.2 type 2, 81.0 type 4, 41.2
type 3). This command reproduces that setup on this package's trainer:

* every trial is one in-process training run, ``Trainer(config).run(on_evaluation=...)``, in
  ``<out-dir>/trial_<number>`` (default ``<out-dir>`` = ``runs/search/<study>``);
* after every periodic evaluation (every ``--eval-interval`` env steps) the objective is reported
  with ``trial.report(value, step=env_steps)``; the median pruner (``--pruner-startup-trials``,
  ``--pruner-warmup-steps`` in env steps; ``--no-prune`` turns it off) stops trials whose best
  value so far is worse than the median of the completed trials at that step;
* ``--objective reward`` (default, the paper's): minimise the cost ``-mean_return`` (Eq. 9 summed
  over the evaluation episode, averaged over the held-out goals: the number of steps spent
  outside the tolerance); ``success``: maximise ``success_rate``; ``error``: minimise
  ``mean_error_mm`` (continuous, so it still ranks runs too short to reach any goal);
  the trial's value is its last evaluation's;
* ``--sampler random`` (default, the paper's) or ``tpe``; with ``--sampler-seed`` the random draws
  of trial ``n`` depend only on the seed and ``n``, whichever worker runs it;
* ``--space``: ``table2`` (the Table 2 rows plus ``action_l2``), ``noise`` (the sigmas of
  ``--noise-type``: type1 ``sigma_single``, type2 ``sigma_rotation_rad`` + ``sigma_extension_m``,
  type3 ``param_sigma``, type4 ``ou_sigma_extension_m``) or ``all`` (both); ``--list-spaces``
  prints the ranges. Every other training option is a fixed flag of ``ctr_policy.learning.train``
  (``--tubes paper2 --total-steps 50000 ...``, or ``--config FILE`` for a file of them); a flag
  naming a searched field fixes it and takes it out of the space.

Workers: start the same command any number of times, on one machine (the default journal file
``runs/search/<study>.journal``) or on several sharing a database (``--storage
postgresql://user@host:5432/db``; any SQLAlchemy URL). ``--n-trials`` is the total over all
workers: each worker takes the next trial only while the study holds fewer (counting every state,
waiting enqueued ones included), under a lock (a PostgreSQL advisory lock, or a file lock next to
a journal / SQLite file) so that concurrent workers never overshoot; ``MaxTrialsCallback(n,
states=None)`` is the same rule for other databases, where two workers finishing at the same
moment may start one trial too many. With a database the storage runs a heartbeat
(``--heartbeat-interval``, ``--grace-period``): a worker that dies in a trial (killed, machine
lost) leaves it RUNNING until another worker, at its next trial, finds its heartbeat older than
the grace period and marks it FAIL (it counts towards ``--n-trials``; it is not retried); a
worker that finds the study full waits at most one grace period for RUNNING trials before it
exits, so the last worker closes a dead one's trial too. A journal file has no heartbeat: a
killed worker's trial stays RUNNING there.

When a worker ends it writes ``<out-dir>/trials.csv``, ``<out-dir>/best_config.json`` (the best
trial's full training config: ``python -m ctr_policy.train --config <out-dir>/best_config.json``
trains it; add e.g. ``--total-steps 2000000`` for the full budget) and ``best_command.txt`` (the
same as one ``python -m ctr_policy.train`` command line), and prints a summary. Trials' replay
checkpoints are deleted when they end (``--keep-checkpoints`` keeps them); ``policy.pt``,
``policy_best.pt``, ``progress.csv`` and ``summary.json`` stay.

Watching a study: ``optuna-dashboard runs/search/<study>.journal`` (the journal file),
``optuna-dashboard sqlite:///runs/search/study.db`` or ``optuna-dashboard
postgresql://user@host:5432/db`` (psycopg 3, SQLAlchemy 2.1's default driver, is pinned; where
only psycopg2 is installed this command switches to it by itself). Each trial's user attributes hold its worker (host:pid), run folder, config and latest
evaluation. See docs/search.md.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import hashlib
import json
import math
import os
import re
import shlex
import shutil
import socket
import sys
import time
import warnings
import zlib
from pathlib import Path
from typing import Callable

import numpy as np
import optuna
from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution, IntDistribution
from optuna.trial import TrialState

from ctr_policy.learning.config import TrainConfig, config_file_defaults, config_problems

# ------------------------------------------------------------------------------------ spaces
# Table 2 of the paper (base hyperparameters of DDPG + HER) plus the action L2 weight of
# baselines HER; ranges cover the paper's values and this package's overrides.
TABLE2_SPACE: dict[str, BaseDistribution] = {
    "learning_rate": FloatDistribution(1e-5, 1e-2, log=True),
    "gamma": CategoricalDistribution([0.9, 0.95, 0.98, 0.99, 0.995, 0.999]),
    "tau": FloatDistribution(1e-4, 5e-2, log=True),
    "batch_size": CategoricalDistribution([32, 64, 128, 256, 512]),
    "buffer_size": CategoricalDistribution([10_000, 100_000, 1_000_000]),
    "random_eps": FloatDistribution(0.0, 0.5),
    "action_l2": FloatDistribution(0.0, 2.0),
    "future_k": IntDistribution(1, 8),
    "hidden_sizes": CategoricalDistribution(["64,64", "128,128", "128,128,128", "256,256,256"]),
}
# The paper's second search: the exploration hyperparameters of each noise type (Eqs. 12-15).
NOISE_SPACES: dict[str, dict[str, BaseDistribution]] = {
    "type1": {"sigma_single": FloatDistribution(0.01, 1.0, log=True)},
    "type2": {"sigma_rotation_rad": FloatDistribution(1e-3, 0.1, log=True),
              "sigma_extension_m": FloatDistribution(1e-5, 2e-3, log=True)},
    "type3": {"param_sigma": FloatDistribution(0.01, 1.0, log=True)},
    "type4": {"ou_sigma_extension_m": FloatDistribution(1e-5, 2e-3, log=True)},
}
SPACES = ("table2", "noise", "all")
OBJECTIVES = {
    # name: (direction, value of an evaluation, what the value is)
    "reward": ("minimize", lambda e: -float(e["mean_return"]), "cost = -mean_return (steps outside the tolerance per episode)"),
    "success": ("maximize", lambda e: float(e["success_rate"]), "success_rate"),
    "error": ("minimize", lambda e: float(e["mean_error_mm"]), "mean_error_mm"),
}
# TrainConfig fields that the search sets itself (per trial) instead of taking them as flags
NOT_FLAGS = ("out_dir", "resume", "progress")


def search_space(space: str, noise_type: str, fixed: set[str] | frozenset = frozenset()) -> dict[str, BaseDistribution]:
    """The distributions of ``space`` for ``noise_type``, without the ``fixed`` fields."""
    if space not in SPACES:
        raise ValueError(f"--space: must be one of {', '.join(SPACES)}, got {space!r}")
    dists: dict[str, BaseDistribution] = {}
    if space in ("table2", "all"):
        dists.update(TABLE2_SPACE)
    if space in ("noise", "all"):
        if noise_type not in NOISE_SPACES:
            raise ValueError(f"--noise-type: must be one of {', '.join(NOISE_SPACES)}, got {noise_type!r}")
        dists.update(NOISE_SPACES[noise_type])
    return {name: d for name, d in dists.items() if name not in fixed}


def suggest(trial, space: dict[str, BaseDistribution]) -> dict:
    """Sample every distribution of ``space`` with the trial's public ``suggest_*`` calls."""
    params = {}
    for name, d in space.items():
        if isinstance(d, FloatDistribution):
            params[name] = trial.suggest_float(name, d.low, d.high, log=d.log, step=d.step)
        elif isinstance(d, IntDistribution):
            params[name] = trial.suggest_int(name, d.low, d.high, log=d.log, step=d.step)
        elif isinstance(d, CategoricalDistribution):
            params[name] = trial.suggest_categorical(name, list(d.choices))
        else:  # pragma: no cover - only the three kinds above are used
            raise TypeError(f"{name}: unsupported distribution {d!r}")
    return params


def describe_space(space: dict[str, BaseDistribution]) -> list[str]:
    lines = []
    for name, d in space.items():
        if isinstance(d, CategoricalDistribution):
            lines.append(f"  {name}: one of {list(d.choices)}")
        else:
            lines.append(f"  {name}: {d.low:g} .. {d.high:g}{' (log)' if d.log else ''}{' integer' if isinstance(d, IntDistribution) else ''}")
    return lines


def objective_value(objective: str, evaluation: dict) -> float:
    """The search value of one evaluation dict (``ctr_policy.evaluation.rollout.evaluate_actions``)."""
    return OBJECTIVES[objective][1](evaluation)


def trial_config(base: TrainConfig, params: dict, run_dir: Path | str) -> TrainConfig:
    """``base`` with the sampled ``params``, the trial's run folder, no progress bar, no resume."""
    return dataclasses.replace(base, **params, out_dir=str(run_dir), progress=False, resume=False)


# ----------------------------------------------------------------------------------- sampler
class TrialSeededRandomSampler(optuna.samplers.BaseSampler):
    """Random sampling whose draw for a parameter depends only on (seed, trial number, name).

    A plain ``RandomSampler(seed)`` in every worker would give all workers the same sequence;
    this one makes trial ``n`` the same whichever worker runs it and in whatever order.
    """

    def __init__(self, seed: int):
        self.seed = int(seed)

    def infer_relative_search_space(self, study, trial):
        return {}

    def sample_relative(self, study, trial, search_space):
        return {}

    def sample_independent(self, study, trial, param_name, param_distribution):
        key = np.random.SeedSequence([self.seed, trial.number, zlib.crc32(param_name.encode())]).generate_state(1)[0]
        return optuna.samplers.RandomSampler(seed=int(key)).sample_independent(study, trial, param_name, param_distribution)


def make_sampler(kind: str, seed: int | None):
    if kind == "random":
        return TrialSeededRandomSampler(seed) if seed is not None else optuna.samplers.RandomSampler()
    sampler = optuna.samplers.TPESampler(seed=seed, constant_liar=True)
    if seed is not None and hasattr(sampler, "_random_sampler"):
        # TPE's start-up trials are random draws: make them per-trial too (else every worker repeats them)
        sampler._random_sampler = TrialSeededRandomSampler(seed)
    return sampler


def make_pruner(args):
    if args.no_prune:
        return optuna.pruners.NopPruner()
    return optuna.pruners.MedianPruner(n_startup_trials=args.pruner_startup_trials, n_warmup_steps=args.pruner_warmup_steps)


# ----------------------------------------------------------------------------------- storage
class StorageError(ValueError):
    """A ``--storage`` value that cannot be used; the message names the flag."""


def _hide_password(url) -> str:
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
        raise StorageError(f"--storage: unknown database kind {url.drivername!r} in {_hide_password(url)!r} "
                           "(e.g. postgresql://, postgresql+psycopg2://, mysql+pymysql://, sqlite:///)") from None
    if url.drivername == "postgresql":
        # SQLAlchemy 2.1 defaults to psycopg 3; fall back to psycopg2 where only that is installed
        import importlib.util

        if importlib.util.find_spec("psycopg") is None and importlib.util.find_spec("psycopg2") is not None:
            url = url.set(drivername="postgresql+psycopg2")
    return "rdb", url


def open_storage(kind: str, target, heartbeat_interval: int, grace_period: int):
    if kind == "journal":
        target.parent.mkdir(parents=True, exist_ok=True)
        return optuna.storages.JournalStorage(optuna.storages.journal.JournalFileBackend(str(target)))
    if target.get_backend_name() == "sqlite" and target.database not in (None, "", ":memory:"):
        Path(target.database).parent.mkdir(parents=True, exist_ok=True)
    last = None
    for attempt in range(3):  # fresh databases: concurrent workers may race creating the tables
        try:
            return optuna.storages.RDBStorage(
                target.render_as_string(hide_password=False), heartbeat_interval=heartbeat_interval, grace_period=grace_period,
                engine_kwargs={"pool_pre_ping": True},
            )
        except Exception as exc:
            last = exc
            time.sleep(1.0 + attempt)
    first = str(last).strip().splitlines()[0] if str(last).strip() else type(last).__name__
    raise StorageError(f"--storage: cannot open {_hide_password(target)!r}: {first}")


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


# --------------------------------------------------------------------------------- objective
class TrialFailed(Exception):
    """A trial that cannot train (invalid config, training error): the trial ends FAIL, the search goes on."""


def worker_id() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def drop_checkpoints(run_dir: Path) -> None:
    """Delete a finished trial's checkpoint units (replay buffers); keep ``policy.pt`` as a plain file."""
    policy = run_dir / "policy.pt"
    if policy.is_symlink():
        target = policy.resolve()
        if target.is_file():
            tmp = run_dir / "policy.pt.copy.tmp"
            shutil.copy2(target, tmp)
            os.replace(tmp, policy)
        else:
            policy.unlink()
    for name in ("checkpoint.pt", "replay.npz"):
        path = run_dir / name
        if path.is_symlink() or path.exists():
            path.unlink()
    shutil.rmtree(run_dir / "checkpoints", ignore_errors=True)


class SearchObjective:
    """The Optuna objective: sample, train in-process, report every evaluation, prune."""

    def __init__(self, base: TrainConfig, space: dict[str, BaseDistribution], objective: str, out_dir: Path,
                 keep_checkpoints: bool = False, on_start: Callable[[], None] | None = None, worker: str | None = None):
        self.base, self.space, self.objective = base, space, objective
        self.out_dir, self.keep_checkpoints, self.on_start = Path(out_dir), keep_checkpoints, on_start
        self.worker = worker or worker_id()

    def __call__(self, trial) -> float:
        if self.on_start is not None:
            self.on_start()  # the trial exists: let the next worker count
        trial.set_user_attr("worker", self.worker)
        try:
            params = suggest(trial, self.space)
            run_dir = self.out_dir / f"trial_{trial.number}"
            config = trial_config(self.base, params, run_dir)
        except (TypeError, ValueError) as exc:
            self._fail(trial, f"parameters do not make a training config: {exc}")
        trial.set_user_attr("run_dir", str(run_dir))
        trial.set_user_attr("config", dataclasses.asdict(config))
        problems = config_problems(config)
        if problems:
            self._fail(trial, "invalid training config: " + "; ".join(problems))
        from ctr_policy.learning.train import Trainer

        last: dict = {}

        def on_evaluation(trainer, evaluation: dict) -> None:
            value = objective_value(self.objective, evaluation)
            last["value"] = value
            trial.set_user_attr("evaluation", {
                "env_steps": int(trainer.env_steps), "success_rate": float(evaluation["success_rate"]),
                "mean_error_mm": float(evaluation["mean_error_mm"]), "mean_return": float(evaluation["mean_return"]),
                "wall_s": round(float(trainer.wall_s), 1),
            })
            trial.report(value, step=int(trainer.env_steps))
            # the final evaluation is never pruned: the run is done, its value counts as COMPLETE
            if trainer.env_steps < config.total_steps and trial.should_prune():
                raise optuna.TrialPruned(f"pruned at {trainer.env_steps} env steps ({self.objective} {value:.6g})")

        try:
            Trainer(config).run(on_evaluation=on_evaluation)
        except optuna.TrialPruned:
            raise
        except Exception as exc:  # a diverged or broken run ends this trial, not the search
            text = str(exc).strip().splitlines()[0][:500] if str(exc).strip() else ""
            self._fail(trial, f"training failed: {type(exc).__name__}: {text}")
        finally:
            if not self.keep_checkpoints and run_dir.is_dir():
                drop_checkpoints(run_dir)
        if "value" not in last:
            self._fail(trial, "training ended without an evaluation")
        return last["value"]

    @staticmethod
    def _fail(trial, reason: str):
        trial.set_user_attr("fail_reason", reason)
        raise TrialFailed(reason)


# ------------------------------------------------------------------------------------ worker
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
    elif isinstance(storage, optuna.storages.RDBStorage) and storage.get_heartbeat_interval():
        optuna.storages.fail_stale_trials(study)
    return ran


def close_stale_trials(study, storage, log: Callable[[str], None] = lambda s: None) -> None:
    """For a full study, with a heartbeat: wait at most one grace period (plus a heartbeat) while trials are RUNNING,
    marking those of dead workers FAIL as soon as their heartbeat is older than the grace period,
    so that the study does not end with a dead worker's trial RUNNING forever. Trials of live
    workers just finish on their own (this worker stops waiting for them at the deadline)."""
    if not (isinstance(storage, optuna.storages.RDBStorage) and storage.get_heartbeat_interval()):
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


# ----------------------------------------------------------------------------------- results
def _train_flag_value(value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


def train_command(config: dict, config_path: Path | None = None) -> str:
    """The ``python -m ctr_policy.train`` command line of ``config`` (flags for the fields that differ from
    TrainConfig's defaults, so ``--recipe base``: the default recipe must not fill in the others)."""
    defaults = dataclasses.asdict(TrainConfig())
    parts = ["python", "-m", "ctr_policy.learning.train"]
    if config_path is not None:
        return shlex.join(parts + ["--config", str(config_path)])
    parts += ["--recipe", "base"]
    for name, value in config.items():
        if name in defaults and value == defaults[name] and type(value) is type(defaults[name]):
            continue
        flag = "--" + name.replace("_", "-")
        if isinstance(value, bool):
            parts.append(flag if value else "--no-" + name.replace("_", "-"))
        else:
            parts += [flag, _train_flag_value(value)]
    return shlex.join(parts)


def best_config(trial) -> dict:
    """The training config of a finished trial, as a run of its own (default run folder, progress bar)."""
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    config = {k: v for k, v in dict(trial.user_attrs.get("config", {})).items() if k in fields}
    config.update(out_dir="", resume=False, progress=True)
    return config


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_trials_csv(study, path: Path) -> None:
    trials = study.get_trials(deepcopy=False)
    names = sorted({name for t in trials for name in t.params})
    header = ["number", "state", "value", "last_step", "success_rate", "mean_error_mm", "mean_return", "duration_s", "worker", *names, "fail_reason"]
    rows = []
    for t in trials:
        ev = t.user_attrs.get("evaluation", {})
        duration = (t.datetime_complete - t.datetime_start).total_seconds() if t.datetime_complete and t.datetime_start else ""
        rows.append([t.number, t.state.name, "" if t.value is None else t.value, "" if t.last_step is None else t.last_step,
                     ev.get("success_rate", ""), ev.get("mean_error_mm", ""), ev.get("mean_return", ""),
                     duration if duration == "" else round(duration, 1), t.user_attrs.get("worker", ""),
                     *[t.params.get(n, "") for n in names], t.user_attrs.get("fail_reason", "")])
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows(rows)
    os.replace(tmp, path)


def finish(study, out_dir: Path, objective: str) -> dict:
    """Write trials.csv, best_config.json and best_command.txt; the summary as a dict."""
    out_dir.mkdir(parents=True, exist_ok=True)
    trials = study.get_trials(deepcopy=False)
    counts = {state.name.lower(): sum(t.state == state for t in trials) for state in TrialState}
    summary: dict = {"study": study.study_name, "trials": len(trials), **counts, "objective": objective,
                     "value": OBJECTIVES[objective][2], "direction": OBJECTIVES[objective][0]}
    write_trials_csv(study, out_dir / "trials.csv")
    summary["trials_csv"] = str(out_dir / "trials.csv")
    complete = [t for t in trials if t.state == TrialState.COMPLETE and t.value is not None and math.isfinite(t.value)]
    if complete:
        best = min(complete, key=lambda t: t.value) if OBJECTIVES[objective][0] == "minimize" else max(complete, key=lambda t: t.value)
        config = best_config(best)
        path = out_dir / "best_config.json"
        _atomic_write(path, json.dumps(config, indent=2) + "\n")
        command = train_command(config)
        _atomic_write(out_dir / "best_command.txt", command + "\n")
        summary.update(best_trial=best.number, best_value=best.value, best_params=best.params,
                       best_evaluation=best.user_attrs.get("evaluation", {}), best_run_dir=best.user_attrs.get("run_dir", ""),
                       best_config=str(path), train_with_config=train_command(config, path), train_command=command)
    return summary


def print_summary(summary: dict, stream=None) -> None:
    p = lambda s="": print(s, file=stream or sys.stdout)  # noqa: E731
    p(f"study {summary['study']}: {summary['trials']} trials: {summary['complete']} complete, {summary['pruned']} pruned, "
      f"{summary['fail']} failed, {summary['running']} running, {summary['waiting']} waiting")
    if "best_trial" not in summary:
        p("no trial completed: no best_config.json written")
        return
    p(f"best trial {summary['best_trial']}: {summary['objective']} value {summary['best_value']:.6g} ({summary['value']}, {summary['direction']})")
    ev = summary.get("best_evaluation") or {}
    if ev:
        p(f"  its last evaluation: success_rate {ev.get('success_rate', float('nan')):.3f}, mean_error_mm {ev.get('mean_error_mm', float('nan')):.3f}, "
          f"mean_return {ev.get('mean_return', float('nan')):.2f} at {ev.get('env_steps', '?')} env steps")
    p("  params: " + ", ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in summary["best_params"].items()))
    p(f"best config: {summary['best_config']}")
    p(f"train it:    {summary['train_with_config']}")
    p(f"or:          {summary['train_command']}")
    p(f"all trials:  {summary['trials_csv']}")


# --------------------------------------------------------------------------------------- CLI
def _add_train_flags(parser: argparse.ArgumentParser) -> None:
    """``ctr_policy.learning.train``'s flags (as ``ctr_policy.learning.config.add_dataclass_arguments``), absent unless given."""
    group = parser.add_argument_group("training options (fixed for every trial; a searched field given here is fixed too)")
    for f in dataclasses.fields(TrainConfig):
        if f.name in NOT_FLAGS:
            continue
        flag = "--" + f.name.replace("_", "-")
        help_text = (f.metadata.get("help", "") + f" (default: {f.default})").replace("%", "%%")
        if f.type in (bool, "bool"):
            group.add_argument(flag, dest=f.name, action=argparse.BooleanOptionalAction, default=argparse.SUPPRESS, help=help_text)
        else:
            kind = {"int": int, "float": float, "str": str}.get(f.type if isinstance(f.type, str) else f.type.__name__, str)
            group.add_argument(flag, dest=f.name, type=kind, default=argparse.SUPPRESS, help=help_text)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m ctr_policy.search", usage="%(prog)s [search options] [training options of ctr_policy.learning.train]",
        description="Optuna hyperparameter search over ctr_policy training runs (see docs/search.md).",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="examples:\n  python -m ctr_policy.search --space noise --noise-type type2 --n-trials 100 --total-steps 100000\n"
               "  python -m ctr_policy.search --study-name s1 --storage postgresql://me@db-host:5432/optuna --n-trials 1000   # on each machine\n"
               "  optuna-dashboard runs/search/<study>.journal")
    s = parser.add_argument_group("search")
    s.add_argument("--study-name", default="", help="study name (default: <tubes>-<noise-type>-<space>-<objective>); letters, digits, . _ -")
    s.add_argument("--storage", default="", help="SQLAlchemy URL shared by workers (postgresql://user@host:5432/db, sqlite:///file.db) "
                   "or a journal file (*.journal / *.log); default runs/search/<study>.journal")
    s.add_argument("--n-trials", type=int, default=100, help="trials of the study in total, over all its workers, every state counted (default 100; the paper: 1000)")
    s.add_argument("--timeout", type=float, default=0.0, help="this worker starts no trial after this many seconds (0 = no limit)")
    s.add_argument("--sampler", choices=("random", "tpe"), default="random", help="random (the paper's) or tpe (default random)")
    s.add_argument("--sampler-seed", type=int, default=None, help="seed: trial n gets the same random parameters whichever worker runs it")
    s.add_argument("--pruner-startup-trials", type=int, default=5, help="median pruner: completed trials before pruning starts (default 5)")
    s.add_argument("--pruner-warmup-steps", type=int, default=0, help="median pruner: no pruning before this many env steps (default 0)")
    s.add_argument("--no-prune", action="store_true", help="no pruning: every trial trains to --total-steps")
    s.add_argument("--objective", choices=tuple(OBJECTIVES), default="reward",
                   help="reward: minimise -mean_return (the paper's cost); success: maximise success_rate; error: minimise mean_error_mm")
    s.add_argument("--space", default="table2", help=f"search space: {', '.join(SPACES)} (default table2; --list-spaces shows them)")
    s.add_argument("--list-spaces", action="store_true", help="print the search spaces and exit")
    s.add_argument("--enqueue", action="append", default=[], metavar="JSON",
                   help="enqueue a trial with these parameters, e.g. '{\"learning_rate\": 0.001}' (repeatable; skipped if the study has it)")
    s.add_argument("--out-dir", default="", help="folder of the trial runs and results (default runs/search/<study>)")
    s.add_argument("--keep-checkpoints", action="store_true", help="keep each trial's checkpoint (replay buffer); default: deleted when the trial ends")
    s.add_argument("--heartbeat-interval", type=int, default=60, help="database storages: seconds between a running trial's heartbeats (default 60)")
    s.add_argument("--grace-period", type=int, default=180, help="database storages: a RUNNING trial without a heartbeat for this long is marked FAIL (default 180)")
    s.add_argument("--progress", action=argparse.BooleanOptionalAction, default=True, help="Optuna's per-trial log lines (--no-progress: warnings only)")
    s.add_argument("--config", default="", help="JSON or YAML file of training options (e.g. a best_config.json); flags override it")
    _add_train_flags(parser)
    return parser


def _study_name(args, base: TrainConfig) -> str:
    if args.study_name:
        return args.study_name
    tubes = Path(base.tubes).stem if base.tubes.endswith((".yaml", ".yml")) else base.tubes
    return re.sub(r"[^A-Za-z0-9._-]", "_", f"{tubes}-{base.noise_type}-{args.space}-{args.objective}")


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.list_spaces:
        for name in ("table2",):
            print(f"{name}:")
            print("\n".join(describe_space(TABLE2_SPACE)))
        for noise_type, space in NOISE_SPACES.items():
            print(f"noise (--noise-type {noise_type}):")
            print("\n".join(describe_space(space)))
        print("all: table2 and noise together")
        return 0
    if args.space not in SPACES:
        parser.error(f"--space: unknown search space {args.space!r}; choose from {', '.join(SPACES)}")
    if args.n_trials < 1:
        parser.error(f"--n-trials: must be >= 1, got {args.n_trials}")
    if args.heartbeat_interval < 1 or args.grace_period < 1:
        parser.error(f"--heartbeat-interval and --grace-period: must be >= 1 s, got {args.heartbeat_interval} and {args.grace_period}")
    if args.grace_period <= args.heartbeat_interval:
        parser.error(f"--grace-period: must exceed --heartbeat-interval ({args.heartbeat_interval} s), got {args.grace_period}")
    if args.pruner_startup_trials < 0 or args.pruner_warmup_steps < 0:
        parser.error("--pruner-startup-trials and --pruner-warmup-steps: must be >= 0")
    if args.timeout < 0:
        parser.error(f"--timeout: must be >= 0, got {args.timeout}")
    if args.study_name and not re.fullmatch(r"[A-Za-z0-9._-]+", args.study_name):
        parser.error(f"--study-name: use letters, digits, '.', '_' and '-' only (it names folders), got {args.study_name!r}")

    # the fixed training options: --config file, then explicit flags
    train_fields = {f.name for f in dataclasses.fields(TrainConfig)}
    values: dict = {}
    if args.config:
        try:
            values.update(config_file_defaults(args.config))
        except ValueError as exc:
            parser.error(str(exc))
    explicit = {k: v for k, v in vars(args).items() if k in train_fields and k not in NOT_FLAGS}
    values.update(explicit)
    for name in NOT_FLAGS:
        values.pop(name, None)
    base = TrainConfig(**values)
    problems = config_problems(base)
    if problems:
        parser.error(problems[0])
    try:
        space = search_space(args.space, base.noise_type, fixed=set(explicit))
    except ValueError as exc:
        parser.error(str(exc))
    if not space:
        parser.error(f"--space {args.space}: every parameter is fixed by a flag; nothing to search")
    enqueued = []
    for text in args.enqueue:
        try:
            params = json.loads(text)
        except ValueError as exc:
            parser.error(f"--enqueue: not JSON ({exc}): {text!r}")
        if not isinstance(params, dict) or set(params) - set(space):
            parser.error(f"--enqueue: must be a JSON object of searched parameters ({', '.join(space)}), got {text!r}")
        enqueued.append(params)

    study_name = _study_name(args, base)
    try:
        kind, target = storage_target(args.storage, study_name)
    except StorageError as exc:
        parser.error(str(exc))
    out_dir = Path(args.out_dir or Path("runs/search") / study_name)

    optuna.logging.set_verbosity(optuna.logging.INFO if args.progress else optuna.logging.WARNING)
    warnings.filterwarnings("ignore", category=optuna.exceptions.ExperimentalWarning)
    log = (lambda s: print(f"[search {worker_id()}] {s}", file=sys.stderr, flush=True)) if args.progress else (lambda s: None)
    try:
        storage = open_storage(kind, target, args.heartbeat_interval, args.grace_period)
    except StorageError as exc:
        parser.error(str(exc))
    slot = TrialSlot(kind, target, study_name)
    direction = OBJECTIVES[args.objective][0]
    slot.acquire()  # creating the study and enqueueing: one worker at a time
    try:
        study = optuna.create_study(study_name=study_name, storage=storage, direction=direction, load_if_exists=True,
                                    sampler=make_sampler(args.sampler, args.sampler_seed), pruner=make_pruner(args))
        attrs = study.user_attrs
        if study.direction.name.lower() != direction or attrs.get("objective", args.objective) != args.objective:
            parser.error(f"--objective: study {study_name!r} was created with objective {attrs.get('objective', '?')!r} "
                         f"({study.direction.name.lower()}), this worker has {args.objective!r}; use another --study-name")
        if attrs.get("space", args.space) != args.space or attrs.get("noise_type", base.noise_type) != base.noise_type:
            parser.error(f"--space/--noise-type: study {study_name!r} searches {attrs.get('space')!r} with {attrs.get('noise_type')!r}, "
                         f"this worker {args.space!r} with {base.noise_type!r}; use another --study-name")
        for key, value in (("objective", args.objective), ("space", args.space), ("noise_type", base.noise_type)):
            if key not in attrs:
                study.set_user_attr(key, value)
        for params in enqueued:
            study.enqueue_trial(params, skip_if_exists=True)
    finally:
        slot.release()

    where = str(target) if kind == "journal" else _hide_password(target)
    fixed = sorted(set(explicit) & set(search_space(args.space, base.noise_type)))
    log(f"study {study_name!r} in {where} ({slot.kind}); {len(study.trials)} of {args.n_trials} trials exist; runs in {out_dir}")
    log(f"searching {', '.join(space)} with the {args.sampler} sampler, objective {args.objective} ({OBJECTIVES[args.objective][2]}, {direction})"
        + (f"; fixed by flags: {', '.join(fixed)}" if fixed else ""))
    objective = SearchObjective(base, space, args.objective, out_dir, keep_checkpoints=args.keep_checkpoints)
    try:
        ran = run_worker(study, objective, args.n_trials, slot, args.timeout, log, storage)
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        ran = -1
    log(f"this worker ran {ran} trial(s)" if ran >= 0 else "stopped")
    summary = finish(study, out_dir, args.objective)
    print_summary(summary)
    return 0 if "best_trial" in summary else 1


if __name__ == "__main__":
    sys.exit(main())
