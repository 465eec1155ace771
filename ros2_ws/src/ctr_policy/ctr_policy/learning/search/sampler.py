"""The search's sampler and pruner: random (the paper's) or TPE draws, and the median pruner.

With a seed, :class:`TrialSeededRandomSampler` makes the draws of trial ``n`` depend only on the
seed and ``n``, whichever worker runs it.
"""

from __future__ import annotations

import zlib

import numpy as np
import optuna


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
