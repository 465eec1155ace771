"""The Optuna objective: one trial is one in-process training run, reported at each evaluation.

The value of an evaluation (``--objective``): ``reward``, the paper's cost ``-mean_return`` (Eq. 9
summed over the evaluation episode, averaged over the held-out goals: the steps spent outside the
tolerance); ``success``, ``success_rate``; ``error``, ``mean_error_mm``. The median pruner may
stop a trial after any evaluation but the last.
"""

from __future__ import annotations

import dataclasses
import os
import shutil
import socket
from pathlib import Path
from typing import Callable

import optuna
from optuna.distributions import BaseDistribution

from ctr_policy.learning.config import TrainConfig, config_problems
from ctr_policy.learning.search.space import suggest
from ctr_policy.storage import atomic_replace


OBJECTIVES = {
    # name: (direction, value of an evaluation, what the value is)
    "reward": ("minimize", lambda e: -float(e["mean_return"]), "cost = -mean_return (steps outside the tolerance per episode)"),
    "success": ("maximize", lambda e: float(e["success_rate"]), "success_rate"),
    "error": ("minimize", lambda e: float(e["mean_error_mm"]), "mean_error_mm"),
}


def objective_value(objective: str, evaluation: dict) -> float:
    """The search value of one evaluation dict (``ctr_policy.evaluation.rollout.evaluate_actions``)."""
    return OBJECTIVES[objective][1](evaluation)


def trial_config(base: TrainConfig, params: dict, run_dir: Path | str) -> TrainConfig:
    """``base`` with the sampled ``params``, the trial's run folder, no progress bar, no resume."""
    return dataclasses.replace(base, **params, out_dir=str(run_dir), progress=False, resume=False)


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
            with atomic_replace(policy, suffix=".copy.tmp") as tmp:
                shutil.copy2(target, tmp)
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
