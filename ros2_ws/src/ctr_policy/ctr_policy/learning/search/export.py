"""A search's results: ``trials.csv``, the best trial's ``best_config.json`` and its ``python -m
ctr_policy.train`` command line (``best_command.txt``), and the summary a worker prints.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import shlex
import sys
from pathlib import Path

from optuna.trial import TrialState

from ctr_policy.learning.config import TrainConfig, option_name
from ctr_policy.learning.search.objective import OBJECTIVES
from ctr_policy.storage import atomic_replace, atomic_write_text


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
        flag = option_name(name)
        if isinstance(value, bool):
            parts.append(flag if value else "--no-" + flag[2:])
        else:
            parts += [flag, _train_flag_value(value)]
    return shlex.join(parts)


def best_config(trial) -> dict:
    """The training config of a finished trial, as a run of its own (default run folder, progress bar)."""
    fields = {f.name for f in dataclasses.fields(TrainConfig)}
    config = {k: v for k, v in dict(trial.user_attrs.get("config", {})).items() if k in fields}
    config.update(out_dir="", resume=False, progress=True)
    return config


def write_trials_csv(study, path: Path) -> None:
    """One row per trial: state, value, last evaluation, worker, parameters, why it failed."""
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
    with atomic_replace(path) as tmp, open(tmp, "w", newline="") as fh:
        writer = csv.writer(fh)
        writer.writerow(header)
        writer.writerows(rows)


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
        atomic_write_text(path, json.dumps(config, indent=2) + "\n")
        command = train_command(config)
        atomic_write_text(out_dir / "best_command.txt", command + "\n")
        summary.update(best_trial=best.number, best_value=best.value, best_params=best.params,
                       best_evaluation=best.user_attrs.get("evaluation", {}), best_run_dir=best.user_attrs.get("run_dir", ""),
                       best_config=str(path), train_with_config=train_command(config, path), train_command=command)
    return summary


def print_summary(summary: dict, stream=None) -> None:
    """:func:`finish`'s summary as the lines a worker prints when it ends."""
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
