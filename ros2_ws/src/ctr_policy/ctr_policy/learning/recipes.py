"""Named training recipes: the option sets measured best so far, and which one a tube count gets.

``python -m ctr_policy.train`` (and ``python -m ctr_policy.fit``) start from a recipe unless told
otherwise: ``--recipe auto`` (the default) picks one by the number of tubes and prints which; a
``--config`` file and explicit flags override the recipe's values. ``--recipe base`` is
:class:`~ctr_policy.learning.config.TrainConfig`'s own defaults (Table 2 with the overrides each
field names, 500k steps): what a plain ``train`` ran before issue #32, and what experiment grids
and searches build on (they pass ``--recipe base``). The paper's Table 2 itself is a shipped config
file, ``ctr_policy/learning/configs/paper_table2.yaml`` (:func:`shipped_config`).

Where each recipe's figures come from (held-out seed 7, 1000 goals, 1 mm, stop at the first success):

* ``td3-3x256-ws05``: the option set of the shipped 2- and 3-tube policies. 100k steps: 99.6 / 99.7 /
  99.2 % (2 tubes, seeds 1-3), 99.8 / 100.0 / 100.0 % (3 tubes), 100.0 / 99.9 / 99.4 % (4 tubes);
  settled 98.8 / 99.5 % (2 / 3 tubes, mean). Timed alone (3 tubes, seed 1, 2 threads, 2026-12-24):
  >= 99 % first at 80.4k steps after 509.7 s (docs/sample_efficiency.md, Round 6 and the targets list).
* ``td3-3x256-ws05-d30``: ``td3-3x256-ws05`` with the tolerance curriculum over the first 30 % of the budget
  (30k of 100k) instead of 60 %, so that a run is already precise half-way: the 2- and 3-tube default since
  2026-12-25 (measured as ``--ours tolerance_decay_steps=30000``, the same schedule at 100k). 2 tubes, seeds 1-3:
  98.0 / 99.7 / 95.8 % at 50k steps and 99.8 / 99.1 / 99.3 % at 100k (``td3-3x256-ws05``: 64.7 / 68.3 / 68.6 % and 99.6 / 99.7 / 99.2 %); 3 tubes, seeds 1-3: 99.2 / 99.3 / 98.8 % at
  50k and 99.8 / 100.0 / 99.9 % at 100k (benchmarks/sample_efficiency.py, results/peer_benchmark/ours_decay30k_*,
  results/recipe_d30/; docs/fit.md, Session 20).
* ``td3-3x256-ws05-d30-b128``: ``td3-3x256-ws05-d30`` with minibatches of 128 instead of 256 (an update costs about
  0.6 x): the 2- and 3-tube default since 2026-12-25 (Session 21). 2 tubes, seeds 1-3: 98.1 / 98.6 / 96.6 % at 50k
  steps and 99.4 / 100.0 / 99.9 % at 100k; 3 tubes 99.3 / 99.0 / 98.8 % at 50k, 99.9 / 99.9 / 100.0 % at 100k.
  Timed alone (seed 1, default flags, both cores): >= 99 % first at 60.0k steps after 258.2 s (3 tubes) and 251.0 s
  (2 tubes) (results/recipe_b128/; docs/fit.md, Session 21).
* ``td3-3x128``: the same TD3 options at Table 2's width, joint-uniform goals. 4 tubes at 100k:
  99.4 / 99.3 / 99.4 % (seeds 1-3), >= 99 % first at 80.4k steps after 184.5-195.8 s alone
  (docs/results/budget100k/five_min_2026-12-20, five_min_2026-12-24). On 2 tubes it reaches only
  96.7 % (mean of 3 seeds). The 4-tube default until 2026-12-25; on workspace-uniform goals it held only
  94.1 % (paper4) and 83.2 % (random_05) with the policy alone (docs/fit.md, Sessions 17-18).
* ``td3-3x128-ws05``: ``td3-3x128`` with half the training goals workspace-uniform (as ``td3-3x256-ws05``);
  the 4-tube default since 2026-12-25, measured on seed 1 of paper4, random_05 and random_06 against
  ``td3-3x128`` (docs/fit.md, Session 19); seeds 2-3 at 100k: 99.7 / 100.0 % (Session 21). Still the 4-tube default.
* ``td3-3x128-ws05-d30``: ``td3-3x128-ws05`` with the curriculum over the first 30 % of the budget. paper4, seeds 1-3:
  99.3 / 99.3 / 99.5 % at 50k steps and 99.3 / 99.8 / 99.9 % at 100k, but on seed 1 the default controller holds only
  98.7 / 98.6 % of joint- / workspace-uniform goals (``td3-3x128-ws05``: 99.6 / 99.6 %) and the policy alone reaches
  95.2 % of workspace-uniform goals (98.5 %), so it is not the default (results/recipe_4tube_d30/; docs/fit.md, Session 21).
"""

from __future__ import annotations

from pathlib import Path

# Options every measured 100k recipe shares (TD3 smoothing and delay, actor weight averaging, action L2 0.1;
# the evaluation cadence of the measured runs, which fixes where steps-to-99 % can be read).
_TD3_100K = {
    "total_steps": 100_000, "eval_interval": 10_000, "eval_goals": 500, "checkpoint_interval": 50_000,
    "target_policy_noise": 0.2, "policy_delay": 2, "policy_average_tau": 0.0002, "action_l2": 0.1,
}

