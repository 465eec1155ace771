"""Evaluation on a fixed held-out goal set (the command line is :mod:`ctr_policy.evaluation.evaluate`).

The held-out set is drawn from ``seed`` (start joints and goals both uniform over the valid
joint space, so every goal is reachable). Each goal gets one deterministic episode from its own
start joints. Two readings of success, both reported (figures in millimetres):

* ``success_rate`` / ``mean_error_mm``: the paper's episode end ("before a reset is initiated or
  the desired goal has been reached") and what ``policy_node``'s reach_goal action does: the
  episode stops, and the robot holds still, at the first step whose tip error is within the
  tolerance; the final error is the error at that stop (or after the last step).
* ``held_success_rate`` / ``held_mean_error_mm``: the policy keeps acting for every step of the
  episode and only the error after the last step counts (stricter: it must also stay).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from ctr_policy.control.controllers import as_controller
from ctr_policy.evaluation.goal_sampling import sample_goals
from ctr_sim.envs.env import BatchedCtrReach
from ctr_sim.core.mdp import goal_errors_m


def held_out_env(tubes, goals: int, seed: int, step_preset: str, episode_steps: int | None, goal_sampler: str = "joint",
                 plant: str = "dominant_stiffness") -> BatchedCtrReach:
    """A batched env holding the held-out start joints and goals of ``seed``.

    ``goal_sampler="joint"`` keeps the env's own joint-uniform goals; ``"workspace"`` replaces them
    with goals uniform over the reachable volume (:mod:`ctr_policy.evaluation.goal_sampling`) drawn from a
    generator of their own, so the start joints are the same for both samplers. ``plant`` is the
    robot's kinematic model (:mod:`ctr_sim.core.plants`); goals are tips of that plant, so every goal is
    reachable by the robot being scored (workspace goals on the Cosserat plant: the rejection sampler
    of :mod:`ctr_sim.core.goal_sampling` on the plant's own tips).
    """
    env = BatchedCtrReach(tubes, num_envs=goals, step_preset=step_preset, max_episode_steps=episode_steps, seed=seed, full_reset=True,
                          plant=plant)
    env.reset()
    if goal_sampler != "joint":
        env.goal_m = _held_out_goals(goal_sampler, env.tubes, goals, seed, plant).copy()
    return env


@lru_cache(maxsize=16)
def _held_out_goals(goal_sampler: str, tubes, goals: int, seed: int, plant: str = "dominant_stiffness") -> np.ndarray:
    """The sampler's held-out goals of ``seed`` on ``plant``: a pure function of its arguments, so drawn once per
    process (the workspace sampler's pool costs seconds, and every evaluation builds two envs per controller)."""
    tips_fn = None
    if plant != "dominant_stiffness":
        from ctr_sim.core.plants import make_plant

        tips_fn = make_plant(tubes, plant).tip_positions
    return sample_goals(goal_sampler, tubes, goals, np.random.default_rng([seed, 2]), tips_fn=tips_fn)


@dataclass(frozen=True)
class Disturbance:
    """What stands between the controller and the plant in an evaluation (all off by default).

    Attributes:
        tip_noise_m: standard deviation (m) of Gaussian noise added per axis to the tip the
            controller sees (and the stop rule decides on); errors are scored on the true tip.
        command_delay_steps: a command computed at step t reaches the plant at step t + K (the
            first K steps apply nothing).
        drop_rate: probability that a command is lost (the robot holds still that step).
        seed: seed of the noise and drop draws (apart from the held-out set's).
        joint_noise_rad: standard deviation (rad) of Gaussian encoder noise on the rotations the
            controller sees (the observation's cos / sin alpha_i); the robot moves from its true joints.
        deadband: actuator dead band as a fraction of the step limit: a command entry with
            |a| < deadband moves nothing (a stick-slip actuator, or backlash taken up by small reversals).
    """

    tip_noise_m: float = 0.0
    command_delay_steps: int = 0
    drop_rate: float = 0.0
    seed: int = 0
    joint_noise_rad: float = 0.0
    deadband: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.tip_noise_m) and self.tip_noise_m >= 0.0):
            raise ValueError(f"tip_noise_m: must be a finite standard deviation >= 0 m, got {self.tip_noise_m!r}")
        if self.command_delay_steps < 0:
            raise ValueError(f"command_delay_steps: must be >= 0, got {self.command_delay_steps!r}")
        if not 0.0 <= self.drop_rate < 1.0:
            raise ValueError(f"drop_rate: must lie in [0, 1), got {self.drop_rate!r}")
        if not (np.isfinite(self.joint_noise_rad) and 0.0 <= self.joint_noise_rad <= np.pi):
            raise ValueError(f"joint_noise_rad: must be a finite standard deviation in [0, pi] rad, got {self.joint_noise_rad!r}")
        if not (np.isfinite(self.deadband) and 0.0 <= self.deadband < 1.0):
            raise ValueError(f"deadband: must lie in [0, 1) (a fraction of the step limit), got {self.deadband!r}")


