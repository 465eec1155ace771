"""Episode-indexed replay buffer with hindsight relabelling at sampling time (Andrychowicz et al. 2017).

Episodes are stored whole, in arrays indexed ``[episode, t]``. :meth:`HerReplayBuffer.sample`
draws transitions uniformly and, with probability ``future_p = 1 - 1 / (1 + k)`` (k = 4 in the
paper, Table 2 "Future sampled goals"), replaces the desired goal by an achieved goal from later
in the same episode ("future" strategy). Rewards are recomputed for the whole batch in one call
of the pure reward function (Eq. 9, :func:`ctr_sim.core.mdp.sparse_reward`, at the tolerance the caller
passes: the curriculum's current one), so relabelled and original transitions share Eq. 9 exactly.
Episodes end by time limit only, so every transition bootstraps (no done flag is stored).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ctr_sim.core.mdp import sparse_reward


@dataclass
class TransitionBatch:
    """A batch of transitions (NumPy, float32), goals in metres, actions in [-1, 1]."""

    obs: np.ndarray
    achieved: np.ndarray
    goal: np.ndarray
    action: np.ndarray
    reward: np.ndarray
    next_obs: np.ndarray
    next_achieved: np.ndarray


class HerReplayBuffer:
    """Ring buffer of ``capacity_transitions // episode_steps`` episodes of fixed length."""

    def __init__(
        self,
        obs_dim: int,
        goal_dim: int,
        action_dim: int,
        episode_steps: int,
        capacity_transitions: int,
        future_k: int = 4,
        seed: int | None = None,
        reward_fn: Callable[[np.ndarray, np.ndarray, float], np.ndarray] = sparse_reward,
    ):
        if capacity_transitions < episode_steps:
            raise ValueError(
                f"buffer_size: must hold at least one episode ({episode_steps} transitions), got {capacity_transitions}"
            )
        self.episode_steps = episode_steps
        self.capacity = capacity_transitions // episode_steps
        self.future_p = 1.0 - 1.0 / (1.0 + future_k) if future_k > 0 else 0.0
        self.reward_fn = reward_fn
        t = episode_steps
        self.obs = np.zeros((self.capacity, t + 1, obs_dim), np.float32)
        self.achieved = np.zeros((self.capacity, t + 1, goal_dim), np.float32)
        self.goal = np.zeros((self.capacity, t, goal_dim), np.float32)
        self.action = np.zeros((self.capacity, t, action_dim), np.float32)
        self.size = 0
        self.next_index = 0
        self.episodes_added = 0
        self.rng = np.random.default_rng(seed)

    @property
    def transitions(self) -> int:
        """Number of stored transitions."""
        return self.size * self.episode_steps

    def add_episodes(self, obs: np.ndarray, achieved: np.ndarray, goal: np.ndarray, action: np.ndarray) -> np.ndarray:
        """Store E episodes: obs (E, T+1, o), achieved (E, T+1, g), goal (E, T, g), action (E, T, a).

        Returns the buffer indices they were written to.
        """
        count = obs.shape[0]
        if obs.shape[1] != self.episode_steps + 1 or action.shape[1] != self.episode_steps:
            raise ValueError(f"episodes: expected {self.episode_steps} steps, got obs {obs.shape}, action {action.shape}")
        index = (self.next_index + np.arange(count)) % self.capacity
        self.obs[index] = obs
        self.achieved[index] = achieved
        self.goal[index] = goal
        self.action[index] = action
        self.next_index = int((self.next_index + count) % self.capacity)
        self.size = min(self.size + count, self.capacity)
        self.episodes_added += count
        return index

    def sample(self, batch_size: int, tolerance_m: float, episodes: np.ndarray | None = None) -> TransitionBatch:
        """``batch_size`` transitions with future-strategy relabelling (from ``episodes`` if given), rewarded
        by ``reward_fn(next_achieved, goal, tolerance_m)`` (Eq. 9 within ``tolerance_m`` metres by default)."""
        if self.size == 0:
            raise RuntimeError("sample: the replay buffer is empty")
        rng = self.rng
        t_max = self.episode_steps
        if episodes is None:
            ep = rng.integers(0, self.size, batch_size)
        else:
            ep = episodes[rng.integers(0, len(episodes), batch_size)]
        t = rng.integers(0, t_max, batch_size)
        goal = self.goal[ep, t]
        relabel = rng.random(batch_size) < self.future_p
        future_t = t + 1 + (rng.random(batch_size) * (t_max - t)).astype(np.int64)
        goal[relabel] = self.achieved[ep[relabel], future_t[relabel]]
        next_achieved = self.achieved[ep, t + 1]
        return TransitionBatch(
            obs=self.obs[ep, t],
            achieved=self.achieved[ep, t],
            goal=goal,
            action=self.action[ep, t],
            reward=self.reward_fn(next_achieved, goal, tolerance_m),
            next_obs=self.obs[ep, t + 1],
            next_achieved=next_achieved,
        )

    def state_dict(self) -> dict[str, np.ndarray]:
        """Stored data for checkpointing (NumPy arrays)."""
        n = self.size
        return {
            "obs": self.obs[:n],
            "achieved": self.achieved[:n],
            "goal": self.goal[:n],
            "action": self.action[:n],
            "meta": np.array([self.size, self.next_index, self.episodes_added], np.int64),
        }

    def load_state_dict(self, state: dict[str, np.ndarray]) -> None:
        size, next_index, added = (int(v) for v in state["meta"])
        if size > self.capacity:
            raise ValueError(f"replay checkpoint: holds {size} episodes, buffer capacity is {self.capacity}")
        self.obs[:size] = state["obs"]
        self.achieved[:size] = state["achieved"]
        self.goal[:size] = state["goal"]
        self.action[:size] = state["action"]
        self.size, self.next_index, self.episodes_added = size, next_index, added
