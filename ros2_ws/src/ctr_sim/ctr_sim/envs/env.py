"""Goal-conditioned concentric tube robot reaching environment (Iyengar et al. 2020, "MDP formulation").

:class:`BatchedCtrReach` steps many robots in one NumPy call and holds the whole MDP;
:class:`CtrReachEnv` is the single-robot Gymnasium environment on top of it.

## Description
An n-tube concentric tube robot (dominant-stiffness kinematics, :mod:`ctr_sim.core.kinematics`)
must bring its tip to a desired Cartesian goal. Goals are tips of joints drawn uniformly from
the valid joint space (Eqs. 4 and 5), so every goal is reachable. ``BatchedCtrReach``'s
``workspace_goal_fraction`` draws that share of the goals workspace-uniform instead
(:mod:`ctr_sim.core.goal_sampling`; an addition to the paper, off by default).

## Action Space
``Box(-1, 1, (2n,), float32)`` ordered as Eq. 7, (d_alpha_1, d_beta_1, ..., d_alpha_n, d_beta_n).
Rotation entries are scaled by ``max_rotation_step_rad`` (5 degrees), extension entries by
``max_extension_step_m``: 1 mm in the ``"release"`` preset (what the authors' released
environments used, the default here) or 0.1 mm in the ``"paper"`` preset (the paper's text).
After the increment, alpha is wrapped to (-pi, pi] and beta projected onto Eqs. 4 and 5.

## Observation Space
A Dict (GoalEnv convention):
* ``observation``: (cos alpha_i, sin alpha_i, beta_i) for each tube (Eq. 2, beta in m),
  then the achieved tip g (m): shape (3n + 3,).
* ``achieved_goal``: the tip g in m, shape (3,).
* ``desired_goal``: the goal g_hat in m, shape (3,).
The paper's state of Eq. 6 is ``observation`` followed by ``desired_goal``.

## Rewards
Sparse, Eq. 9: 0 when the Euclidean tip error (Eq. 8) is within the goal tolerance delta
(default 1 mm), -1 otherwise. :func:`sparse_reward` is the pure, vectorised form used both
by the environment and by hindsight relabelling.

## Starting State
The first reset draws joints uniformly from the valid joint space. As in the paper, later
resets draw only a new goal and keep the joints where the last episode left them (this
counters the joint-to-Cartesian sampling bias); ``full_reset=True`` also redraws the joints.

## Episode End
No termination on success by default (the policy learns to stay at the goal; set
``terminate_on_success=True`` for the paper's early stop). Truncation after
``max_episode_steps`` (default 150 with the release preset, 1100 with the paper's;
``benchmarks/env_steps_needed.py`` measures the distribution of steps needed).
"""

from __future__ import annotations

import math
import numbers

import gymnasium as gym
import numpy as np

from ctr_sim.core.goal_sampling import WorkspaceGoalPool
from ctr_sim.core.kinematics import sample_joints, tip_positions, wrap_angle_rad
from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS, StepLimits
from ctr_sim.core.mdp import (
    action_size,
    action_to_joint_delta,
    apply_increment,
    feasible_joints,
    goal_errors_m,
    is_success,
    joint_observation,
    observation_size,
    sparse_reward,
)
from ctr_sim.core.plants import DOMINANT_STIFFNESS, check_plant_name, make_plant
from ctr_sim.core.tubes import TubeSet, resolve_tubes

WORKSPACE_POOL_STREAM = 20_201_023  # the seed's stream of the workspace-goal pool (ctr_sim.envs.randomization has ..021, ..022)


