"""Training hyperparameters in one dataclass; each field's help text doubles as the CLI help.

Defaults follow Table 2 of the paper except where a field says "override", with the reason.
TrainConfig is the one home of the learner's defaults: DdpgSettings (ctr_policy.learning.ddpg)
takes its defaults from these fields, and the exploration ones come from
ctr_policy.learning.exploration_defaults, the table NoiseSettings uses too.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
from dataclasses import dataclass, field

from ctr_policy.learning import exploration_defaults as exploration


def _f(default, help_text: str):
    return field(default=default, metadata={"help": help_text})


@dataclass
class TrainConfig:
    """Hyperparameters of one DDPG + HER training run."""

    tubes: str = _f("paper2", "tube set: paper2 / paper3 / paper4 (Table 1) or a YAML file")
    step_preset: str = _f("release", "per-step limits: 'release' (5 deg, 1 mm; authors' released envs) or 'paper' (5 deg, 0.1 mm)")
    episode_steps: int = _f(0, "steps per episode (0 = the preset's default: 150 release, 1100 paper)")
    noise_type: str = _f("type4", "exploration: type1 (one-sigma Gaussian), type2 (per-joint Gaussian), type3 (adaptive parameter noise), type4 (Ornstein-Uhlenbeck)")
    total_steps: int = _f(500_000, "environment steps to train for")
    num_envs: int = _f(8, "robots stepped together in one NumPy call")
    seed: int = _f(1, "seed of the environment, the networks and the replay sampling")
    buffer_size: int = _f(1_000_000, "replay capacity in transitions (override of Table 2's 10000, which holds only 67 episodes)")
    batch_size: int = _f(256, "minibatch size (Table 2)")
    gamma: float = _f(0.99, "discount (override of Table 2's 0.95, whose return is flat for goals 40+ steps away; the pilot figures are in docs/learning.md)")
    tau: float = _f(0.01, "Polyak rate of the target networks (override of Table 2's 0.001; why: docs/learning.md)")
    learning_rate: float = _f(1e-3, "actor and critic Adam learning rate (Table 2)")
    lr_decay_start_steps: int = _f(0, "from this many env steps on, decay the learning rates linearly to lr_final_scale x at total_steps (0 = constant rates; addition to the paper)")
    lr_final_scale: float = _f(0.1, "learning-rate factor reached at total_steps when lr_decay_start_steps > 0")
    hidden_sizes: str = _f("128,128,128", "hidden layer widths of actor and critic (Table 2)")
    future_k: int = _f(4, "HER future goals per real goal, k (Table 2)")
    random_eps: float = _f(0.294, "probability of a uniformly random action (Table 2: 29.4 %)")
    action_l2: float = _f(1.0, "weight of the action L2 penalty in the actor loss (baselines HER; not in Table 2)")
    action_l2_preactivation: bool = _f(False, "apply the action L2 penalty to the actor's pre-tanh output (keeps a gradient on saturated actions; addition to the paper)")
    twin_critics: bool = _f(True, "two critics, Bellman target from their minimum (TD3's clipped double Q; addition to the paper: a single critic over-valued states stuck at a joint constraint, see docs/learning.md)")
    target_policy_noise: float = _f(0.0, "TD3 target-policy smoothing: std of the Gaussian noise on the target actor's action, normalised units (0 = off; TD3 uses 0.2; addition to the paper)")
    target_noise_clip: float = _f(0.5, "clip of the target-policy noise (normalised units; TD3: 0.5)")
    policy_delay: int = _f(1, "critic updates per actor and target update (1 = DDPG; TD3 uses 2; addition to the paper)")
    policy_average_tau: float = _f(0.0, "keep an exponential moving average of the actor's weights at this rate per actor update, and evaluate and save it instead of the actor (0 = off; weight averaging, addition to the paper)")
    goal_delta_input: bool = _f(True, "also feed the goal-minus-tip vector to the networks (addition to the paper)")
    fine_delta_scale_m: float = _f(0.002, "also feed tanh((goal - tip) / scale): millimetre resolution near the goal (0 = off; addition to the paper)")
    extension_window_input: bool = _f(False, "also feed each extension's place in its feasible window of Eqs. 4-5, in [-1, 1] (addition to the paper; off by default, see docs/learning.md)")
    updates_per_step: float = _f(0.5, "gradient updates per environment step, done after every batch of episodes")
    warmup_steps: int = _f(2_400, "environment steps collected before the first update")
    sigma_single: float = _f(exploration.SIGMA_SINGLE, "type 1 sigma (normalised action units)")
    sigma_rotation_rad: float = _f(exploration.SIGMA_ROTATION_RAD, "type 2/4 rotation sigma (rad per step)")
    sigma_extension_m: float = _f(exploration.SIGMA_EXTENSION_M, "type 2 extension sigma (m per step)")
    ou_sigma_extension_m: float = _f(exploration.OU_SIGMA_EXTENSION_M, "type 4 extension sigma (m per step)")
    ou_theta: float = _f(exploration.OU_THETA, "type 4 mean-reversion rate")
    param_sigma: float = _f(exploration.PARAM_SIGMA, "type 3 initial weight std and target action distance (normalised units)")
    param_adapt_updates: int = _f(50, "type 3: adapt sigma once every this many gradient updates (stable-baselines' param_noise_adaption_interval; 0 = the legacy rule of param_adapt_interval)")
    param_adapt_interval: int = _f(10, "type 3, legacy rule (only with param_adapt_updates 0): adapt sigma once every this many episode batches; it adapted sigma about 8 times in a 100k-step run, and reproduces the type-3 cells trained before 2026-12-20")
    param_noise_layer_norm: bool = _f(True, "type 3: a LayerNorm after every hidden layer of the actor, as Plappert et al. (2017) (False: the plain actor of types 1, 2 and 4)")
    tolerance_schedule: str = _f("exponential", "goal tolerance schedule: constant, linear or exponential (the paper trains at a constant 1 mm and proposes a decay)")
    tolerance_initial_mm: float = _f(10.0, "training goal tolerance at step 0 (mm; paper: constant 1 mm)")
    tolerance_final_mm: float = _f(1.0, "training goal tolerance at the end of the decay (mm)")
    tolerance_decay_steps: int = _f(0, "environment steps over which the tolerance decays (0 = tolerance_decay_fraction x total_steps, so the curriculum follows the run's budget; the shipped policies used 300000 of 500000)")
    tolerance_decay_fraction: float = _f(0.6, "with tolerance_decay_steps 0: the fraction of total_steps over which the tolerance decays")
    workspace_goal_fraction: float = _f(0.0, "share of the training episodes' goals drawn uniform over the reachable volume (ctr_sim.core.goal_sampling) instead of joint-uniform as the paper (0 = the paper's; addition to the paper, for #10's workspace goals)")
    dr_curvature_scale: float = _f(0.0, "domain randomisation: each training episode batch multiplies every tube's curvature by its own U[1 - s, 1 + s] draw, s in [0, 1) (0 = off; addition to the paper, ctr_sim.envs.randomization)")
    dr_length_offset_mm: float = _f(0.0, "domain randomisation: every tube's length plus its own U[-d, d] draw per episode batch (mm; 0 = off; at most half the smallest length gap or curved length of the tubes)")
    dr_tip_noise_mm: float = _f(0.0, "domain randomisation: std of Gaussian noise per axis on the tip in the policy's observation; rewards and HER goals stay on the true tip (mm; 0 = off)")
    dr_command_delay_steps: int = _f(0, "domain randomisation: each episode batch's commands reach the robot k steps late, k drawn from 0..this (steps; 0 = off; less than the episode length)")
    plant: str = _f("dominant_stiffness", "the simulated robot's kinematic model: dominant_stiffness (the paper's) or cosserat (torsionally compliant; needs tube mechanics, ctr_sim.core.cosserat); training and its evaluations use it")
    dr_manufacturing_error: float = _f(0.0, "domain randomisation on the cosserat plant: each episode batch's robot has every tube's diameters, E, G and curvature times its own U[1 - f, 1 + f] draw (0 = off; ctr_sim.core.plants.manufactured_tubes)")
    init_policy: str = _f("", "start the actor (with its target and weight average) and the input normalisers from this policy file, a policy.pt "
                          "of the same tube count, inputs and widths; the critics start fresh (addition to the paper: adapting a policy "
                          "trained on one plant to another, issue #31)")
    actor_freeze_steps: int = _f(0, "environment steps at the start of the run during which only the critics learn and the actor stays "
                                 "as it is (as loaded by init_policy: a fresh critic's first gradients would undo it; 0 = off)")
    eval_interval: int = _f(25_000, "environment steps between evaluations")
    eval_goals: int = _f(500, "held-out evaluation goals")
    eval_seed: int = _f(20_201_000, "seed of the held-out goal set (disjoint from training draws)")
    eval_tolerance_mm: float = _f(1.0, "success tolerance of the evaluation (mm)")
    checkpoint_interval: int = _f(100_000, "environment steps between checkpoints")
    out_dir: str = _f("", "run folder (default runs/<tubes>-<noise>-seed<seed>)")
    resume: bool = _f(False, "resume from <out_dir>/checkpoint.pt if it exists")
    threads: int = _f(0, "torch intra-op threads (0 = one per CPU core this process may run on; a run repeats bitwise at the same thread count)")
    progress: bool = _f(True, "show a progress bar")

    @property
    def hidden(self) -> tuple[int, ...]:
        return tuple(int(x) for x in self.hidden_sizes.split(",") if x.strip())

    def torch_threads(self) -> int:
        """Torch intra-op threads of the run: ``threads``, or with 0 one per CPU core this process may use."""
        if self.threads > 0:
            return self.threads
        try:
            return max(1, len(os.sched_getaffinity(0)))
        except AttributeError:  # no sched_getaffinity (macOS, Windows)
            return max(1, os.cpu_count() or 1)

    def tolerance_decay_steps_for_run(self) -> int:
        """Steps over which the goal tolerance decays: the explicit value, else a fraction of the budget."""
        if self.tolerance_decay_steps > 0:
            return self.tolerance_decay_steps
        return max(1, int(round(self.tolerance_decay_fraction * self.total_steps)))

    def learning_rate_scale(self, env_steps: int) -> float:
        """Factor on the learning rates after ``env_steps`` steps: 1, then linear to lr_final_scale."""
        start, end = self.lr_decay_start_steps, self.total_steps
        if start <= 0 or env_steps <= start or end <= start:
            return 1.0
        progress = min(1.0, (env_steps - start) / (end - start))
        return 1.0 + progress * (self.lr_final_scale - 1.0)

    def domain_randomization(self):
        """The ``dr_*`` options as a :class:`ctr_sim.envs.randomization.DomainRandomization` (SI units)."""
        from ctr_sim.envs.randomization import DomainRandomization

        return DomainRandomization(curvature_scale_range=self.dr_curvature_scale, length_offset_m=self.dr_length_offset_mm * 1e-3,
                                   tip_noise_m=self.dr_tip_noise_mm * 1e-3, command_delay_steps=self.dr_command_delay_steps,
                                   manufacturing_error=self.dr_manufacturing_error)

    def run_name(self) -> str:
        tubes = self.tubes.replace("/", "_").replace(".yaml", "")
        return f"{tubes}-{self.noise_type}-{self.step_preset}-seed{self.seed}"


# The one home of the mapping from a dataclass field to a command-line option (``--field-name``,
# ctr_policy.learning.train and ctr_policy.search) or a ROS parameter (trainer_node).
FIELD_TYPES = {"bool": bool, "int": int, "float": float, "str": str}


def field_kind(f: dataclasses.Field) -> str:
    """``"bool"``, ``"int"``, ``"float"`` or ``"str"``: the kind of field ``f`` (annotations as types or as strings)."""
    kind = f.type if isinstance(f.type, str) else f.type.__name__
    if kind not in FIELD_TYPES:
        raise TypeError(f"{f.name}: a field given as an option must be bool, int, float or str, not {kind}")
    return kind


def option_name(field_name: str) -> str:
    """The command-line option of a field: ``--field-name``."""
    return "--" + field_name.replace("_", "-")


def add_field_argument(parser, f: dataclasses.Field, default) -> None:
    """Add field ``f`` to ``parser`` (or an argument group) as ``--field-name`` (``--no-field-name`` for a bool),
    with the field's help text and ``default`` (``argparse.SUPPRESS``: absent unless given)."""
    # argparse %-formats help strings: a literal % (as in "29.4 %") must be doubled.
    help_text = (f.metadata.get("help", "") + f" (default: {f.default})").replace("%", "%%")
    if field_kind(f) == "bool":
        parser.add_argument(option_name(f.name), dest=f.name, action=argparse.BooleanOptionalAction, default=default, help=help_text)
    else:
        parser.add_argument(option_name(f.name), dest=f.name, type=FIELD_TYPES[field_kind(f)], default=default, help=help_text)