_3X256_WS05 = {**_TD3_100K, "hidden_sizes": "256,256,256", "workspace_goal_fraction": 0.5}
_3X128_WS05 = {**_TD3_100K, "hidden_sizes": "128,128,128", "workspace_goal_fraction": 0.5}
_CURRICULUM_30 = {"tolerance_decay_fraction": 0.3}  # the goal-tolerance curriculum over the first 30 % of the budget

RECIPES: dict[str, dict] = {
    "base": {},
    "td3-3x256-ws05": _3X256_WS05,
    "td3-3x256-ws05-d30": {**_3X256_WS05, **_CURRICULUM_30},
    "td3-3x256-ws05-d30-b128": {**_3X256_WS05, **_CURRICULUM_30, "batch_size": 128},
    "td3-3x128": {**_3X128_WS05, "workspace_goal_fraction": 0.0},
    "td3-3x128-ws05": _3X128_WS05,
    "td3-3x128-ws05-d30": {**_3X128_WS05, **_CURRICULUM_30},
}

RECIPE_NOTES = {
    "base": "TrainConfig's defaults (Table 2 with overrides, 500k steps): the pre-#32 default, kept for reproducing older runs",
    "td3-3x256-ws05": "3 x 256, half workspace-uniform goals, TD3 options, 100k steps: >= 99 % of held-out goals on seeds 1-3 "
                      "of 2, 3 and 4 tubes (the shipped policies' recipe; about 8.5 min alone on 2 cores)",
    "td3-3x256-ws05-d30": "3 x 256, half workspace-uniform goals, TD3 options, the tolerance curriculum over the first 30 % "
                           "of the 100k steps: 95.8-99.7 % of held-out goals at 50k steps and 99.1-100.0 % at 100k on seeds "
                           "1-3 of 2 and 3 tubes; about 8.5 min alone on 2 cores",
    "td3-3x256-ws05-d30-b128": "td3-3x256-ws05-d30 with minibatches of 128 instead of 256, so each update costs about 0.6 x: "
                                "96.6-99.3 % of held-out goals at 50k steps and 99.4-100.0 % at 100k on seeds 1-3 of 2 and 3 tubes; "
                                "99 % first after about 4.3 min alone on 2 cores",
    "td3-3x128": "3 x 128, TD3 options, 100k steps: 99.3-99.4 % on seeds 1-3 of 4 tubes, >= 99 % at 80.4k steps "
                 "in about 3.2 min alone on 2 cores (joint-uniform training goals; the 4-tube default until 2026-12-25)",
    "td3-3x128-ws05": "3 x 128, half workspace-uniform goals, TD3 options, 100k steps: on paper4 99.9 / 98.5 % of joint- / "
                      "workspace-uniform held-out goals (seed 1; td3-3x128: 99.4 / 94.1 %), >= 99 % at 80.4k steps",
    "td3-3x128-ws05-d30": "td3-3x128-ws05 with the tolerance curriculum over the first 30 % of the 100k steps: on paper4 "
                          "99.3-99.5 % of held-out goals at 50k steps and 99.3-99.9 % at 100k (seeds 1-3); weaker than "
                          "td3-3x128-ws05 on workspace-uniform goals and held with policy+fine (seed 1)",
}

AUTO = "auto"
RECIPE_CHOICES = (AUTO, *RECIPES)

# The recipe measured best per tube count; counts not measured take the nearest measured one.
_BY_TUBES = {2: "td3-3x256-ws05-d30-b128", 3: "td3-3x256-ws05-d30-b128", 4: "td3-3x128-ws05"}


def recipe_for_tubes(n_tubes: int) -> tuple[str, str]:
    """``(recipe name, why)`` for a tube set of ``n_tubes`` tubes."""
    if n_tubes in _BY_TUBES:
        return _BY_TUBES[n_tubes], f"measured best for {n_tubes} tubes"
    nearest = min(_BY_TUBES, key=lambda n: (abs(n - n_tubes), -n))
    return _BY_TUBES[nearest], f"{n_tubes} tubes not measured; the recipe of {nearest} tubes"


def resolve_recipe(name: str, tubes: str) -> tuple[str, dict, str]:
    """``(recipe name, option values, sentence saying which and why)`` for ``--recipe name`` and ``--tubes tubes``.

    ``auto`` resolves the tube set (preset or YAML) for its count; if that fails, ``base`` is used and
    the tube set's own error is left to the config's validation (which names ``--tubes``)."""
    if name not in RECIPE_CHOICES:
        raise ValueError(f"--recipe: must be one of {', '.join(RECIPE_CHOICES)}, got {name!r}")
    if name != AUTO:
        return name, dict(RECIPES[name]), f"recipe {name} (given): {RECIPE_NOTES[name]}"
    from ctr_sim.core.tubes import resolve_tubes

    try:
        n_tubes = resolve_tubes(tubes).n_tubes
    except Exception:  # noqa: BLE001 - reported by field_problems with the field's name
        return "base", {}, "recipe base (the tube set did not resolve)"
    chosen, why = recipe_for_tubes(n_tubes)
    return chosen, dict(RECIPES[chosen]), f"recipe {chosen} (auto: {why}): {RECIPE_NOTES[chosen]}"


CONFIG_DIR = Path(__file__).resolve().parent / "configs"


def shipped_config(name: str) -> Path:
    """A config file shipped with the package, by file name or stem (``paper_table2``)."""
    path = CONFIG_DIR / (name if name.endswith((".yaml", ".json")) else name + ".yaml")
    if not path.is_file():
        known = sorted(p.stem for p in CONFIG_DIR.glob("*.yaml"))
        raise ValueError(f"--config {name!r}: no such file, nor a shipped config (shipped: {', '.join(known)})")
    return path