@dataclass(frozen=True)
class StopRule:
    """When a stop-at-success episode ends: the mean of the last ``window`` measured tips lies
    within the tolerance at ``dwell_steps`` consecutive steps. ``window = dwell_steps = 1`` is the
    paper's rule (the first measured tip within tolerance); larger values keep noise from ending
    an episode early on a lucky reading."""

    window: int = 1
    dwell_steps: int = 1

    def __post_init__(self) -> None:
        if self.window < 1 or self.dwell_steps < 1:
            raise ValueError(f"stop rule: window and dwell_steps must be >= 1, got {self.window!r}, {self.dwell_steps!r}")


HELD_TOLERANCES_MM = (0.1, 0.25, 0.5, 1.0)


def evaluate_actions(
    act,
    tubes,
    goals: int = 500,
    seed: int = 20_201_000,
    tolerance_m: float = 1e-3,
    step_preset: str = "release",
    episode_steps: int | None = None,
    goal_sampler: str = "joint",
    disturbance: Disturbance | None = None,
    stop_rule: StopRule | None = None,
    plant: str = "dominant_stiffness",
    per_goal: bool = False,
) -> dict:
    """Run a controller on the held-out set; success rates and final-error statistics (mm).

    With ``per_goal``, also ``"per_goal"``: each goal's position (m) and its stop-rule and held errors
    (mm), as lists (for figures of the error distribution and the workspace coverage).

    ``act`` is ``act(obs, goal) -> actions`` or a controller object (see :func:`as_controller`);
    ``tubes`` is the plant (a perturbed plant with a nominal controller is model mismatch).
    Stop-at-success keys as before; ``held_*`` keys score the error after the last step of an
    episode in which the controller kept acting (settled).
    """
    disturbance = disturbance or Disturbance()
    stop_rule = stop_rule or StopRule()
    controller = as_controller(act)
    stop_error_mm, steps_to_stop = rollout(controller, held_out_env(tubes, goals, seed, step_preset, episode_steps, goal_sampler, plant),
                                           tolerance_m, stop_on_success=True, disturbance=disturbance, stop_rule=stop_rule)
    env = held_out_env(tubes, goals, seed, step_preset, episode_steps, goal_sampler, plant)
    held_error_mm, _ = rollout(controller, env, tolerance_m, stop_on_success=False, disturbance=disturbance)
    reached = stop_error_mm <= tolerance_m * 1e3
    # Eq. 9 summed over the paper's episode (it ends at the first success): -1 for every command
    # after which the tip is still outside the tolerance; the paper's search cost is minus its mean.
    returns = np.where(reached, -np.maximum(steps_to_stop - 1, 0), -env.max_episode_steps)
    result = {
        "success_rate": float(np.mean(reached)),
        "mean_error_mm": float(np.mean(stop_error_mm)),
        "std_error_mm": float(np.std(stop_error_mm)),
        "median_error_mm": float(np.median(stop_error_mm)),
        "p95_error_mm": float(np.percentile(stop_error_mm, 95)),
        "median_steps_to_goal": float(np.median(steps_to_stop[reached])) if reached.any() else float("nan"),
        "held_success_rate": float(np.mean(held_error_mm <= tolerance_m * 1e3)),
        "held_mean_error_mm": float(np.mean(held_error_mm)),
        "held_std_error_mm": float(np.std(held_error_mm)),
        "held_median_error_mm": float(np.median(held_error_mm)),
        "goals": int(goals),
        "tolerance_mm": float(tolerance_m * 1e3),
        "episode_steps": int(env.max_episode_steps),
        "step_preset": step_preset,
        "seed": int(seed),
        "held_p95_error_mm": float(np.percentile(held_error_mm, 95)),
        "held_success_rate_at_mm": {f"{t:g}": float(np.mean(held_error_mm <= t)) for t in HELD_TOLERANCES_MM},
        "goal_sampler": goal_sampler,
        "tip_noise_mm": float(disturbance.tip_noise_m * 1e3),
        "command_delay_steps": int(disturbance.command_delay_steps),
        "drop_rate": float(disturbance.drop_rate),
        **({"plant": plant, "joint_noise_deg": float(np.degrees(disturbance.joint_noise_rad)), "deadband": float(disturbance.deadband)}
           if (plant != "dominant_stiffness" or disturbance.joint_noise_rad or disturbance.deadband) else {}),
        "stop_window": int(stop_rule.window),
        "stop_dwell_steps": int(stop_rule.dwell_steps),
        "mean_return": float(np.mean(returns)),
    }
    if per_goal:
        result["per_goal"] = {"goal_m": env.goal_m.tolist(), "stop_error_mm": stop_error_mm.tolist(), "held_error_mm": held_error_mm.tolist()}
    return result