def add_dataclass_arguments(parser: argparse.ArgumentParser, cls) -> None:
    """Add ``--field-name`` options for every field of dataclass ``cls``."""
    for f in dataclasses.fields(cls):
        add_field_argument(parser, f, f.default)


# The one home of the rules on TrainConfig's values (the command line, configs built in code,
# trainer_node's parameters, grid files and searches all use them).
_INT_MINIMUM = {
    "total_steps": 1, "num_envs": 1, "batch_size": 1, "eval_interval": 1, "eval_goals": 1, "checkpoint_interval": 1,
    "buffer_size": 1, "param_adapt_interval": 1, "threads": 0, "policy_delay": 1,
    "episode_steps": 0, "future_k": 0, "warmup_steps": 0, "seed": 0, "eval_seed": 0, "lr_decay_start_steps": 0,
    "tolerance_decay_steps": 0, "dr_command_delay_steps": 0, "param_adapt_updates": 0, "actor_freeze_steps": 0,
}
_POSITIVE = ("learning_rate", "sigma_single", "sigma_rotation_rad", "sigma_extension_m", "ou_sigma_extension_m", "ou_theta",
             "param_sigma", "tolerance_initial_mm", "tolerance_final_mm", "lr_final_scale", "target_noise_clip", "eval_tolerance_mm")
