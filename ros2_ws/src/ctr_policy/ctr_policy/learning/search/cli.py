"""``python -m ctr_policy.search``'s command line: parse and check the options, open the study, run a worker.

The training options are ``ctr_policy.learning.train``'s (one per :class:`TrainConfig` field,
:func:`ctr_policy.learning.config.add_field_argument`), absent unless given: a flag fixes a field
for every trial and takes it out of the search space.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import re
import sys
import warnings
from pathlib import Path

import optuna

from ctr_policy.learning.config import TrainConfig, add_field_argument, config_file_defaults, config_problems
from ctr_policy.learning.search.export import finish, print_summary
from ctr_policy.learning.search.objective import OBJECTIVES, SearchObjective, worker_id
from ctr_policy.learning.search.sampler import make_pruner, make_sampler
from ctr_policy.learning.search.slot import TrialSlot
from ctr_policy.learning.search.space import NOISE_SPACES, SPACES, TABLE2_SPACE, describe_space, search_space
from ctr_policy.learning.search.storage import StorageError, hide_password, open_storage, storage_target
from ctr_policy.learning.search.worker import run_worker
from ctr_policy.work_queue import SEARCH_GRACE_PERIOD_S, SEARCH_HEARTBEAT_INTERVAL_S

# TrainConfig fields that the search sets itself (per trial) instead of taking them as flags
NOT_FLAGS = ("out_dir", "resume", "progress")


def _add_train_flags(parser: argparse.ArgumentParser) -> None:
    """``ctr_policy.learning.train``'s flags (``ctr_policy.learning.config.add_field_argument``), absent unless given."""
    group = parser.add_argument_group("training options (fixed for every trial; a searched field given here is fixed too)")
    for f in dataclasses.fields(TrainConfig):
        if f.name not in NOT_FLAGS:
            add_field_argument(group, f, argparse.SUPPRESS)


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
    s.add_argument("--heartbeat-interval", type=int, default=SEARCH_HEARTBEAT_INTERVAL_S,
                   help=f"database storages: seconds between a running trial's heartbeats (default {SEARCH_HEARTBEAT_INTERVAL_S})")
    s.add_argument("--grace-period", type=int, default=SEARCH_GRACE_PERIOD_S,
                   help=f"database storages: a RUNNING trial without a heartbeat for this long is marked FAIL (default {SEARCH_GRACE_PERIOD_S})")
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

    where = str(target) if kind == "journal" else hide_password(target)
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