def rollout(act, env: BatchedCtrReach, tolerance_m: float, stop_on_success: bool, tip_path_m: list | None = None,
            disturbance: Disturbance | None = None, stop_rule: StopRule | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Deterministic episode of every held-out goal; final errors (mm, on the true tip) and steps taken.

    With ``tip_path_m`` (a list), the tip positions (m, (num_envs, 3)) before every step and after
    the last one are appended to it; the path ends early when every episode has stopped. The
    controller sees the measured tip (true tip plus ``disturbance`` noise) in the observation's
    last three entries; the stop rule decides on the measured tip as well.
    """
    disturbance = disturbance or Disturbance()
    stop_rule = stop_rule or StopRule()
    controller = as_controller(act)
    if hasattr(controller, "reset"):
        controller.reset(env.num_envs)
    rng = np.random.default_rng([disturbance.seed, 20_201_010])
    pending = deque(np.zeros((disturbance.command_delay_steps, env.num_envs, env.action_dim)))
    recent = deque(maxlen=stop_rule.window)
    dwell = np.zeros(env.num_envs, dtype=np.int64)

    def measure() -> np.ndarray:
        if disturbance.tip_noise_m > 0.0:
            return env.tip_m + rng.normal(0.0, disturbance.tip_noise_m, env.tip_m.shape)
        return env.tip_m

    def within(measured: np.ndarray) -> np.ndarray:
        recent.append(measured)
        filtered = measured if stop_rule.window == 1 else np.mean(np.stack(recent), axis=0)
        dwell[:] = np.where(goal_errors_m(filtered, env.goal_m) <= tolerance_m, dwell + 1, 0)
        return dwell >= stop_rule.dwell_steps

    obs = env.observe()
    stopped = np.zeros(env.num_envs, dtype=bool)
    steps = np.full(env.num_envs, env.max_episode_steps)
    for t in range(env.max_episode_steps):
        measured = measure()
        if stop_on_success:
            newly = ~stopped & within(measured)
            steps[newly] = t
            stopped |= newly
            if stopped.all():
                break
        if tip_path_m is not None:
            tip_path_m.append(env.tip_m.copy())
        if measured is not env.tip_m:
            obs["observation"][:, -3:] = measured
        if disturbance.joint_noise_rad > 0.0:
            seen = env.alpha_rad + rng.normal(0.0, disturbance.joint_noise_rad, env.alpha_rad.shape)
            obs["observation"][:, 0 : 3 * env.n_tubes : 3] = np.cos(seen)
            obs["observation"][:, 1 : 3 * env.n_tubes : 3] = np.sin(seen)
        action = controller.act(obs["observation"], obs["desired_goal"])
        action[stopped] = 0.0  # a stopped episode: the robot holds still
        if disturbance.drop_rate > 0.0:
            action[rng.random(env.num_envs) < disturbance.drop_rate] = 0.0
        if disturbance.command_delay_steps:
            pending.append(action)
            action = pending.popleft()
            action[stopped] = 0.0
        if disturbance.deadband > 0.0:
            action = np.where(np.abs(action) < disturbance.deadband, 0.0, action)
        obs, *_ = env.step(action)
    if stop_on_success:
        newly = ~stopped & within(measure())
        steps[newly] = env.max_episode_steps
    if tip_path_m is not None:
        tip_path_m.append(env.tip_m.copy())
    return goal_errors_m(env.tip_m, env.goal_m) * 1e3, steps