_NON_NEGATIVE = ("action_l2", "updates_per_step", "target_policy_noise", "fine_delta_scale_m", "dr_length_offset_mm", "dr_tip_noise_mm")
# Upper bounds of the fields above (issue #34: every numeric input has a range): far beyond any run on
# one machine, but a typo (1e30 steps, a 1e6-tube batch, a learning rate of 50) is refused naming the field.
_STEPS_MAX = 2**62  # trainer_node runs with no step budget: total_steps 2**62
_MAXIMUM = {
    "total_steps": _STEPS_MAX, "num_envs": 65_536, "batch_size": 1_048_576, "eval_interval": _STEPS_MAX, "eval_goals": 1_000_000,
    "checkpoint_interval": _STEPS_MAX, "buffer_size": 100_000_000, "param_adapt_interval": 10**9, "threads": 1024,
    "policy_delay": 10_000, "episode_steps": 1_000_000, "future_k": 64, "warmup_steps": _STEPS_MAX, "seed": 2**63 - 1,
    "eval_seed": 2**63 - 1, "lr_decay_start_steps": _STEPS_MAX, "tolerance_decay_steps": _STEPS_MAX, "dr_command_delay_steps": 100_000,
    "param_adapt_updates": 10**9, "actor_freeze_steps": _STEPS_MAX,
    "learning_rate": 1.0, "sigma_single": 10.0, "sigma_rotation_rad": 2 * 3.141592653589793, "sigma_extension_m": 1.0,
    "ou_sigma_extension_m": 1.0, "ou_theta": 1000.0, "param_sigma": 10.0, "tolerance_initial_mm": 1000.0,
    "tolerance_final_mm": 1000.0, "lr_final_scale": 10.0, "target_noise_clip": 10.0, "eval_tolerance_mm": 1000.0,
    "action_l2": 1000.0, "updates_per_step": 1000.0, "target_policy_noise": 10.0, "fine_delta_scale_m": 1.0,
    "dr_length_offset_mm": 1000.0, "dr_tip_noise_mm": 1000.0,
}
_INTERVALS = {  # name: (low, high, low inclusive, high inclusive)
    "random_eps": (0.0, 1.0, True, True), "gamma": (0.0, 1.0, False, True), "tau": (0.0, 1.0, False, True),
    "tolerance_decay_fraction": (0.0, 1.0, False, True), "policy_average_tau": (0.0, 1.0, True, False),
    "dr_curvature_scale": (0.0, 1.0, True, False), "workspace_goal_fraction": (0.0, 1.0, True, True),
    "dr_manufacturing_error": (0.0, 0.5, True, False),
}


