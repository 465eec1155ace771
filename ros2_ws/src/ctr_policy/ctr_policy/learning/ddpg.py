"""DDPG (Lillicrap et al. 2015) for goal-conditioned control, as used with HER in the paper.

The actor and critic see ``features(obs, goal)``: the normalised observation (Eq. 2 joints and
the tip), the normalised desired goal, and, with ``goal_delta_input`` (on by default, an
addition to the paper), the normalised goal-minus-tip vector. Together these are the state of
Eq. 6. With ``fine_delta_scale_m`` > 0 a second, fixed-scale view of that vector,
tanh((g_hat - g) / scale), is appended: the running normalisation scales the goal error by
its spread over the whole workspace (centimetres), so without it a 1 mm error is a tiny input
change. With ``extension_windows_m`` (the tube lengths L_1..L_n; an addition to the paper, off
by default in training because it gave no gain) every extension is also given as its place in
its feasible window of Eqs. 4 and 5, in [-1, 1] (:func:`extension_window_coordinates`): where a
constraint binds is then one input at exactly -1 or +1. Critic targets follow the Bellman
equation (Eq. 1) and are clipped to the range of returns that the sparse reward of Eq. 9 allows,
[-1 / (1 - gamma), 0]. With ``twin_critics`` (an addition to the paper, on by default in
training) two critics are trained and the target uses their minimum (TD3's clipped double Q): a
single critic valued states where the policy pushes a joint into a binding constraint and never
moves again at about -7.5 (8 steps from the goal) instead of about -100 (docs/learning.md).
TD3's other two parts are options, off by default: ``target_noise`` (target-policy smoothing:
Gaussian noise of that std, clipped to +-``target_noise_clip``, on the target actor's action in
normalised units) and ``policy_delay`` (the actor and the targets are updated once every that
many critic updates). With ``policy_average_tau`` > 0 the agent also keeps ``actor_average``, an
exponential moving average of the actor's weights (rate ``policy_average_tau`` per actor update;
weight averaging as in Nikishin et al. 2018, "Improving stability in deep RL with weight
averaging"): it does not act during training and is what evaluation and saved policies use.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import torch
from torch import nn

from ctr_policy.learning.config import TrainConfig
from ctr_policy.learning.her_buffer import TransitionBatch
from ctr_policy.deploy.actor import Actor, GoalFeatures
from ctr_policy.learning.networks import Critic, TwinCritic

_TRAIN_DEFAULTS = TrainConfig()


@dataclass(frozen=True)
class DdpgSettings:
    """DDPG hyperparameters. The defaults are :class:`ctr_policy.learning.config.TrainConfig`'s, the
    one home of the learner's defaults (Table 2 of the paper with its documented overrides: gamma
    0.99, tau 0.01, twin critics, the fine goal-delta input), so that a bare ``DdpgSettings()`` is
    the learner that ``ctr_policy.learning.train`` builds from a default config
    (:meth:`from_config`)."""

    gamma: float = TrainConfig.gamma  # discount of Eq. 1
    tau: float = TrainConfig.tau  # Polyak rate of the target networks
    actor_lr: float = TrainConfig.learning_rate
    critic_lr: float = TrainConfig.learning_rate
    hidden_sizes: tuple[int, ...] = _TRAIN_DEFAULTS.hidden
    action_l2: float = TrainConfig.action_l2
    action_l2_preactivation: bool = TrainConfig.action_l2_preactivation
    twin_critics: bool = TrainConfig.twin_critics
    target_noise: float = TrainConfig.target_policy_noise
    target_noise_clip: float = TrainConfig.target_noise_clip
    policy_delay: int = TrainConfig.policy_delay
    policy_average_tau: float = TrainConfig.policy_average_tau
    goal_delta_input: bool = TrainConfig.goal_delta_input
    fine_delta_scale_m: float = TrainConfig.fine_delta_scale_m
    extension_windows_m: tuple[float, ...] = ()  # TrainConfig.extension_window_input is off
    layer_norm: bool = False  # only type-3 exploration (parameter noise) uses it; TrainConfig's noise is type 4

    @classmethod
    def from_config(cls, c: TrainConfig, extension_windows_m: tuple[float, ...] = ()) -> "DdpgSettings":
        """The learner of a training config (the one mapping of TrainConfig's fields onto these).

        ``extension_windows_m``: the tube lengths L_1..L_n when ``c.extension_window_input`` is on
        (the config names a tube set, the lengths come from the resolved one)."""
        return cls(
            gamma=c.gamma, tau=c.tau, actor_lr=c.learning_rate, critic_lr=c.learning_rate, hidden_sizes=c.hidden,
            action_l2=c.action_l2, action_l2_preactivation=c.action_l2_preactivation,
            twin_critics=c.twin_critics, target_noise=c.target_policy_noise, target_noise_clip=c.target_noise_clip,
            policy_delay=c.policy_delay, policy_average_tau=c.policy_average_tau, goal_delta_input=c.goal_delta_input,
            fine_delta_scale_m=c.fine_delta_scale_m, extension_windows_m=extension_windows_m,
            layer_norm=(c.noise_type == "type3" and c.param_noise_layer_norm),
        )


class DdpgAgent:
    """Actor, critic, their targets and optimisers, and the DDPG update."""

    def __init__(self, obs_dim: int, goal_dim: int, action_dim: int, settings: DdpgSettings):
        self.settings = settings
        self.features = GoalFeatures(obs_dim, goal_dim, settings.goal_delta_input, settings.fine_delta_scale_m, settings.extension_windows_m)
        hidden: Sequence[int] = settings.hidden_sizes
        in_dim = self.features.dim
        self.actor = Actor(in_dim, action_dim, hidden, settings.layer_norm)
        critic_class = TwinCritic if settings.twin_critics else Critic
        self.critic = critic_class(in_dim, action_dim, hidden)
        self.actor_target = Actor(in_dim, action_dim, hidden, settings.layer_norm)
        self.critic_target = critic_class(in_dim, action_dim, hidden)
        self.actor_target.load_state_dict(self.actor.state_dict())
        self.critic_target.load_state_dict(self.critic.state_dict())
        self.actor_target.requires_grad_(False)
        self.critic_target.requires_grad_(False)
        self.actor_average = None
        self._average_pair: tuple[list, list] | None = None
        if settings.policy_average_tau > 0.0:
            # a copy, not a new Actor: no draw from torch's RNG, so training is the same with or without it
            self.actor_average = copy.deepcopy(self.actor).requires_grad_(False)
            self._average_pair = (list(self.actor_average.parameters()), list(self.actor.parameters()))
        # fused Adam: one kernel per step instead of one per tensor (about 20 % of the update on CPU)
        self.actor_opt = torch.optim.Adam(self.actor.parameters(), lr=settings.actor_lr, fused=True)
        self.critic_opt = torch.optim.Adam(self.critic.parameters(), lr=settings.critic_lr, fused=True)
        self._critic_params = list(self.critic.parameters())
        self._online = list(self.actor.parameters()) + list(self.critic.parameters())
        self._target = list(self.actor_target.parameters()) + list(self.critic_target.parameters())
        self.return_floor = -1.0 / (1.0 - settings.gamma)
        self.critic_updates = 0
        self._last_actor_loss = torch.tensor(float("nan"))

    def act(self, obs: np.ndarray, goal: np.ndarray, actor: nn.Module | None = None) -> np.ndarray:
        """Deterministic actions in [-1, 1] for a batch (NumPy in, NumPy out)."""
        with torch.no_grad():
            x = self.features(torch.from_numpy(np.asarray(obs, np.float32)), torch.from_numpy(np.asarray(goal, np.float32)))
            return (actor or self.actor)(x).numpy()

    def batch_tensors(self, batch: TransitionBatch) -> tuple[torch.Tensor, ...]:
        """Torch views of a NumPy batch: (x, action, reward, x_next)."""
        goal = torch.from_numpy(batch.goal)
        x = self.features(torch.from_numpy(batch.obs), goal)
        x_next = self.features(torch.from_numpy(batch.next_obs), goal)
        return x, torch.from_numpy(batch.action), torch.from_numpy(batch.reward), x_next

    def update(self, batch: TransitionBatch, update_actor: bool = True) -> tuple[torch.Tensor, torch.Tensor]:
        """One critic and one actor gradient step and a Polyak update; returns the (detached) losses.
        With ``update_actor`` False only the critics learn (and their targets follow); the actor, its
        target and its average stay as they are."""
        x, action, reward, x_next = self.batch_tensors(batch)
        return self.update_tensors(x, action, reward, x_next, update_actor)

    def load_actor(self, policy) -> None:
        """Start from a trained policy (:class:`ctr_policy.deploy.policy_io.Policy`): its actor weights into the
        actor, its target and its average, and its input normaliser statistics; the critics stay as built.

        Raises ValueError naming what differs (input layout, widths, action size) before anything is changed."""
        mine = self.features
        theirs = policy.features
        layout = ("obs_dim", "goal_dim", "goal_delta_input", "fine_delta_scale_m", "extension_windows_m")
        for name in layout:
            a, b = getattr(theirs, name), getattr(mine, name)
            if (tuple(a) if isinstance(a, (list, tuple)) else a) != (tuple(b) if isinstance(b, (list, tuple)) else b):
                raise ValueError(f"the policy's {name} is {a!r}, this run's is {b!r}")
        own_shapes = {k: tuple(v.shape) for k, v in self.actor.state_dict().items()}
        their_state = policy.actor.state_dict()
        their_shapes = {k: tuple(v.shape) for k, v in their_state.items()}
        if own_shapes != their_shapes:
            raise ValueError(f"the policy's network ({_widths(their_shapes)}) is not this run's ({_widths(own_shapes)}, "
                             f"hidden sizes {','.join(map(str, self.settings.hidden_sizes))})")
        mine.load_stats(theirs.stats())
        for actor in (self.actor, self.actor_target, self.actor_average):
            if actor is not None:
                actor.load_state_dict(their_state)

    def set_learning_rate_scale(self, scale: float) -> None:
        """Set both optimisers' learning rates to ``scale`` times the configured ones."""
        for opt, base in ((self.actor_opt, self.settings.actor_lr), (self.critic_opt, self.settings.critic_lr)):
            for group in opt.param_groups:
                group["lr"] = base * scale

    def actor_loss(self, x: torch.Tensor) -> torch.Tensor:
        """-Q(s, mu(s)) plus the L2 action penalty, averaged over the batch.

        The penalty on tanh's output (baselines HER) loses its gradient where an output
        saturates; with ``action_l2_preactivation`` it acts on the pre-tanh value and keeps
        pulling a saturated output back.
        """
        pre = self.actor.body(x)
        pi = torch.tanh(pre)
        penalised = pre if self.settings.action_l2_preactivation else pi
        return -self.critic(x, pi).mean() + self.settings.action_l2 * torch.mean(penalised**2)

    def update_tensors(self, x, action, reward, x_next, update_actor: bool = True) -> tuple[torch.Tensor, torch.Tensor]:
        s = self.settings
        with torch.no_grad():
            # one critic: its value; twin critics: the smaller of the two (clipped double Q)
            a_next = self.actor_target(x_next)
            if s.target_noise > 0.0:  # TD3 target-policy smoothing
                noise = torch.clamp(torch.randn_like(a_next) * s.target_noise, -s.target_noise_clip, s.target_noise_clip)
                a_next = torch.clamp(a_next + noise, -1.0, 1.0)
            q_next = functools.reduce(torch.minimum, self.critic_target.q_values(x_next, a_next))
            target = torch.clamp(reward + s.gamma * q_next, self.return_floor, 0.0)
        critic_loss = sum(torch.mean((q - target) ** 2) for q in self.critic.q_values(x, action))
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()
        self.critic_updates += 1
        if not update_actor:  # the critics learn alone (actor_freeze_steps); their targets follow
            with torch.no_grad():
                torch._foreach_lerp_(list(self.critic_target.parameters()), self._critic_params, s.tau)
            return critic_loss.detach(), self._last_actor_loss
        if self.critic_updates % s.policy_delay:  # TD3's delayed policy update
            return critic_loss.detach(), self._last_actor_loss

        # The actor step needs dQ/da but not the critic's weight gradients: freeze them meanwhile.
        for p in self._critic_params:
            p.requires_grad_(False)
        actor_loss = self.actor_loss(x)
        self.actor_opt.zero_grad(set_to_none=True)
        actor_loss.backward()
        self.actor_opt.step()
        for p in self._critic_params:
            p.requires_grad_(True)

        with torch.no_grad():
            torch._foreach_lerp_(self._target, self._online, s.tau)
            if self._average_pair is not None:
                torch._foreach_lerp_(*self._average_pair, s.policy_average_tau)
        self._last_actor_loss = actor_loss.detach()
        return critic_loss.detach(), self._last_actor_loss

    @property
    def policy_actor(self) -> nn.Module:
        """The actor to evaluate and ship: the weight average when kept, else the actor."""
        return self.actor_average if self.actor_average is not None else self.actor

    def state_dict(self) -> dict:
        state = {
            "actor": self.actor.state_dict(),
            "critic": self.critic.state_dict(),
            "actor_target": self.actor_target.state_dict(),
            "critic_target": self.critic_target.state_dict(),
            "actor_opt": self.actor_opt.state_dict(),
            "critic_opt": self.critic_opt.state_dict(),
            "features": self.features.stats(),
            "critic_updates": self.critic_updates,
        }
        if self.actor_average is not None:
            state["actor_average"] = self.actor_average.state_dict()
        return state

    def load_state_dict(self, state: dict) -> None:
        self.actor.load_state_dict(state["actor"])
        self.critic.load_state_dict(state["critic"])
        self.actor_target.load_state_dict(state["actor_target"])
        self.critic_target.load_state_dict(state["critic_target"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.features.load_stats(state["features"])
        self.critic_updates = int(state.get("critic_updates", 0))  # absent in files written before the option
        if self.actor_average is not None:
            self.actor_average.load_state_dict(state.get("actor_average", state["actor"]))


def _widths(shapes: dict[str, tuple]) -> str:
    """'in -> 256 -> 256 -> out' of an actor's weight shapes (its Linear layers in order)."""
    weights = [shape for name, shape in shapes.items() if name.endswith("weight") and len(shape) == 2]
    return " -> ".join([str(weights[0][1])] + [str(w[0]) for w in weights]) if weights else "no linear layers"
