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
The package, one job a module: :mod:`~ctr_policy.learning.search.space` (the search spaces),
:mod:`~ctr_policy.learning.search.sampler` (sampler and pruner),
:mod:`~ctr_policy.learning.search.storage` (``--storage``), :mod:`~ctr_policy.learning.search.slot`
(the ``--n-trials`` lock), :mod:`~ctr_policy.learning.search.objective` (one trial = one training
run), :mod:`~ctr_policy.learning.search.worker` (a worker's loop),
:mod:`~ctr_policy.learning.search.export` (the result files and summary) and
:mod:`~ctr_policy.learning.search.cli` (the command line); the heartbeat settings are
:mod:`ctr_policy.work_queue`'s, shared with the experiment grid's queue.
"""

from ctr_policy.learning.search.cli import build_parser, main
from ctr_policy.learning.search.export import best_config, finish, print_summary, train_command, write_trials_csv
from ctr_policy.learning.search.objective import (OBJECTIVES, SearchObjective, TrialFailed, drop_checkpoints, objective_value,
                                                  trial_config, worker_id)
from ctr_policy.learning.search.sampler import TrialSeededRandomSampler, make_pruner, make_sampler
from ctr_policy.learning.search.slot import TrialSlot
from ctr_policy.learning.search.space import NOISE_SPACES, SPACES, TABLE2_SPACE, describe_space, search_space, suggest
from ctr_policy.learning.search.storage import StorageError, open_storage, storage_target
from ctr_policy.learning.search.worker import close_stale_trials, run_worker

__all__ = [
    "NOISE_SPACES", "OBJECTIVES", "SPACES", "TABLE2_SPACE", "SearchObjective", "StorageError", "TrialFailed", "TrialSeededRandomSampler",
    "TrialSlot", "best_config", "build_parser", "close_stale_trials", "describe_space", "drop_checkpoints", "finish", "main",
    "make_pruner", "make_sampler", "objective_value", "open_storage", "print_summary", "run_worker", "search_space", "storage_target",
    "suggest", "train_command", "trial_config", "worker_id", "write_trials_csv",
]