def _is_int(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool)


def _is_finite(value) -> bool:
    import math

    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def field_range(name: str) -> tuple[float | None, float | None, bool, bool] | None:
    """``(low, high, low_open, high_open)`` of a numeric field by the rules below (None: no numeric rule).

    For a node's range descriptor (trainer_node declares every field as a parameter)."""
    if name in _INT_MINIMUM:
        return (_INT_MINIMUM[name], _MAXIMUM[name], False, False)
    if name in _POSITIVE:
        return (0.0, _MAXIMUM[name], True, False)
    if name in _NON_NEGATIVE:
        return (0.0, _MAXIMUM[name], False, False)
    if name in _INTERVALS:
        low, high, low_in, high_in = _INTERVALS[name]
        return (low, high, not low_in, not high_in)
    return None


def field_problems(config: TrainConfig) -> dict[str, str]:
    """Every invalid field of ``config``: ``{field name: "must be ..., got ..."}`` (empty when it is valid)."""
    from ctr_policy.learning.noise import NOISE_TYPES
    from ctr_policy.learning.goal_tolerance import SCHEDULE_KINDS
    from ctr_sim.core.limits import STEP_PRESETS_M

    c, problems = config, {}
    for name, choices in (("noise_type", NOISE_TYPES), ("tolerance_schedule", SCHEDULE_KINDS), ("step_preset", tuple(STEP_PRESETS_M)),
                          ("plant", ("dominant_stiffness", "cosserat"))):
        if getattr(c, name) not in choices:
            problems[name] = f"must be one of {', '.join(choices)}, got {getattr(c, name)!r}"
    for name, minimum in _INT_MINIMUM.items():
        value = getattr(c, name)
        if not (_is_int(value) and minimum <= value <= _MAXIMUM[name]):
            problems[name] = f"must be an integer in [{minimum}, {_MAXIMUM[name]:g}], got {value!r}"
    for name in _POSITIVE:
        if not (_is_finite(getattr(c, name)) and 0.0 < getattr(c, name) <= _MAXIMUM[name]):
            problems[name] = f"must be a finite value in (0, {_MAXIMUM[name]:g}], got {getattr(c, name)!r}"
    for name in _NON_NEGATIVE:
        if not (_is_finite(getattr(c, name)) and 0.0 <= getattr(c, name) <= _MAXIMUM[name]):
            problems[name] = f"must be a finite value in [0, {_MAXIMUM[name]:g}], got {getattr(c, name)!r}"
    for name, (low, high, low_in, high_in) in _INTERVALS.items():
        v = getattr(c, name)
        if not (_is_finite(v) and (v >= low if low_in else v > low) and (v <= high if high_in else v < high)):
            problems[name] = f"must be in {'[' if low_in else '('}{low:g}, {high:g}{']' if high_in else ')'}, got {v!r}"
    try:
        widths = [int(x) for x in str(c.hidden_sizes).split(",") if x.strip()]
    except ValueError:
        widths = []
    if not widths or min(widths) < 1:
        problems["hidden_sizes"] = f"must be comma-separated positive widths like '128,128,128', got {c.hidden_sizes!r}"
    if not isinstance(c.init_policy, str):
        problems["init_policy"] = f"must be a policy file path or empty, got {c.init_policy!r}"
    elif c.init_policy:
        problems.update(_init_policy_problems(c))
    if isinstance(c.tubes, str) and c.tubes:
        from ctr_sim.core.tubes import resolve_tubes

        try:
            tubes = resolve_tubes(c.tubes)
        except Exception as exc:  # noqa: BLE001 - any failure to resolve is a bad value
            problems["tubes"] = str(exc)
        else:
            _randomization_problems(c, tubes, problems)
    else:
        problems["tubes"] = f"must be a preset name or a YAML path, got {c.tubes!r}"
    return problems


