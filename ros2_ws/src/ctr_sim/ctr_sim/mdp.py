"""The reaching MDP's pure pieces, shared by the simulator, the ROS trainer and the learner
(ROS-free, no Gymnasium): the observation of Eq. 2, the error of Eq. 8 and the sparse reward of Eq. 9."""

from __future__ import annotations

import numpy as np


def sparse_reward(achieved_goal: np.ndarray, desired_goal: np.ndarray, tolerance_m: float | np.ndarray) -> np.ndarray:
    """Eq. 9 for a batch: 0 where ||achieved - desired|| <= tolerance (m), else -1 (float32)."""
    return -(goal_errors_m(achieved_goal, desired_goal) > tolerance_m).astype(np.float32)


def goal_errors_m(achieved_goal: np.ndarray, desired_goal: np.ndarray) -> np.ndarray:
    """Eq. 8: Euclidean tip error in metres."""
    return np.linalg.norm(np.asarray(achieved_goal) - np.asarray(desired_goal), axis=-1)


def joint_observation(alpha_rad: np.ndarray, beta_m: np.ndarray, tip_m: np.ndarray) -> np.ndarray:
    """Eq. 2 per tube, (cos a_i, sin a_i, beta_i) interleaved, followed by the tip: (..., 3n + 3)."""
    trig = np.stack([np.cos(alpha_rad), np.sin(alpha_rad), beta_m], axis=-1)  # (..., n, 3)
    flat = trig.reshape(trig.shape[:-2] + (-1,))
    return np.concatenate([flat, tip_m], axis=-1).astype(np.float32)