class BatchedCtrReach:
    """``num_envs`` independent reaching MDPs stepped together in NumPy.

    All robots share the tube set, step limits, episode length and goal tolerance. Every
    episode has the same length, so the batch starts and ends episodes in lock step.

    ``tubes`` is the model a policy is trained for and saved with; ``plant_tubes`` the robot that
    moves and that goals are drawn from (the same here; :class:`ctr_sim.envs.randomization.RandomizedCtrReach`
    perturbs it). ``plant`` names the kinematic model of the robot (:mod:`ctr_sim.core.plants`:
    ``dominant_stiffness``, the paper's, or ``cosserat``); ``plant_tubes`` may carry different
    mechanics than ``tubes`` (a manufactured robot that is not its own model).
    """

    def __init__(
        self,
        tubes: TubeSet | str | int = "paper2",
        num_envs: int = 1,
        step_preset: str = "release",
        max_episode_steps: int | None = None,
        goal_tolerance_m: float = 1.0e-3,
        full_reset: bool = False,
        terminate_on_success: bool = False,
        seed: int | None = None,
        workspace_goal_fraction: float = 0.0,
        plant: str = DOMINANT_STIFFNESS,
        plant_tubes: TubeSet | str | int | None = None,
    ) -> None:
        self.tubes = resolve_tubes(tubes)
        self.plant = check_plant_name(plant)
        self._fixed_plant_tubes = None if plant_tubes is None else resolve_tubes(plant_tubes)
        if self._fixed_plant_tubes is not None and self._fixed_plant_tubes.n_tubes != self.tubes.n_tubes:
            raise ValueError(f"plant_tubes: {self._fixed_plant_tubes.n_tubes} tubes, the model has {self.tubes.n_tubes}")
        self._plant_model = None
        self._plant_tracker = None
        self.n_tubes = self.tubes.n_tubes
        if num_envs < 1:
            raise ValueError(f"num_envs: must be >= 1, got {num_envs}")
        self.num_envs = int(num_envs)
        self.step_preset = step_preset
        self.limits = StepLimits.preset(step_preset)
        self.max_episode_steps = int(max_episode_steps or DEFAULT_EPISODE_STEPS[step_preset])
        if self.max_episode_steps < 1:
            raise ValueError(f"max_episode_steps: must be >= 1, got {max_episode_steps}")
        self.goal_tolerance_m = float(goal_tolerance_m)
        self.full_reset = bool(full_reset)
        self.terminate_on_success = bool(terminate_on_success)
        self.obs_dim = observation_size(self.n_tubes)
        self.action_dim = action_size(self.n_tubes)
        self.np_random = np.random.default_rng(seed)
        self.alpha_rad: np.ndarray | None = None
        self.beta_m: np.ndarray | None = None
        self.tip_m = np.zeros((self.num_envs, 3))
        self.goal_m = np.zeros((self.num_envs, 3))
        self.elapsed_steps = np.zeros(self.num_envs, dtype=np.int64)
        fraction = workspace_goal_fraction
        if isinstance(fraction, bool) or not isinstance(fraction, numbers.Real) or not (math.isfinite(fraction) and 0.0 <= fraction <= 1.0):
            raise ValueError(f"workspace_goal_fraction: must be a number in [0, 1], got {workspace_goal_fraction!r}")
        self.workspace_goal_fraction = fraction = float(fraction)
        # The pool is drawn from its own stream of the seed, so it is the same after a resume; the
        # draws from it use np_random (checkpointed). It is of the nominal tubes.
        self._workspace_pool = (WorkspaceGoalPool(self.tubes, np.random.default_rng(None if seed is None else [seed, WORKSPACE_POOL_STREAM]),
                                                  **({} if self.plant == DOMINANT_STIFFNESS else
                                                     {"tips_fn": make_plant(self.tubes, self.plant).tip_positions}))
                                if fraction > 0.0 else None)

    @property
    def plant_tubes(self) -> TubeSet:
        """The tube set that the kinematics of this env's robots use (Eqs. 4-5, 10-11)."""
        return self.tubes if self._fixed_plant_tubes is None else self._fixed_plant_tubes

    @property
    def plant_model(self):
        """The kinematic model (:func:`ctr_sim.core.plants.make_plant`) of ``plant`` on ``plant_tubes``,
        rebuilt when ``plant_tubes`` changes (domain randomisation draws a new plant per reset)."""
        tubes = self.plant_tubes
        if self._plant_model is None or self._plant_model.tubes is not tubes:
            self._plant_model = make_plant(tubes, self.plant)
            self._plant_tracker = self._plant_model.tracker()
        return self._plant_model

    @property
    def plant_tracker(self):
        """The plant's step-to-step state (the Cosserat warm start): ``tips(alpha, beta)``."""
        self.plant_model  # noqa: B018 - rebuilds the tracker with the model
        return self._plant_tracker

    def seed(self, seed: int | None) -> None:
        """Reseed the generator that draws joints and goals."""
        self.np_random = np.random.default_rng(seed)

    def sample_goals(self, count: int) -> np.ndarray:
        """``count`` reachable goals (m): tips of uniformly drawn valid joints; with a
        ``workspace_goal_fraction`` f > 0, each goal is instead a workspace-uniform one
        (:mod:`ctr_sim.core.goal_sampling`) with probability f."""
        alpha, beta = sample_joints(self.plant_tubes, self.np_random, count)
        goals = tip_positions(self.plant_tubes, alpha, beta) if self.plant == DOMINANT_STIFFNESS else self.plant_model.tip_positions(alpha, beta)
        if self._workspace_pool is not None:
            workspace = self.np_random.random(count) < self.workspace_goal_fraction
            goals[workspace] = self._workspace_pool.draw(self.np_random, int(np.count_nonzero(workspace)))
        return goals

    def set_joints(self, alpha_rad: np.ndarray, beta_m: np.ndarray) -> None:
        """Put every robot at the given joints (wrapped and projected)."""
        alpha = np.broadcast_to(np.asarray(alpha_rad, dtype=float), (self.num_envs, self.n_tubes))
        beta = np.broadcast_to(np.asarray(beta_m, dtype=float), (self.num_envs, self.n_tubes))
        self.alpha_rad, self.beta_m = feasible_joints(self.plant_tubes, alpha.copy(), beta)
        if self.plant == DOMINANT_STIFFNESS:
            self.tip_m = tip_positions(self.plant_tubes, self.alpha_rad, self.beta_m)
        else:
            tracker = self.plant_tracker
            tracker.forget()  # a teleport: no warm start from the old joints
            self.tip_m = tracker.tips(self.alpha_rad, self.beta_m)

    def reset(self, goals_m: np.ndarray | None = None, full: bool | None = None) -> dict[str, np.ndarray]:
        """Start new episodes: new goals, and new joints on the first reset or when ``full``."""
        full = self.full_reset if full is None else full
        if self.alpha_rad is None or full:
            alpha, beta = sample_joints(self.plant_tubes, self.np_random, self.num_envs)
            self.set_joints(alpha, beta)
        if goals_m is None:
            goals_m = self.sample_goals(self.num_envs)
        goals_m = np.asarray(goals_m, dtype=float)
        if goals_m.shape != (self.num_envs, 3):
            raise ValueError(f"goals_m: expected shape ({self.num_envs}, 3), got {goals_m.shape}")
        if not np.all(np.isfinite(goals_m)):
            raise ValueError("goals_m: must be finite")
        self.goal_m = goals_m.copy()
        self.elapsed_steps[:] = 0
        return self.observe()

    def observe(self) -> dict[str, np.ndarray]:
        """The Dict observation of every robot (float32)."""
        return {
            "observation": joint_observation(self.alpha_rad, self.beta_m, self.tip_m),
            "achieved_goal": self.tip_m.astype(np.float32),
            "desired_goal": self.goal_m.astype(np.float32),
        }

    def checked_actions(self, actions: np.ndarray) -> np.ndarray:
        """``actions`` as a float array, refused (``ValueError``) unless finite and of shape (num_envs, 2n)."""
        actions = np.asarray(actions, dtype=float)
        if actions.shape != (self.num_envs, self.action_dim):
            raise ValueError(f"actions: expected shape ({self.num_envs}, {self.action_dim}), got {actions.shape}")
        if not np.all(np.isfinite(actions)):
            raise ValueError("actions: must be finite (no NaN or inf)")
        return actions

    def apply_actions(self, actions: np.ndarray) -> None:
        """Eq. 7: add the scaled increments, wrap alpha, project beta (Eqs. 4, 5), update the tips."""
        actions = self.checked_actions(actions)
        rotation_delta_rad, extension_delta_m = action_to_joint_delta(actions, self.limits.rotation_rad, self.limits.extension_m)
        self.alpha_rad, self.beta_m = apply_increment(self.plant_tubes, self.alpha_rad, self.beta_m, rotation_delta_rad, extension_delta_m)
        if self.plant == DOMINANT_STIFFNESS:
            self.tip_m = tip_positions(self.plant_tubes, self.alpha_rad, self.beta_m)
        else:
            self.tip_m = self.plant_tracker.tips(self.alpha_rad, self.beta_m)  # warm-started from the last step

    def step(self, actions: np.ndarray):
        """One step of every robot: ``(obs, reward, terminated, truncated, info)`` arrays."""
        self.apply_actions(actions)
        self.elapsed_steps += 1
        error = goal_errors_m(self.tip_m, self.goal_m)
        success = is_success(self.tip_m, self.goal_m, self.goal_tolerance_m)
        reward = sparse_reward(self.tip_m, self.goal_m, self.goal_tolerance_m)
        terminated = success & self.terminate_on_success
        truncated = self.elapsed_steps >= self.max_episode_steps
        info = {"is_success": success, "error_m": error}
        return self.observe(), reward, terminated, truncated, info

    def steps_needed_joint_space(self, goal_alpha: np.ndarray, goal_beta: np.ndarray) -> np.ndarray:
        """Steps to reach given goal joints moving every joint at its limit (a lower bound in joint space)."""
        d_alpha = np.abs(wrap_angle_rad(goal_alpha - self.alpha_rad)) / self.limits.rotation_rad
        d_beta = np.abs(goal_beta - self.beta_m) / self.limits.extension_m
        return np.ceil(np.maximum(d_alpha.max(axis=-1), d_beta.max(axis=-1)) - 1e-9).astype(int)