def _init_policy_problems(c: TrainConfig) -> dict[str, str]:
    """``init_policy``: a readable policy file. Its fit to the run (tube count, inputs, widths) is checked where
    the networks are built (:class:`ctr_policy.learning.train.Trainer`): this rule sees one field at a time
    (trainer_node checks each parameter against TrainConfig's defaults for the others)."""
    from ctr_policy.deploy.policy_io import PolicyFileError, load_policy

    try:
        load_policy(c.init_policy)
    except (OSError, PolicyFileError) as exc:
        return {"init_policy": f"cannot be loaded: {exc}"}
    return {}


def _randomization_problems(c: TrainConfig, tubes, problems: dict[str, str]) -> None:
    """The ``dr_*`` rules that depend on the tube set and the episode length (ctr_sim.envs.randomization's)."""
    from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS
    from ctr_sim.envs.randomization import max_length_offset_m

    bound_mm = max_length_offset_m(tubes) * 1e3
    if "dr_length_offset_mm" not in problems and c.dr_length_offset_mm > bound_mm:
        problems["dr_length_offset_mm"] = (f"must be at most {bound_mm:g} mm for tubes {c.tubes!r} (half the smallest length gap "
                                           f"or curved length), got {c.dr_length_offset_mm!r}")
    if ("workspace_goal_fraction" not in problems and c.workspace_goal_fraction > 0.0
            and _is_finite(c.dr_curvature_scale) and _is_finite(c.dr_length_offset_mm) and (c.dr_curvature_scale > 0.0 or c.dr_length_offset_mm > 0.0)):
        problems["workspace_goal_fraction"] = ("must be 0 with --dr-curvature-scale or --dr-length-offset-mm on: the workspace-goal pool "
                                               "is of the nominal tubes, whose goals a perturbed plant may not reach")
    if "dr_command_delay_steps" not in problems and "episode_steps" not in problems and c.step_preset in DEFAULT_EPISODE_STEPS:
        episode_steps = c.episode_steps or DEFAULT_EPISODE_STEPS[c.step_preset]
        if c.dr_command_delay_steps >= episode_steps:
            problems["dr_command_delay_steps"] = f"must be less than the episode length ({episode_steps} steps), got {c.dr_command_delay_steps!r}"


