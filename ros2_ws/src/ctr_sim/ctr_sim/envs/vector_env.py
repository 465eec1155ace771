"""Gymnasium vector API over :class:`ctr_sim.envs.env.BatchedCtrReach` (``gymnasium.make_vec`` entry point).

One NumPy call steps every robot (no per-environment Python loop, unlike ``SyncVectorEnv``). The
MDP is the one of :mod:`ctr_sim.envs.env` (Eqs. 6-9). Autoreset is ``SAME_STEP``: a robot whose episode
ended (terminated on success with ``terminate_on_success``, or truncated after
``max_episode_steps``) gets a new goal in the same ``step`` call, its last observation is in
``info["final_obs"]`` (masked by ``info["_final_obs"]``), and, as in the paper, its joints stay
where the episode left them unless ``full_reset``.
"""

from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ctr_sim.envs.env import BatchedCtrReach, CtrReachEnv
from ctr_sim.core.kinematics import sample_joints


class CtrReachVectorEnv(VectorEnv):
    """``num_envs`` robots of one tube set; arguments as :class:`ctr_sim.envs.env.CtrReachEnv`."""

    metadata = {"render_modes": [], "autoreset_mode": AutoresetMode.SAME_STEP}

    def __init__(self, num_envs: int = 1, tubes="paper2", step_preset: str = "release", max_episode_steps: int | None = None,
                 goal_tolerance_m: float = 1.0e-3, full_reset: bool = False, terminate_on_success: bool = False,
                 plant: str = "dominant_stiffness") -> None:
        kwargs = dict(step_preset=step_preset, max_episode_steps=max_episode_steps, goal_tolerance_m=goal_tolerance_m,
                      full_reset=full_reset, terminate_on_success=terminate_on_success, plant=plant)
        self.batch = BatchedCtrReach(tubes, num_envs=num_envs, **kwargs)
        single = CtrReachEnv(tubes, **kwargs)
        self.num_envs = self.batch.num_envs
        self.single_observation_space = single.observation_space
        self.single_action_space = single.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)

    @property
    def max_episode_steps(self) -> int:
        return self.batch.max_episode_steps

    def compute_reward(self, achieved_goal, desired_goal, info=None) -> np.ndarray:
        """Vectorised Eq. 9, equal to the step reward."""
        from ctr_sim.core.mdp import sparse_reward

        return sparse_reward(achieved_goal, desired_goal, self.batch.goal_tolerance_m)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if seed is not None:
            self.batch.seed(seed)
            self.batch.alpha_rad = None  # a seeded reset is a full reset: reproducible
        options = options or {}
        obs = self.batch.reset(goals_m=options.get("goals_m"), full=options.get("full_reset"))
        error = np.linalg.norm(self.batch.tip_m - self.batch.goal_m, axis=-1)
        return obs, {"is_success": np.zeros(self.num_envs, dtype=bool), "error_m": error}

    def step(self, actions):
        obs, reward, terminated, truncated, info = self.batch.step(np.asarray(actions, dtype=float))
        done = np.asarray(terminated | truncated)
        if done.any():
            info["final_obs"] = {key: value.copy() for key, value in obs.items()}
            info["_final_obs"] = done.copy()
            if self.batch.full_reset:
                alpha, beta = sample_joints(self.batch.tubes, self.batch.np_random, int(done.sum()))
                alpha_all, beta_all = self.batch.alpha_rad.copy(), self.batch.beta_m.copy()
                alpha_all[done], beta_all[done] = alpha, beta
                self.batch.set_joints(alpha_all, beta_all)
            self.batch.goal_m[done] = self.batch.sample_goals(int(done.sum()))
            self.batch.elapsed_steps[done] = 0
            obs = self.batch.observe()
        return obs, reward, terminated, truncated, info