class CtrReachEnv(gym.Env):
    """Single-robot Gymnasium form of :class:`BatchedCtrReach` (see the module docstring)."""

    metadata = {"render_modes": []}

    def __init__(
        self,
        tubes: TubeSet | str | int = "paper2",
        step_preset: str = "release",
        max_episode_steps: int | None = None,
        goal_tolerance_m: float = 1.0e-3,
        full_reset: bool = False,
        terminate_on_success: bool = False,
        plant: str = DOMINANT_STIFFNESS,
    ) -> None:
        super().__init__()
        self._batch = BatchedCtrReach(
            tubes,
            num_envs=1,
            step_preset=step_preset,
            max_episode_steps=max_episode_steps,
            goal_tolerance_m=goal_tolerance_m,
            full_reset=full_reset,
            terminate_on_success=terminate_on_success,
            plant=plant,
        )
        self.tubes = self._batch.tubes
        n = self.tubes.n_tubes
        lengths = np.asarray(self.tubes.lengths_m)
        reach = float(lengths.max())
        obs_low = np.concatenate([np.tile([-1.0, -1.0, 0.0], n), -np.full(3, reach)])
        obs_low[2 : 3 * n : 3] = -lengths
        obs_high = np.concatenate([np.tile([1.0, 1.0, 0.0], n), np.full(3, reach)])
        goal_box = gym.spaces.Box(-reach, reach, (3,), np.float32)
        self.observation_space = gym.spaces.Dict(
            {
                "observation": gym.spaces.Box(obs_low.astype(np.float32), obs_high.astype(np.float32), dtype=np.float32),
                "achieved_goal": goal_box,
                "desired_goal": goal_box,
            }
        )
        self.action_space = gym.spaces.Box(-1.0, 1.0, (action_size(n),), np.float32)

    @property
    def goal_tolerance_m(self) -> float:
        """Current goal tolerance delta of Eq. 9, in metres."""
        return self._batch.goal_tolerance_m

    @goal_tolerance_m.setter
    def goal_tolerance_m(self, value: float) -> None:
        if not (math.isfinite(value) and value > 0.0):
            raise ValueError(f"goal_tolerance_m: must be a finite tolerance > 0 m, got {value!r}")
        self._batch.goal_tolerance_m = float(value)

    @property
    def max_episode_steps(self) -> int:
        """Steps after which an episode is truncated."""
        return self._batch.max_episode_steps

    @property
    def joints(self) -> tuple[np.ndarray, np.ndarray]:
        """Current ``(alpha_rad, beta_m)`` of the robot, shape (n,) each."""
        return self._batch.alpha_rad[0].copy(), self._batch.beta_m[0].copy()

    def compute_reward(self, achieved_goal, desired_goal, info=None) -> np.ndarray:
        """Vectorised Eq. 9, equal to the step reward."""
        return sparse_reward(achieved_goal, desired_goal, self._batch.goal_tolerance_m)

    def _single(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        return {key: value[0] for key, value in obs.items()}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self._batch.np_random = self.np_random
            self._batch.alpha_rad = None  # a seeded reset is a full reset: reproducible
        options = options or {}
        goal = options.get("goal_m")
        goals = None if goal is None else np.asarray(goal, dtype=float).reshape(1, 3)
        obs = self._batch.reset(goals_m=goals, full=options.get("full_reset"))
        return self._single(obs), {"is_success": False, "error_m": float(goal_errors_m(self._batch.tip_m, self._batch.goal_m)[0])}

    def step(self, action):
        action = np.asarray(action, dtype=float).reshape(1, -1)
        obs, reward, terminated, truncated, info = self._batch.step(action)
        info_single = {"is_success": bool(info["is_success"][0]), "error_m": float(info["error_m"][0])}
        return self._single(obs), float(reward[0]), bool(terminated[0]), bool(truncated[0]), info_single


from ctr_sim import register_envs  # noqa: E402 - the ids live in the package (registered on `import ctr_sim`)

register_envs()