def config_problems(config: TrainConfig) -> list[str]:
    """Every problem of ``config`` as ``"--flag: ..."`` messages, named as on the command line (empty when valid)."""
    return [f"--{name.replace('_', '-')}: {text}" for name, text in field_problems(config).items()]


def config_file_defaults(path: str) -> dict:
    """Training options from a JSON or YAML file (``--config``): a mapping of TrainConfig fields, and
    optionally ``recipe`` (:mod:`ctr_policy.learning.recipes`). ``path`` may also name a config shipped
    with the package (``paper_table2``)."""
    import json
    import os

    import yaml

    if not os.path.exists(path) and os.sep not in path:
        from ctr_policy.learning.recipes import shipped_config

        path = str(shipped_config(path))
    try:
        text = open(path, encoding="utf-8").read()
        data = json.loads(text) if path.endswith(".json") else yaml.safe_load(text)
    except (OSError, ValueError, yaml.YAMLError) as exc:
        raise ValueError(f"--config {path!r}: cannot be read ({exc})") from None
    if not isinstance(data, dict):
        raise ValueError(f"--config {path!r}: must be a mapping of training options")
    fields = {f.name for f in dataclasses.fields(TrainConfig)} | {"recipe"}
    unknown = sorted(set(data) - fields)
    if unknown:
        raise ValueError(f"--config {path!r}: unknown training options {unknown}")
    return data


