"""``python -m ctr_policy.train``: DDPG + HER training of a reaching policy, readable top to bottom.

One training loop (:meth:`Trainer.run`) for every robot: a batch of ``num_envs`` episodes is
collected in lock step on a :class:`TrainingEnv` (exploration: random actions with probability
``random_eps``, otherwise the actor plus the configured noise of Eqs. 12-15); the episodes go to
the HER buffer and the normalisers (:meth:`Trainer.store_episodes`, also the path of episodes read
from bags); then ``updates_per_step`` gradient updates per collected step are made, on HER batches
rewarded (Eq. 9) at the curriculum's current tolerance. What differs between runs is in the
:class:`TrainingHooks` given to :meth:`Trainer.run`: :class:`StepBudgetHooks` (the default: the
batched NumPy simulator to ``total_steps``, a held-out evaluation every ``eval_interval`` steps,
checkpoints, progress bar) or trainer_node's (:class:`ctr_policy.nodes.trainer_node.GraphHooks`:
one robot over ROS, bags, episode budget, signals).

Outputs in the run folder (simulated runs): ``progress.csv`` and TensorBoard event files with the
same columns (``tensorboard --logdir <run folder>``), ``learning_curve.png``,
``config.json``, ``policy.pt`` (weights only, for deployment), ``policy_best.pt`` (the policy of
the best evaluation so far), ``checkpoint.pt`` (+ ``replay.npz``) for resuming; all written atomically.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import json
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Protocol

import numpy as np
import torch

from ctr_policy.learning.checkpoint_io import CheckpointError, load_checkpoint_state, load_replay, save_unit
from ctr_policy.learning.config import TrainConfig, config_problems, parse_train_args
from ctr_policy.deploy.file_checks import NonFiniteError, require_finite
from ctr_policy.learning.ddpg import DdpgAgent, DdpgSettings
from ctr_policy.evaluation.rollout import evaluate_actions
from ctr_policy.learning.her_buffer import HerReplayBuffer
from ctr_policy.learning.tb_log import ScalarLog
from ctr_policy.learning.noise import AdaptiveParameterNoise, NoiseSettings, make_action_noise
from ctr_policy.deploy.policy_io import load_policy, policy_payload, save_policy
from ctr_policy.storage import atomic_replace
from ctr_sim.envs.env import BatchedCtrReach
from ctr_policy.learning.goal_tolerance import GoalToleranceSchedule
from ctr_sim.core.limits import StepLimits
from ctr_sim.envs.randomization import RandomizedCtrReach
from ctr_sim.core.tubes import TubeSet

CSV_FIELDS = [
    "env_steps", "episodes", "updates", "wall_s", "train_tolerance_mm", "train_success_rate",
    "eval_success_rate", "eval_mean_error_mm", "eval_std_error_mm", "eval_median_error_mm",
    "eval_held_success_rate", "eval_held_mean_error_mm",
    "eval_online_success_rate", "eval_online_mean_error_mm",
    "critic_loss", "actor_loss", "param_noise_sigma", "steps_per_s",
]


class TrainingEnv(Protocol):
    """What :class:`Trainer` trains on: ``num_envs`` robots whose episodes start and end in lock step.

    :class:`ctr_sim.envs.env.BatchedCtrReach` (simulated; :class:`ctr_sim.envs.randomization.RandomizedCtrReach`
    with domain randomisation) and
    :class:`ctr_policy.nodes.trainer_node.GraphEnv` (one robot over the ROS graph) implement it.
    Observations are the Dict of :mod:`ctr_sim.envs.env` (Eq. 2 + tip, achieved and desired goal, m).
    """

    tubes: TubeSet
    n_tubes: int
    num_envs: int
    obs_dim: int
    action_dim: int
    max_episode_steps: int
    step_preset: str
    limits: StepLimits
    goal_tolerance_m: float  # Eq. 9's delta for the reward and ``is_success``; set by the trainer
    alpha_rad: np.ndarray  # (num_envs, n) joints, saved in checkpoints
    beta_m: np.ndarray
    np_random: np.random.Generator  # its draws (goals, joints) are saved in checkpoints

    def reset(self) -> dict[str, np.ndarray]: ...

    def step(self, actions: np.ndarray) -> tuple: ...

    def set_joints(self, alpha_rad: np.ndarray, beta_m: np.ndarray) -> None: ...


def simulated_env(c: TrainConfig) -> BatchedCtrReach:
    """The simulated :class:`TrainingEnv` of ``c``: the batched simulator, or with any ``dr_*`` option on,
    :class:`ctr_sim.envs.randomization.RandomizedCtrReach` (a new perturbed plant every episode batch)."""
    kwargs = {"num_envs": c.num_envs, "step_preset": c.step_preset, "max_episode_steps": c.episode_steps or None, "seed": c.seed,
              "workspace_goal_fraction": c.workspace_goal_fraction}
    if c.plant != "dominant_stiffness":
        kwargs["plant"] = c.plant
    randomization = c.domain_randomization()
    if randomization.enabled:
        return RandomizedCtrReach(c.tubes, randomization, **kwargs)
    return BatchedCtrReach(c.tubes, **kwargs)


class TrainingHooks:
    """Where training runs differ, around the one loop of :meth:`Trainer.run` (all no-ops here).

    ``start`` runs before the first batch (resume, outputs, connections), ``done`` decides when the
    run ends, ``before_collect`` / ``after_collect`` / ``after_update`` surround each collected
    batch, and ``finish(trainer, exc)`` ends the run, also when the loop raised ``exc`` (it
    re-raises what it does not handle) and returns the run's summary.
    """

    def start(self, trainer: "Trainer") -> None:
        pass

    def done(self, trainer: "Trainer") -> bool:
        return True

    def before_collect(self, trainer: "Trainer") -> None:
        pass

    def after_collect(self, trainer: "Trainer", collected: int) -> None:
        pass

    def after_update(self, trainer: "Trainer", collected: int) -> None:
        pass

    def finish(self, trainer: "Trainer", exc: BaseException | None) -> dict:
        if exc is not None:
            raise exc
        return {}


class Trainer:
    """State of one training run on ``env`` (default: the batched simulator of ``config``, :func:`simulated_env`;
    with a ``dr_*`` option on, domain-randomised, evaluated on the nominal plant); :meth:`run` trains."""

    def __init__(self, config: TrainConfig, env: TrainingEnv | None = None):
        problems = config_problems(config)
        if problems:  # a config built in code gets the command line's checks
            raise ValueError("training config: " + "; ".join(problems))
        self.config = c = config
        torch.set_num_threads(c.torch_threads())
        torch.manual_seed(c.seed)
        self.rng = np.random.default_rng(c.seed)
        if env is None:
            env = simulated_env(c)
        elif c.domain_randomization().enabled:
            raise ValueError("training config: --dr-*: domain randomisation perturbs the simulator Trainer builds itself; "
                             f"it cannot be applied to the given env ({type(env).__name__})")
        elif c.workspace_goal_fraction > 0.0:
            raise ValueError("training config: --workspace-goal-fraction: draws the goals of the simulator Trainer builds itself; "
                             f"the given env ({type(env).__name__}) draws its own")
        self.env = env
        self.schedule = GoalToleranceSchedule(c.tolerance_schedule, c.tolerance_initial_mm * 1e-3, c.tolerance_final_mm * 1e-3, c.tolerance_decay_steps_for_run())
        window_lengths_m = self.env.tubes.lengths_m if c.extension_window_input else ()
        self.settings = DdpgSettings.from_config(c, window_lengths_m)
        self.agent = DdpgAgent(env.obs_dim, 3, env.action_dim, self.settings)
        if c.init_policy:  # a warm start (adaptation to another plant); a resumed run's checkpoint replaces it
            try:
                initial = load_policy(c.init_policy)
                if initial.n_tubes != env.n_tubes:
                    raise ValueError(f"it is a policy of {initial.n_tubes} tubes, the run's robot has {env.n_tubes}")
                self.agent.load_actor(initial)
            except (OSError, ValueError) as exc:
                raise ValueError(f"training config: --init-policy: {c.init_policy!r} does not fit this run: {exc}") from None
        self.buffer = HerReplayBuffer(env.obs_dim, 3, env.action_dim, env.max_episode_steps, c.buffer_size, future_k=c.future_k, seed=c.seed + 1)
        self.action_noise = make_action_noise(c.noise_type, env.n_tubes, env.limits.rotation_rad, env.limits.extension_m,
                                              NoiseSettings.from_config(c), self.rng)
        self.param_noise = None
        if c.noise_type == "type3":
            gen = torch.Generator().manual_seed(c.seed + 2)
            self.param_noise = AdaptiveParameterNoise(c.param_sigma, c.param_sigma, gen)
        self.out_dir = Path(c.out_dir or f"runs/{c.run_name()}")
        self.env_steps = 0
        self.episodes = 0
        self.updates = 0
        self.wall_s = 0.0
        self.rows: list[dict] = []
        self.last_losses = (float("nan"), float("nan"))
        self.recent_success: list[float] = []
        self.best_success = -1.0
        self.last_evaluation: dict = {}
        self.resumed_from_steps: int | None = None  # the checkpoint's env_steps when resumed
        self.scalar_log: ScalarLog | None = None  # TensorBoard events beside progress.csv, opened at the first row
        self.tolerance_m = self.schedule.tolerance_m(self.env_steps)  # Eq. 9's delta of the current batch (m)

    # ----------------------------------------------------------------- collection
    def collect_episodes(self) -> None:
        """One batch of ``num_envs`` episodes with exploration, stored in the replay buffer."""
        env, c = self.env, self.config
        t_max = env.max_episode_steps
        self.tolerance_m = env.goal_tolerance_m = self.schedule.tolerance_m(self.env_steps)
        obs = env.reset()
        n = env.num_envs
        ep_obs = np.empty((n, t_max + 1, env.obs_dim), np.float32)
        ep_ag = np.empty((n, t_max + 1, 3), np.float32)
        ep_g = np.empty((n, t_max, 3), np.float32)
        ep_a = np.empty((n, t_max, env.action_dim), np.float32)
        if self.action_noise is not None:
            self.action_noise.reset(n)
        explorer = self.param_noise.perturbed_copy(self.agent.actor) if self.param_noise else None
        warm = self.env_steps < c.warmup_steps
        for t in range(t_max):
            ep_obs[:, t], ep_ag[:, t], ep_g[:, t] = obs["observation"], obs["achieved_goal"], obs["desired_goal"]
            if warm:
                action = self.rng.uniform(-1.0, 1.0, (n, env.action_dim))
            else:
                action = self.agent.act(obs["observation"], obs["desired_goal"], actor=explorer)
                if self.action_noise is not None:
                    action = self.action_noise(action)
                random_rows = self.rng.random(n) < c.random_eps
                action[random_rows] = self.rng.uniform(-1.0, 1.0, (int(random_rows.sum()), env.action_dim))
            ep_a[:, t] = action
            obs, _, _, _, info = env.step(action)
        ep_obs[:, t_max], ep_ag[:, t_max] = obs["observation"], obs["achieved_goal"]
        self.store_episodes(ep_obs, ep_ag, ep_g, ep_a)
        self.env_steps += n * t_max
        self.episodes += n
        self.recent_success = (self.recent_success + list(info["is_success"].astype(float)))[-100:]

    def store_episodes(self, obs: np.ndarray, achieved: np.ndarray, goal: np.ndarray, action: np.ndarray) -> None:
        """Whole episodes into the HER buffer and the normalisers: collected ones and ones read from bags.

        obs (E, T+1, o), achieved (E, T+1, 3), goal (E, T, 3), action (E, T, a); the normaliser
        statistics come from relabelled samples of the new episodes (as baselines HER)."""
        index = self.buffer.add_episodes(obs, achieved, goal, action)
        sample = self.buffer.sample(len(obs) * self.buffer.episode_steps, self.tolerance_m, episodes=index)
        self.agent.features.update(sample.obs, sample.achieved, sample.goal)

    # ------------------------------------------------------------------ learning
    def train_batch(self, count: int) -> None:
        """``count`` DDPG updates on HER-relabelled minibatches."""
        critic_loss = actor_loss = None
        self.agent.set_learning_rate_scale(self.config.learning_rate_scale(self.env_steps))
        every = self.config.param_adapt_updates
        for _ in range(count):
            critic_loss, actor_loss = self.agent.update(self.buffer.sample(self.config.batch_size, self.tolerance_m),
                                                        update_actor=self.env_steps >= self.config.actor_freeze_steps)
            self.updates += 1
            if self.param_noise is not None and every > 0 and self.updates % every == 0:
                self.adapt_param_noise()
        if critic_loss is not None:
            self.last_losses = (float(critic_loss), float(actor_loss))
        if self.param_noise is not None and every == 0 and self.episodes // self.env.num_envs % self.config.param_adapt_interval == 0:
            self.adapt_param_noise()

    def adapt_param_noise(self) -> None:
        """One step of type 3's sigma adaptation (Eq. 15), measured on a replay minibatch."""
        batch = self.buffer.sample(self.config.batch_size, self.tolerance_m)
        x, *_ = self.agent.batch_tensors(batch)
        self.param_noise.adapt(self.agent.actor, x)

    def evaluate(self, actor=None) -> dict:
        """The held-out evaluation of ``actor`` (default: the one that is saved, ``agent.policy_actor``)."""
        c = self.config
        actor = actor if actor is not None else self.agent.policy_actor
        return evaluate_actions(
            lambda obs, goal: self.agent.act(obs, goal, actor=actor), self.env.tubes, goals=c.eval_goals, seed=c.eval_seed,
            tolerance_m=c.eval_tolerance_mm * 1e-3, step_preset=c.step_preset, episode_steps=self.env.max_episode_steps,
            **({"plant": c.plant} if c.plant != "dominant_stiffness" else {}),
        )

    # --------------------------------------------------------------- persistence
    def policy_payload(self, evaluation: dict | None = None) -> dict:
        env = self.env
        return policy_payload(
            self.agent.features, self.agent.policy_actor, env.tubes.to_dict(),
            {"step_preset": env.step_preset, "episode_steps": env.max_episode_steps,
             **({"plant": self.config.plant} if self.config.plant != "dominant_stiffness" else {}),
             "rotation_step_rad": env.limits.rotation_rad, "extension_step_m": env.limits.extension_m},
            self.settings.hidden_sizes, self.settings.layer_norm,
            extra={"config": dataclasses.asdict(self.config), "env_steps": self.env_steps, "evaluation": evaluation or {}},
        )

    def save_checkpoint(self, evaluation: dict | None = None) -> None:
        """``checkpoint.pt``, ``replay.npz`` and ``policy.pt`` (with ``evaluation``, default the latest)
        as one atomic unit (:func:`ctr_policy.learning.checkpoint_io.save_unit`). Refuses non-finite tensors
        (:class:`NonFiniteError` naming the tensor) before anything is written."""
        state = {
            "agent": self.agent.state_dict(), "env_steps": self.env_steps, "episodes": self.episodes, "updates": self.updates,
            "wall_s": self.wall_s, "rows": self.rows, "config": dataclasses.asdict(self.config),
            "param_sigma": self.param_noise.sigma if self.param_noise else 0.0,
            "env_joints": (torch.as_tensor(self.env.alpha_rad), torch.as_tensor(self.env.beta_m)),
            "rng": {"numpy": json.dumps(self.rng.bit_generator.state), "env": json.dumps(self.env.np_random.bit_generator.state),
                    "buffer": json.dumps(self.buffer.rng.bit_generator.state), "torch": torch.get_rng_state()},
        }
        if isinstance(self.env, RandomizedCtrReach):  # its own generators and the current plant
            state["rng"]["randomization"] = self.env.randomization_state()
        state["replay_episodes_added"] = self.buffer.episodes_added
        replay = self.buffer.state_dict()
        policy = self.policy_payload(self.last_evaluation if evaluation is None else evaluation)
        where = f"checkpoint of {str(self.out_dir)!r}: refusing to save"
        require_finite(state["agent"], where, "agent")
        require_finite(replay, where, "replay")
        require_finite({"actor": policy["actor"], "features": policy["features"]}, where, "policy")
        save_unit(self.out_dir, f"step_{self.env_steps:012d}", {
            "checkpoint.pt": lambda path: torch.save(state, path),
            "replay.npz": lambda path: np.savez(path, **replay),
            "policy.pt": lambda path: save_policy(policy, path),
        }, info={"env_steps": self.env_steps, "episodes": self.episodes, "replay_episodes_added": self.buffer.episodes_added})

    def open_run_folder(self) -> bool:
        """Create the run folder and, with ``config.resume``, resume from its checkpoint; whether it resumed."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        return bool(self.config.resume and self.load_checkpoint())

    def load_checkpoint(self) -> bool:
        """Resume from the run folder's verified checkpoint unit; False if there is none.

        Raises :class:`CheckpointError` naming the file and the field for anything malformed,
        truncated, inconsistent or not plain data (loaded with ``weights_only=True``)."""
        loaded = load_checkpoint_state(self.out_dir)
        if loaded is None:
            return False
        unit, state = loaded
        mismatch = config_mismatch(state.get("config"), self.config)
        if mismatch:
            raise CheckpointError(f"checkpoint {str(unit / 'checkpoint.pt')!r}: written by a run with other training options "
                                  f"({mismatch}); resume with the saved options (config.json) or use another out_dir")
        replay = load_replay(unit / "replay.npz", self.buffer)
        expected = state.get("replay_episodes_added")  # absent in checkpoints written before the unit layout
        if expected is not None and int(replay["meta"][2]) != int(expected):
            raise CheckpointError(f"replay {str(unit / 'replay.npz')!r}: {int(replay['meta'][2])} episodes added, "
                                  f"checkpoint.pt was written with {int(expected)} (files of different saves)")
        try:
            self._apply_checkpoint(state, replay)
        except (KeyError, TypeError, ValueError, RuntimeError, AttributeError, IndexError) as exc:
            raise CheckpointError(f"checkpoint {str(unit / 'checkpoint.pt')!r}: does not fit this configuration or is "
                                  f"malformed ({type(exc).__name__}: {str(exc).splitlines()[0][:300] if str(exc) else ''})") from None
        return True

    def _apply_checkpoint(self, state: dict, replay: dict) -> None:
        self.agent.load_state_dict(state["agent"])
        self.env_steps, self.episodes, self.updates = state["env_steps"], state["episodes"], state["updates"]
        self.wall_s, self.rows = state["wall_s"], state["rows"]
        self.resumed_from_steps = int(self.env_steps)
        self.best_success = max((float(r["eval_success_rate"]) for r in self.rows), default=-1.0)
        if self.param_noise:
            self.param_noise.sigma = state["param_sigma"]
        if isinstance(self.env, RandomizedCtrReach) and "randomization" in state["rng"]:
            self.env.load_randomization_state(state["rng"]["randomization"])  # before the joints: they are projected onto its plant
        alpha, beta = state["env_joints"]
        self.env.set_joints(alpha.numpy(), beta.numpy())
        self.rng.bit_generator.state = json.loads(state["rng"]["numpy"])
        self.env.np_random.bit_generator.state = json.loads(state["rng"]["env"])
        self.buffer.rng.bit_generator.state = json.loads(state["rng"]["buffer"])
        torch.set_rng_state(state["rng"]["torch"])
        self.buffer.load_state_dict(replay)
        self.tolerance_m = self.schedule.tolerance_m(self.env_steps)

    def write_log(self) -> None:
        with atomic_replace(self.out_dir / "progress.csv") as tmp, open(tmp, "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=CSV_FIELDS)
            writer.writeheader()
            writer.writerows(self.rows)
        if self.rows:  # the newest row as TensorBoard scalars of the same names (ctr_policy.learning.tb_log)
            if self.scalar_log is None and self.resumed_from_steps is not None:
                # resumed: TensorBoard drops every earlier event (an interrupted run may have logged rows past its
                # checkpoint, or missed its last row), and the checkpoint's rows are logged again, so the events equal the CSV
                self.scalar_log = ScalarLog(self.out_dir, purge_step=0)
                for row in self.rows[:-1]:
                    self.scalar_log.write(row)
            elif self.scalar_log is None:
                self.scalar_log = ScalarLog(self.out_dir)
            self.scalar_log.write(self.rows[-1])
        from ctr_policy.learning.plotting import plot_learning_curve

        plot_learning_curve(self.rows, self.out_dir / "learning_curve.png", title=self.config.run_name())

    # ---------------------------------------------------------------------- loop
    def log_evaluation(self, steps_per_s: float) -> dict:
        evaluation = self.last_evaluation = self.evaluate()
        # with weight averaging, the online actor too, for comparison (it is not saved)
        online = self.evaluate(self.agent.actor) if self.agent.actor_average is not None else {}
        row = {
            "env_steps": self.env_steps, "episodes": self.episodes, "updates": self.updates, "wall_s": round(self.wall_s, 1),
            "train_tolerance_mm": self.env.goal_tolerance_m * 1e3, "train_success_rate": float(np.mean(self.recent_success or [0.0])),
            "eval_success_rate": evaluation["success_rate"], "eval_mean_error_mm": evaluation["mean_error_mm"],
            "eval_std_error_mm": evaluation["std_error_mm"], "eval_median_error_mm": evaluation["median_error_mm"],
            "eval_held_success_rate": evaluation["held_success_rate"], "eval_held_mean_error_mm": evaluation["held_mean_error_mm"],
            "eval_online_success_rate": online.get("success_rate", ""), "eval_online_mean_error_mm": online.get("mean_error_mm", ""),
            "critic_loss": self.last_losses[0], "actor_loss": self.last_losses[1],
            "param_noise_sigma": self.param_noise.sigma if self.param_noise else "", "steps_per_s": round(steps_per_s, 1),
        }
        self.rows.append(row)
        self.write_log()
        # Keep the best policy by the evaluation set (a validation set: report on another seed).
        if evaluation["success_rate"] > self.best_success:
            self.best_success = evaluation["success_rate"]
            save_policy(self.policy_payload(evaluation), self.out_dir / "policy_best.pt")
        return evaluation

    def run(self, hooks: TrainingHooks | None = None, on_evaluation=None) -> dict:
        """The training loop: until ``hooks.done``, collect a batch, then update; ``hooks.finish``'s summary.

        ``hooks`` default to :class:`StepBudgetHooks` (``on_evaluation`` is passed to them).
        """
        hooks = hooks if hooks is not None else StepBudgetHooks(on_evaluation)
        c = self.config
        try:
            hooks.start(self)
            while not hooks.done(self):
                hooks.before_collect(self)
                before = self.env_steps
                self.collect_episodes()
                collected = self.env_steps - before
                hooks.after_collect(self, collected)
                if self.env_steps >= c.warmup_steps:
                    self.train_batch(int(round(c.updates_per_step * collected)))
                hooks.after_update(self, collected)
        except BaseException as exc:  # noqa: BLE001 - the hooks decide; finish re-raises what they do not handle
            return hooks.finish(self, exc)
        return hooks.finish(self, None)


@contextlib.contextmanager
def _sigint_ignored():
    """SIGINT ignored inside the block (main thread only; elsewhere a no-op). A grid worker's death
    has been seen to deliver SIGINT to its trainer twice (``PR_SET_PDEATHSIG``), the second during
    the checkpoint the first one asked for, which then was never finished."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


