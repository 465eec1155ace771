"""The search spaces: which training fields a trial samples, and from which distributions.

``table2``: the base DDPG + HER hyperparameters of Table 2 of the paper (plus the action L2 weight
of baselines HER); ``noise``: the sigmas of one exploration strategy (Eqs. 12-15: type1
``sigma_single``, type2 ``sigma_rotation_rad`` + ``sigma_extension_m``, type3 ``param_sigma``,
type4 ``ou_sigma_extension_m``), the paper's second search; ``all``: both. :func:`suggest` samples
them with a trial's public ``suggest_*`` calls.
"""

from __future__ import annotations

from optuna.distributions import BaseDistribution, CategoricalDistribution, FloatDistribution, IntDistribution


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
