"""The reaching MDP specification, the one home of its layout and rules (ROS-free, no Gymnasium).

Used by the Gymnasium env, sim_node, the controllers, GraphEnv and the trainer:

* the observation of Eq. 2 (:func:`joint_observation`, its inverse :func:`joints_from_observation`,
  sizes :func:`observation_size`) and the action layout (:func:`action_size`, ordered
  (d_alpha_1, d_beta_1, ..., d_alpha_n, d_beta_n));
* Eq. 7's increment: an action in [-1, 1]^(2n) scaled to joint increments
  (:func:`action_to_joint_delta`) and added to the joints, rotations wrapped to (-pi, pi] and
  extensions projected onto Eqs. 4 and 5 (:func:`apply_increment`, :func:`feasible_joints`);
* the error of Eq. 8 (:func:`goal_errors_m`), the sparse reward of Eq. 9 (:func:`sparse_reward`)
  and its success test (:func:`is_success`).
"""

from __future__ import annotations

import math

import numpy as np

from ctr_sim.core.kinematics import project_extensions, wrap_angle_rad
from ctr_sim.core.tubes import TubeSet

OBSERVATION_PER_TUBE = 3  # (cos alpha_i, sin alpha_i, beta_i) of Eq. 2
ACTION_PER_TUBE = 2  # (d_alpha_i, d_beta_i) of Eq. 7


def observation_size(n_tubes: int) -> int:
    """Length of the observation: Eq. 2 per tube followed by the tip (3n + 3)."""
    return OBSERVATION_PER_TUBE * n_tubes + 3


def action_size(n_tubes: int) -> int:
    """Length of the action: one rotation and one extension increment per tube (2n)."""
    return ACTION_PER_TUBE * n_tubes


def is_success(achieved_goal: np.ndarray, desired_goal: np.ndarray, tolerance_m: float | np.ndarray) -> np.ndarray:
    """Eq. 9's success test: ||achieved - desired|| <= tolerance (m), elementwise over the batch."""
    return goal_errors_m(achieved_goal, desired_goal) <= tolerance_m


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


def joints_from_observation(obs: np.ndarray, n_tubes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The inverse of :func:`joint_observation`: ``(alpha_rad, beta_m, tip_m)`` from (..., 3n + 3)."""
    obs = np.asarray(obs, dtype=float)
    k = OBSERVATION_PER_TUBE * n_tubes
    trig = obs[..., :k].reshape(obs.shape[:-1] + (n_tubes, OBSERVATION_PER_TUBE))
    alpha = np.arctan2(trig[..., 1], trig[..., 0])
    return alpha, trig[..., 2], obs[..., k : k + 3]


def action_to_joint_delta(action: np.ndarray, rotation_step_rad: float, extension_step_m: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7's increment of an action (..., 2n) in [-1, 1] ordered (d_alpha_1, d_beta_1, ...).

    Returns ``(rotation_delta_rad, extension_delta_m)``, each (..., n), innermost tube first: the
    action clipped to [-1, 1] times the step sizes. A non-finite action or an odd length raises
    ValueError naming ``action``.
    """
    action = np.asarray(action, dtype=float)
    if action.ndim == 0 or action.shape[-1] % ACTION_PER_TUBE:
        raise ValueError(f"action: expected 2n entries (rotation, extension per tube), got shape {action.shape}")
    if action.ndim == 1:  # one robot (the nodes' per-step path): Python floats, a quarter of the cost, np.clip's values
        values = action.tolist()
        if not all(map(math.isfinite, values)):
            raise ValueError("action: must be finite (the policy produced NaN or inf)")
        clipped = np.array([-1.0 if v < -1.0 else 1.0 if v > 1.0 else v for v in values])  # signed zeros kept
    else:
        if not np.all(np.isfinite(action)):
            raise ValueError("action: must be finite (no NaN or inf)")
        clipped = np.clip(action, -1.0, 1.0)
    return clipped[..., 0::2] * rotation_step_rad, clipped[..., 1::2] * extension_step_m


def feasible_joints(tubes: TubeSet, alpha_rad: np.ndarray, beta_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Joints a robot can hold: rotations wrapped to (-pi, pi], extensions projected onto Eqs. 4-5
    (:func:`ctr_sim.core.kinematics.project_extensions`). Apply once: wrapping is not bit-idempotent."""
    return wrap_angle_rad(np.asarray(alpha_rad, dtype=float)), project_extensions(tubes, np.asarray(beta_m, dtype=float))


def apply_increment(tubes: TubeSet, alpha_rad, beta_m, rotation_delta_rad, extension_delta_m) -> tuple[np.ndarray, np.ndarray]:
    """Eq. 7: q_{t+1} = q_t + dq_t, made feasible (:func:`feasible_joints`)."""
    return feasible_joints(tubes, np.asarray(alpha_rad, dtype=float) + rotation_delta_rad,
                           np.asarray(beta_m, dtype=float) + extension_delta_m)