# TrainConfig fields a resumed run may change: where and how it runs, not what it learns.
RESUMABLE_CHANGES = ("out_dir", "resume", "threads", "progress")


def config_mismatch(saved: dict | None, config: TrainConfig) -> str:
    """``"field saved -> now"`` for each training option that differs between a checkpoint's config and this run's
    (those of :data:`RESUMABLE_CHANGES` aside); empty if none does or the checkpoint predates saving its config.
    A field the checkpoint lacks (added to TrainConfig after it was written) counts as its default, which is
    what that run used."""
    if not isinstance(saved, dict):
        return ""
    defaults = {f.name: f.default for f in dataclasses.fields(TrainConfig)}
    current = dataclasses.asdict(config)
    differing = []
    for name in sorted((set(saved) | set(current)) - set(RESUMABLE_CHANGES)):
        was = saved.get(name, defaults.get(name, "(absent)"))
        now = current.get(name, "(absent)")
        if was != now:
            differing.append(f"{name} {was!r} -> {now!r}")
    return ", ".join(differing)


class StepBudgetHooks(TrainingHooks):
    """A simulated run to ``config.total_steps`` (resuming first with ``config.resume``).

    Progress bar; held-out evaluation every ``eval_interval`` steps and at the end (``progress.csv``,
    ``policy_best.pt``); checkpoints every ``checkpoint_interval`` steps and at the end; Ctrl-C
    writes a checkpoint and re-raises. ``on_evaluation(trainer, evaluation)`` is called after every
    evaluation (a hyperparameter search reports and prunes there: an exception it raises ends the
    run, nothing is checkpointed for it). The summary is also written to ``summary.json``.
    """

    def __init__(self, on_evaluation=None):
        self.on_evaluation = on_evaluation
        self.evaluation: dict = {}
        self.bar = None  # the progress bar, from start() on

    def start(self, trainer: Trainer) -> None:
        from tqdm import tqdm

        c = trainer.config
        if trainer.open_run_folder():
            print(f"resumed from {trainer.out_dir / 'checkpoint.pt'} at {trainer.env_steps} steps", file=sys.stderr)
        (trainer.out_dir / "config.json").write_text(json.dumps(dataclasses.asdict(c), indent=2) + "\n")
        self.bar = tqdm(total=c.total_steps, initial=trainer.env_steps, unit="step", disable=not c.progress, dynamic_ncols=True)
        self.next_eval = (trainer.env_steps // c.eval_interval + 1) * c.eval_interval
        self.next_ckpt = (trainer.env_steps // c.checkpoint_interval + 1) * c.checkpoint_interval
        self.start_s = time.perf_counter() - trainer.wall_s

    def done(self, trainer: Trainer) -> bool:
        return trainer.env_steps >= trainer.config.total_steps

    def after_update(self, trainer: Trainer, collected: int) -> None:
        c = trainer.config
        trainer.wall_s = time.perf_counter() - self.start_s
        self.bar.update(collected)
        if trainer.env_steps >= self.next_eval or trainer.env_steps >= c.total_steps:
            self.evaluation = trainer.log_evaluation(trainer.env_steps / max(trainer.wall_s, 1e-9))
            self.bar.set_postfix(success=f"{self.evaluation['success_rate']:.3f}", err_mm=f"{self.evaluation['mean_error_mm']:.2f}")
            self.next_eval += c.eval_interval
            if self.on_evaluation is not None:
                self.on_evaluation(trainer, self.evaluation)
        if trainer.env_steps >= self.next_ckpt:
            trainer.save_checkpoint(self.evaluation)
            self.next_ckpt += c.checkpoint_interval

    def finish(self, trainer: Trainer, exc: BaseException | None) -> dict:
        bar = self.bar
        if bar is not None:
            bar.close()
        if trainer.scalar_log is not None:
            trainer.scalar_log.close()
        if exc is not None:
            if isinstance(exc, KeyboardInterrupt) and bar is not None:
                print("interrupted: writing checkpoint", file=sys.stderr)
                with _sigint_ignored():  # a second SIGINT must not cut this checkpoint short (SIGTERM / SIGKILL still end the run)
                    trainer.save_checkpoint()
            raise exc
        trainer.save_checkpoint(self.evaluation)
        summary = {"run": str(trainer.out_dir), "env_steps": trainer.env_steps, "updates": trainer.updates,
                   "wall_s": round(trainer.wall_s, 1), **self.evaluation}
        (trainer.out_dir / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
        return summary


def main(argv=None) -> int:
    config, recipe = parse_train_args(argv)
    print(f"train: {recipe}", file=sys.stderr, flush=True)
    try:
        summary = Trainer(config).run()
    except (CheckpointError, NonFiniteError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(summary))
    return 0


if __name__ == "__main__":
    sys.exit(main())
