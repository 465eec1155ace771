"""Learning-curve benchmark: our learner against Stable-Baselines3 DDPG + HER and TD3 + HER.

    python benchmarks/sample_efficiency.py [--tubes paper2] [--budgets 50000,100000,150000,300000]
        [--seeds 1] [--learners ours,sb3-ddpg,sb3-td3] [--eval-goals 1000] [--eval-seed 7]
        [--ours key=value ...] [--ours-recipe auto|base|...] [--sb3-setup table2|zoo] [--sb3-normalize]
        [--sb3 key=value ...] [--json FILE]

Every learner trains on the same environment (``ctr_sim.envs.env``: the batched env inside our
Trainer, its Gymnasium form ``CtrReachEnv`` for SB3, same tube set, step limits and episode
length), for the same budgets of environment steps, with the same seeds, one torch thread each,
and is scored the same way: :func:`ctr_policy.evaluation.rollout.evaluate_actions` on ``--eval-goals``
held-out goals of ``--eval-seed`` at 1 mm (success = the tip within 1 mm at some step, the
episode stopping there, as policy_node's reach_goal does; the mean / median final error in mm).
Training stops at each budget, is evaluated, and continues; the CPU seconds printed are those of
training up to that budget (``time.process_time`` of this process, evaluations excluded).

Learners:

* ``ours``: :class:`ctr_policy.learning.train.Trainer` with the recipe ``--ours-recipe`` (default ``auto``:
  the default recipe of ``python -m ctr_policy.train`` for the tube count, :mod:`ctr_policy.learning.recipes`;
  ``base``: TrainConfig's defaults, what every figure of this benchmark before issue #32 used) and
  ``total_steps`` = the largest budget (so schedules that follow the budget see the whole run), plus
  ``--ours key=value`` overrides (e.g. ``--ours tolerance_decay_steps=90000``).
* ``sb3-ddpg``: SB3 DDPG with HerReplayBuffer (future strategy, 4 sampled goals) and the paper's
  Table 2 values: buffer 10 000 (``--sb3-buffer-size``), batch 256, gamma 0.95, tau 0.001,
  learning rate 1e-3 for actor and critic, 3 x 128 hidden; exploration: the paper's best
  strategy, type 2 Gaussian noise (sigma 0.025 rad, 0.00065 m per step, in normalised units).
  Table 2's random exploration (0.294) has no SB3 counterpart and is left out. One gradient step
  per environment step (SB3's default), ``learning_starts`` = our warm-up (2400 steps).
* ``sb3-td3``: the same with SB3 TD3 (twin critics, target-policy noise 0.2 clipped at 0.5,
  policy delay 2).
* ``sb3-sac``: SB3 SAC + HER (entropy coefficient ``auto``; no action noise).

``--sb3-setup zoo`` replaces the Table 2 values by RL-Baselines3-Zoo's HER hyperparameters
(``hyperparams/her.yml``, parking-v0 / FetchReach-v1: buffer 1e6, batch 256, gamma 0.95, learning rate
1e-3, 3 x 256, Gaussian action noise 0.2 for DDPG / TD3, ``learning_starts`` 1000, SB3's default tau
0.005) and turns on observation normalisation; ``--sb3-normalize`` turns it on with either setup:
SB3's ``VecNormalize`` on every observation key (running mean / std, no reward normalisation), as
baselines' HER normalises its inputs. Evaluation feeds the policy the normalised observation.
``--sb3 key=value`` overrides one of the setup's values for the peer search (keys: those of ``TABLE2`` / ``ZOO``
below plus ``noise_std``; ``net_arch`` as ``256,256``), e.g. ``--sb3 net_arch=128,128,128 --sb3 noise_std=0.1``.

The replay buffer holds min(setup's size, largest budget) transitions: a buffer never full within the
run drops nothing, so this is the same algorithm as RL-Zoo's 1e6, without SB3's HerReplayBuffer
scanning a million empty slots per sample (about 8 % of a zoo run's time).

Output: one line per learner, seed and budget, a summary table (mean over seeds), and with
``--json`` every figure. Needs stable-baselines3 (pinned in requirements/python.txt).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import time

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import torch  # noqa: E402

from ctr_policy.learning.config import TrainConfig  # noqa: E402
from ctr_policy.evaluation.rollout import evaluate_actions  # noqa: E402
from ctr_sim.envs.env import CtrReachEnv  # noqa: E402
from ctr_sim.core.limits import StepLimits  # noqa: E402

LEARNERS = ("ours", "sb3-ddpg", "sb3-td3", "sb3-sac")
TABLE2 = {"buffer_size": 10_000, "batch_size": 256, "gamma": 0.95, "tau": 0.001, "learning_rate": 1e-3, "net_arch": [128, 128, 128],
          "n_sampled_goal": 4}
# RL-Baselines3-Zoo's HER hyperparameters (hyperparams/her.yml: parking-v0's "her paper" DDPG / TD3 / SAC blocks, FetchReach-v1's
# learning_starts and normalize); tau is SB3's default for TD3 and SAC (none given there).
ZOO = {"buffer_size": 1_000_000, "batch_size": 256, "gamma": 0.95, "tau": 0.005, "learning_rate": 1e-3, "net_arch": [256, 256, 256],
       "n_sampled_goal": 4, "noise_std": 0.2, "learning_starts": 1000, "normalize": True}


SB3_KEYS = {"buffer_size": int, "batch_size": int, "gamma": float, "tau": float, "learning_rate": float, "n_sampled_goal": int,
            "noise_std": float, "learning_starts": int, "net_arch": lambda v: [int(x) for x in v.split(",")]}


def parse_key_values(pairs, flag: str, converters: dict) -> dict:
    """``KEY=VALUE`` pairs of ``flag`` as typed values (``converters[key](value)``); a clear error naming the key or value."""
    out = {}
    for pair in pairs:
        key, _, value = pair.partition("=")
        key = key.strip().replace("-", "_")
        if key not in converters:
            raise SystemExit(f"{flag} {pair!r}: not one of {', '.join(converters)}")
        try:
            out[key] = converters[key](value)
        except ValueError:
            raise SystemExit(f"{flag} {pair!r}: {value!r} is not a valid {key}") from None
    return out


def parse_sb3_overrides(pairs) -> dict:
    return parse_key_values(pairs, "--sb3", SB3_KEYS)


def score(act, tubes, args) -> dict:
    result = evaluate_actions(act, tubes, goals=args.eval_goals, seed=args.eval_seed, tolerance_m=1e-3)
    return {k: result[k] for k in ("success_rate", "mean_error_mm", "median_error_mm", "held_success_rate")}


def parse_overrides(pairs) -> dict:
    """``--ours FIELD=VALUE`` pairs as TrainConfig field values."""
    defaults = TrainConfig()
    converters = {}
    for field in dataclasses.fields(TrainConfig):
        kind = type(getattr(defaults, field.name))
        converters[field.name] = (lambda v: v.lower() in ("1", "true", "yes")) if kind is bool else kind
    return parse_key_values(pairs, "--ours", converters)


def ours_config(seed: int, budgets, args, overrides: dict, out_dir: str) -> TrainConfig:
    """Our learner's config: the recipe ``--ours-recipe`` for the tube set, the run's budget and seed, then ``--ours``."""
    from ctr_policy.learning.recipes import resolve_recipe

    _, recipe, _ = resolve_recipe(args.ours_recipe, args.tubes)
    recipe.pop("total_steps", None)  # the benchmark's largest budget instead
    return TrainConfig(**{**recipe, "tubes": args.tubes, "total_steps": max(budgets), "seed": seed, "threads": 1, "progress": False,
                          "out_dir": out_dir, **overrides})


def run_ours(seed: int, budgets, args, overrides: dict):
    """Yield (budget, cpu_s, scores) for our Trainer, stopping at each budget."""
    from ctr_policy.learning.train import Trainer

    with tempfile.TemporaryDirectory(prefix="sample_efficiency_") as out_dir:
        config = ours_config(seed, budgets, args, overrides, out_dir)
        trainer = Trainer(config)
        cpu = 0.0
        for budget in budgets:
            t0 = time.process_time()
            while trainer.env_steps < budget:  # the loop of Trainer.run without its logging and checkpoints
                before = trainer.env_steps
                trainer.collect_episodes()
                if trainer.env_steps >= config.warmup_steps:
                    trainer.train_batch(int(round(config.updates_per_step * (trainer.env_steps - before))))
            cpu += time.process_time() - t0
            actor = trainer.agent.policy_actor
            yield budget, trainer.env_steps, cpu, score(lambda o, g: trainer.agent.act(o, g, actor=actor), trainer.env.tubes, args)


def build_sb3(kind: str, seed: int, budgets, args):
    """``(model, act, tubes)``: SB3 DDPG / TD3 / SAC + HER with Table 2's or RL-Zoo's values and ``args.sb3_overrides``,
    and the deterministic action function the evaluation calls (normalising as trained)."""
    from stable_baselines3 import DDPG, SAC, TD3, HerReplayBuffer
    from stable_baselines3.common.noise import NormalActionNoise
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    raw = CtrReachEnv(tubes=args.tubes)
    n = raw.tubes.n_tubes
    limits = StepLimits.preset("release")
    config = TrainConfig()
    zoo = args.sb3_setup == "zoo"
    values = {**(ZOO if zoo else {**TABLE2, "buffer_size": args.sb3_buffer_size, "learning_starts": config.warmup_steps}),
              **args.sb3_overrides}
    values["buffer_size"] = min(values["buffer_size"], max(budgets))  # never full: the same algorithm, less scanning
    normalize = args.sb3_normalize or zoo
    if "noise_std" in values:
        sigma = np.full(2 * n, values["noise_std"])
    else:  # the paper's best exploration, type 2 Gaussian noise, in normalised action units
        sigma = np.tile([config.sigma_rotation_rad / limits.rotation_rad, config.sigma_extension_m / limits.extension_m], n)
    vec_norm = VecNormalize(DummyVecEnv([lambda: raw]), norm_obs=True, norm_reward=False, gamma=values["gamma"]) if normalize else None
    common = dict(
        replay_buffer_class=HerReplayBuffer,
        replay_buffer_kwargs={"n_sampled_goal": values["n_sampled_goal"], "goal_selection_strategy": "future"},
        buffer_size=values["buffer_size"], batch_size=values["batch_size"], gamma=values["gamma"],
        tau=values["tau"], learning_rate=values["learning_rate"], policy_kwargs={"net_arch": values["net_arch"]},
        learning_starts=values["learning_starts"], seed=seed, device="cpu", verbose=0,
    )
    noise = NormalActionNoise(np.zeros(2 * n), sigma)
    train_env = vec_norm if vec_norm is not None else raw  # without normalisation: as before (SB3 wraps it itself)
    if kind == "sb3-ddpg":
        model = DDPG("MultiInputPolicy", train_env, action_noise=noise, **common)
    elif kind == "sb3-td3":
        model = TD3("MultiInputPolicy", train_env, action_noise=noise, policy_delay=2, target_policy_noise=0.2, target_noise_clip=0.5, **common)
    else:
        model = SAC("MultiInputPolicy", train_env, ent_coef="auto", **common)

    def act(obs, goal):
        observation = {"observation": obs, "achieved_goal": obs[:, -3:], "desired_goal": goal}
        if vec_norm is not None:  # the statistics as trained so far, not updated by the evaluation
            observation = vec_norm.normalize_obs(observation)
        action, _ = model.predict(observation, deterministic=True)
        return action

    return model, act, raw.tubes


def run_sb3(kind: str, seed: int, budgets, args):
    """Yield (budget, cpu_s, scores) for an SB3 learner of :func:`build_sb3`, stopping at each budget."""
    model, act, tubes = build_sb3(kind, seed, budgets, args)
    cpu = 0.0
    for budget in budgets:
        t0 = time.process_time()
        model.learn(total_timesteps=budget - model.num_timesteps, reset_num_timesteps=False, progress_bar=False)
        cpu += time.process_time() - t0
        yield budget, model.num_timesteps, cpu, score(act, tubes, args)


def write_json(args, budgets, seeds, overrides, load, rows) -> None:
    """Every figure so far to ``--json`` (if given), with the run's settings (``auto`` resolved to the recipe it
    chose: the default changes as better recipes are measured); rewritten whole after each budget."""
    if not args.json:
        return
    from ctr_policy.learning.recipes import resolve_recipe

    report = {"tubes": args.tubes, "budgets": budgets, "seeds": seeds, "eval_goals": args.eval_goals, "eval_seed": args.eval_seed,
              "ours_overrides": overrides, "ours_recipe": args.ours_recipe, "ours_recipe_resolved": resolve_recipe(args.ours_recipe, args.tubes)[0],
              "sb3_setup": args.sb3_setup,
              "sb3_normalize": args.sb3_normalize or args.sb3_setup == "zoo", "sb3_buffer_size": args.sb3_buffer_size,
              "sb3_overrides": args.sb3_overrides, "cpu_count": os.cpu_count(), "loadavg_start": load, "loadavg_end": os.getloadavg(),
              "complete": len(rows) == len(budgets) * len(seeds) * len(args.learners.split(",")), "rows": rows}
    tmp = f"{args.json}.tmp"
    with open(tmp, "w") as f:
        json.dump(report, f, indent=2)
    os.replace(tmp, args.json)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper2")
    parser.add_argument("--budgets", default="50000,100000,150000,300000", help="environment steps, comma-separated")
    parser.add_argument("--seeds", default="1", help="comma-separated seeds")
    parser.add_argument("--learners", default=",".join(LEARNERS))
    parser.add_argument("--eval-goals", type=int, default=1000)
    parser.add_argument("--eval-seed", type=int, default=7)
    parser.add_argument("--sb3-buffer-size", type=int, default=TABLE2["buffer_size"], help="SB3 replay size (Table 2: 10000)")
    parser.add_argument("--ours", action="append", default=[], metavar="FIELD=VALUE", help="TrainConfig override for our learner")
    parser.add_argument("--ours-recipe", default="auto", help="our learner's recipe (ctr_policy.learning.recipes; default auto, "
                        "the train command's default; base: TrainConfig's defaults, as this benchmark before issue #32)")
    parser.add_argument("--sb3-setup", choices=("table2", "zoo"), default="table2",
                        help="SB3 values: table2 (the paper's) or zoo (RL-Baselines3-Zoo's HER hyperparameters, with normalisation)")
    parser.add_argument("--sb3-normalize", action="store_true", help="SB3: VecNormalize on the observations (always on with zoo)")
    parser.add_argument("--sb3", action="append", default=[], metavar="KEY=VALUE", help="override one SB3 value (peer search)")
    parser.add_argument("--json", default="", help="write every figure to this JSON file")
    args = parser.parse_args()
    budgets = sorted(int(b) for b in args.budgets.split(","))
    seeds = [int(s) for s in args.seeds.split(",")]
    learners = [name.strip() for name in args.learners.split(",")]
    for name in learners:
        if name not in LEARNERS:
            raise SystemExit(f"--learners: {name!r} is not one of {LEARNERS}")
    overrides = parse_overrides(args.ours)
    args.sb3_overrides = parse_sb3_overrides(args.sb3)
    torch.set_num_threads(1)
    load = os.getloadavg()
    print(f"sample efficiency on {args.tubes}, budgets {budgets}, seeds {seeds}, {args.eval_goals} held-out goals of seed "
          f"{args.eval_seed} at 1 mm; {os.cpu_count()} CPUs, load average {load[0]:.2f}", flush=True)
    rows = []
    for name in learners:
        for seed in seeds:
            runs = run_ours(seed, budgets, args, overrides) if name == "ours" else run_sb3(name, seed, budgets, args)
            for budget, steps, cpu, result in runs:
                row = {"learner": name, "seed": seed, "budget": budget, "env_steps": steps, "cpu_s": round(cpu, 1), **result}
                rows.append(row)
                write_json(args, budgets, seeds, overrides, load, rows)  # after every budget: a stopped run keeps what it measured
                print(f"  {name:8s} seed {seed} {budget:7d} steps: success {result['success_rate'] * 100:5.1f} %, mean / median "
                      f"{result['mean_error_mm']:.2f} / {result['median_error_mm']:.2f} mm, CPU {cpu:7.1f} s", flush=True)
    print("\nmean over seeds: success % (CPU s)")
    print("| learner | " + " | ".join(f"{b // 1000}k" for b in budgets) + " |")
    print("|---|" + "---|" * len(budgets))
    for name in learners:
        cells = []
        for budget in budgets:
            sel = [r for r in rows if r["learner"] == name and r["budget"] == budget]
            cells.append(f"{np.mean([r['success_rate'] for r in sel]) * 100:.1f} ({np.mean([r['cpu_s'] for r in sel]):.0f})")
        print(f"| {name} | " + " | ".join(cells) + " |")
    write_json(args, budgets, seeds, overrides, load, rows)
    return 0


if __name__ == "__main__":
    sys.exit(main())