def parse_train_args(argv=None) -> tuple[TrainConfig, str]:
    """Parse the ``ctr_policy.learning.train`` command line: ``(config, sentence naming the recipe used)``.

    Values come, lowest first, from TrainConfig's defaults, the recipe (``--recipe``, else the config
    file's ``recipe``, else ``auto``: chosen by the tube count, :mod:`ctr_policy.learning.recipes`), the
    ``--config`` file, and the flags given."""
    from ctr_policy.learning.recipes import AUTO, RECIPE_CHOICES, resolve_recipe

    pre = argparse.ArgumentParser(add_help=False)
    pre.add_argument("--config", default="")
    pre.add_argument("--recipe", default=None)
    pre.add_argument("--tubes", default=None)
    known, _ = pre.parse_known_args(argv)
    parser = argparse.ArgumentParser(description="Train a DDPG + HER policy for a concentric tube robot. Without other flags "
                                     "it uses the best measured recipe for the tube count (printed at the start).")
    parser.add_argument("--config", default="", help="JSON or YAML file of training options (e.g. a search's best_config.json, or a "
                        "shipped one by name: paper_table2 = the paper's Table 2); flags override it")
    parser.add_argument("--recipe", choices=RECIPE_CHOICES, default=AUTO,
                        help="starting values: auto (the best measured recipe for the tube count), "
                             + ", ".join(r for r in RECIPE_CHOICES if r not in (AUTO, "base")) + ", or "
                             "base (TrainConfig's defaults: Table 2 with overrides, 500k steps, the pre-#32 default); "
                             "a --config file and flags override it (default: auto)")
    add_dataclass_arguments(parser, TrainConfig)
    file_values = {}
    if known.config:
        try:
            file_values = config_file_defaults(known.config)
        except ValueError as exc:
            parser.error(str(exc))
    recipe_name = known.recipe or file_values.pop("recipe", None) or AUTO
    file_values.pop("recipe", None)
    tubes = known.tubes or file_values.get("tubes") or TrainConfig.tubes
    try:
        _, recipe_values, note = resolve_recipe(recipe_name, tubes)
    except ValueError as exc:
        parser.error(str(exc))
    parser.set_defaults(**recipe_values)
    parser.set_defaults(**file_values)
    args = vars(parser.parse_args(argv))
    args.pop("config")
    args.pop("recipe")
    config = TrainConfig(**args)
    problems = config_problems(config)
    if problems:
        parser.error(problems[0])
    return config, note


def config_from_args(argv=None) -> TrainConfig:
    """Parse the ``ctr_policy.learning.train`` command line (:func:`parse_train_args`, without the recipe sentence)."""
    return parse_train_args(argv)[0]
