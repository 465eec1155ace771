"""Training-time domain randomisation of the simulated robot (issue #10): tubes, tip noise, delay.

:class:`DomainRandomization` says what is randomised (everything off by default);
:class:`RandomizedCtrReach` is :class:`ctr_sim.envs.env.BatchedCtrReach` with a freshly perturbed plant
at every ``reset``. The perturbations are those of the robustness evaluation
(``python -m ctr_policy.robustness``), drawn at random instead of swept:

* **tube parameters**: each tube's pre-curvature kappa_i times an independent draw of
  U[1 - s, 1 + s] and each overall length L_i plus an independent draw of U[-d, d] (m), built with
  :func:`ctr_sim.core.tubes.scaled_tubes`. The perturbed tubes are the plant: the forward kinematics
  (Eqs. 10-11), the constraints of Eqs. 4-5 that every action is projected onto after Eq. 7's
  increment, and the joints the goals are drawn from all use them. ``env.tubes`` stays the nominal
  set, the model a policy is trained for, evaluated on and saved with.
* **tip noise**: Gaussian noise of std ``tip_noise_m`` per axis on the tip in the ``observation``
  (the last three entries of Eq. 2's observation + tip) only. ``achieved_goal``, the reward of Eq. 9,
  ``is_success`` and ``error_m`` stay on the true tip (asymmetric, as in sim-to-real domain
  randomisation: what the policy sees is noisy, what it is rewarded for is the true state; HER
  relabels with the true achieved goals).
* **command delay**: a command given at step t reaches the plant at step t + k, the first k steps
  of an episode apply nothing (the robot holds still), and the commands still pending when an
  episode ends are dropped; the semantics of ``ctr_policy.evaluation.rollout.Disturbance``.
  k is drawn from {0, ..., ``command_delay_steps``}.

One draw (tubes and k) per episode *batch*: every robot of the batch shares one tube set (the
kinematics step the batch in one NumPy call), and all episodes of a batch start together. The
draws come from generators of their own, seeded from the env's seed (one for the plant and delay,
one for the noise), so a run is reproducible from its seed and the goal and joint draws of
``np_random`` are not shifted by the randomisation's. ``ctr_policy.learning.train.Trainer`` builds
this env from the ``dr_*`` options of ``TrainConfig`` when any is on, and evaluates on the nominal
plant.
"""

from __future__ import annotations

import json
import math
import numbers
from collections import deque
from dataclasses import dataclass

import numpy as np

from ctr_sim.envs.env import BatchedCtrReach
from ctr_sim.core.tubes import TubeSet, scaled_tubes

# Second words of the randomisation generators' seeds (apart from the env's own stream).
PLANT_STREAM = 20_201_021
NOISE_STREAM = 20_201_022


def max_length_offset_m(tubes: TubeSet) -> float:
    """The largest ``length_offset_m`` allowed for ``tubes`` (m): half the smallest gap between
    consecutive tube lengths (so that independent offsets keep the lengths ordered, as the tip
    ordering of Eq. 5 needs) and half the shortest curved length (so every tube keeps a curved part)."""
    lengths = tubes.lengths_m
    gaps = [lengths[i] - lengths[i + 1] for i in range(tubes.n_tubes - 1)]
    return round(0.5 * min(gaps + [t.curved_length_m for t in tubes.tubes]), 9)  # to the nanometre: 25 mm, not 24.999...99 mm


def _is_real(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, bool) and math.isfinite(value)


@dataclass(frozen=True)
class DomainRandomization:
    """What is randomised at every reset of :class:`RandomizedCtrReach` (all off by default).

    Attributes:
        curvature_scale_range: s in [0, 1): each tube's curvature is multiplied by its own
            U[1 - s, 1 + s] draw (0.1: +-10 %).
        length_offset_m: d >= 0 (m): each tube's overall length plus its own U[-d, d] draw;
            at most :func:`max_length_offset_m` of the tube set (checked by the env).
        tip_noise_m: std (m) of the Gaussian noise added per axis to the observed tip.
        command_delay_steps: K >= 0: each episode batch's delay is drawn from {0, ..., K} steps;
            K must be shorter than an episode (checked by the env).
    """

    curvature_scale_range: float = 0.0
    length_offset_m: float = 0.0
    tip_noise_m: float = 0.0
    command_delay_steps: int = 0
    manufacturing_error: float = 0.0

    def __post_init__(self) -> None:
        if not (_is_real(self.curvature_scale_range) and 0.0 <= self.curvature_scale_range < 1.0):
            raise ValueError(f"curvature_scale_range: must be a finite value in [0, 1), got {self.curvature_scale_range!r}")
        if not (_is_real(self.length_offset_m) and self.length_offset_m >= 0.0):
            raise ValueError(f"length_offset_m: must be a finite value >= 0 m, got {self.length_offset_m!r}")
        if not (_is_real(self.tip_noise_m) and self.tip_noise_m >= 0.0):
            raise ValueError(f"tip_noise_m: must be a finite standard deviation >= 0 m, got {self.tip_noise_m!r}")
        if not (isinstance(self.command_delay_steps, numbers.Integral) and not isinstance(self.command_delay_steps, bool)
                and self.command_delay_steps >= 0):
            raise ValueError(f"command_delay_steps: must be an integer >= 0, got {self.command_delay_steps!r}")
        if not (_is_real(self.manufacturing_error) and 0.0 <= self.manufacturing_error < 0.5):
            raise ValueError(f"manufacturing_error: must be a finite value in [0, 0.5), got {self.manufacturing_error!r}")

    @property
    def enabled(self) -> bool:
        """Whether anything is randomised."""
        return bool(self.curvature_scale_range or self.length_offset_m or self.tip_noise_m or self.command_delay_steps
                    or self.manufacturing_error)

    def check_plant(self, tubes: TubeSet, episode_steps: int) -> None:
        """Raise ``ValueError`` naming the field when the settings do not fit ``tubes`` / the episode length."""
        bound_m = max_length_offset_m(tubes)
        if self.length_offset_m > bound_m:
            raise ValueError(f"length_offset_m: must be at most {bound_m:g} m for these tubes (half the smallest length gap "
                             f"or curved length), got {self.length_offset_m!r}")
        if self.command_delay_steps >= episode_steps:
            raise ValueError(f"command_delay_steps: must be less than the episode length ({episode_steps} steps), "
                             f"got {self.command_delay_steps!r}")


class RandomizedCtrReach(BatchedCtrReach):
    """:class:`BatchedCtrReach` on a plant drawn anew at every :meth:`reset` (see the module docstring).

    ``tubes`` is the nominal tube set (``env.tubes``); ``plant_tubes`` the current draw. With
    ``randomization`` off the env behaves exactly as :class:`BatchedCtrReach` of the same seed.
    Attributes of the current batch: ``plant_tubes``, ``curvature_scales`` and ``length_offsets_m``
    (per tube), ``command_delay_steps`` (k).
    """

    def __init__(self, tubes, randomization: DomainRandomization, num_envs: int = 1, step_preset: str = "release",
                 max_episode_steps: int | None = None, goal_tolerance_m: float = 1.0e-3, full_reset: bool = False,
                 terminate_on_success: bool = False, seed: int | None = None, workspace_goal_fraction: float = 0.0,
                 plant: str = "dominant_stiffness") -> None:
        super().__init__(tubes, num_envs=num_envs, step_preset=step_preset, max_episode_steps=max_episode_steps,
                         goal_tolerance_m=goal_tolerance_m, full_reset=full_reset, terminate_on_success=terminate_on_success, seed=seed,
                         workspace_goal_fraction=workspace_goal_fraction, plant=plant)
        if not isinstance(randomization, DomainRandomization):
            raise ValueError(f"randomization: must be a DomainRandomization, got {type(randomization).__name__}")
        if randomization.manufacturing_error and plant != "cosserat":
            raise ValueError("manufacturing_error: perturbs diameters and moduli, which only the cosserat plant uses")
        randomization.check_plant(self.tubes, self.max_episode_steps)
        if self.workspace_goal_fraction > 0.0 and (randomization.curvature_scale_range > 0.0 or randomization.length_offset_m > 0.0):
            raise ValueError("workspace_goal_fraction: the workspace-goal pool is of the nominal tubes, so with the tube parameters "
                             "randomised (curvature_scale_range, length_offset_m) its goals may be out of the plant's reach; "
                             "use one or the other")
        self.randomization = randomization
        # Own generators (saved in training checkpoints, randomization_state).
        self.randomization_generators = {
            "plant": np.random.default_rng(None if seed is None else [seed, PLANT_STREAM]),
            "noise": np.random.default_rng(None if seed is None else [seed, NOISE_STREAM]),
        }
        self._plant = self.tubes
        self.curvature_scales = np.ones(self.n_tubes)
        self.length_offsets_m = np.zeros(self.n_tubes)
        self.command_delay_steps = 0
        self.manufacture_seed = -1  # the seed of the current manufacturing-error draw (-1: none)
        self._pending: deque = deque()

    @property
    def plant_tubes(self) -> TubeSet:
        """The current draw of the plant's tubes (the nominal ones before the first reset)."""
        return self._plant

    def draw_plant(self) -> None:
        """A new plant for the whole batch: tube parameters and the delay k (no draw for what is off)."""
        r, rng, n = self.randomization, self.randomization_generators["plant"], self.n_tubes
        s, d = r.curvature_scale_range, r.length_offset_m
        scales = 1.0 + rng.uniform(-s, s, n) if s > 0.0 else np.ones(n)
        offsets_m = rng.uniform(-d, d, n) if d > 0.0 else np.zeros(n)
        delay = int(rng.integers(0, r.command_delay_steps + 1)) if r.command_delay_steps else 0
        manufacture_seed = int(rng.integers(0, 2**31)) if r.manufacturing_error else -1
        self._use_plant(scales, offsets_m, delay, manufacture_seed)

    def _use_plant(self, curvature_scales: np.ndarray, length_offsets_m: np.ndarray, command_delay_steps: int,
                   manufacture_seed: int = -1) -> None:
        """Make the given draw the current plant (tubes and delay), with no command pending."""
        r = self.randomization
        self.curvature_scales = np.asarray(curvature_scales, dtype=float).reshape(self.n_tubes)
        self.length_offsets_m = np.asarray(length_offsets_m, dtype=float).reshape(self.n_tubes)
        randomized = r.curvature_scale_range > 0.0 or r.length_offset_m > 0.0
        self._plant = scaled_tubes(self.tubes, self.curvature_scales, self.length_offsets_m) if randomized else self.tubes
        self.manufacture_seed = int(manufacture_seed)
        if self.manufacture_seed >= 0:
            from ctr_sim.core.plants import manufactured_tubes, with_preset_mechanics

            self._plant = manufactured_tubes(with_preset_mechanics(self._plant), r.manufacturing_error, self.manufacture_seed)
        self.command_delay_steps = int(command_delay_steps)
        self._pending = deque(np.zeros((self.command_delay_steps, self.num_envs, self.action_dim)))

    def reset(self, goals_m: np.ndarray | None = None, full: bool | None = None) -> dict[str, np.ndarray]:
        """Draw a new plant, project the joints kept from the last episode onto its Eqs. 4-5, then reset as the base env."""
        self.draw_plant()
        if self.alpha_rad is not None:
            self.set_joints(self.alpha_rad, self.beta_m)
        return super().reset(goals_m=goals_m, full=full)

    def observe(self) -> dict[str, np.ndarray]:
        """Eq. 2's observation with the noisy tip; ``achieved_goal`` is the true tip."""
        obs = super().observe()
        sigma = self.randomization.tip_noise_m
        if sigma > 0.0:
            noisy = self.tip_m + self.randomization_generators["noise"].normal(0.0, sigma, self.tip_m.shape)
            obs["observation"][:, -3:] = noisy
        return obs

    def apply_actions(self, actions: np.ndarray) -> None:
        """Eq. 7 on the plant with the command of k steps ago (nothing during the first k steps)."""
        actions = self.checked_actions(actions)
        if self.command_delay_steps:
            self._pending.append(actions)
            actions = self._pending.popleft()
        super().apply_actions(actions)

    def randomization_state(self) -> str:
        """The generators' states and the current draw as JSON (for a training checkpoint; the pending
        commands are not kept: checkpoints are written between episode batches, where they are dropped)."""
        return json.dumps({"generators": {name: g.bit_generator.state for name, g in self.randomization_generators.items()},
                           "curvature_scales": self.curvature_scales.tolist(), "length_offsets_m": self.length_offsets_m.tolist(),
                           "command_delay_steps": self.command_delay_steps, "manufacture_seed": self.manufacture_seed})

    def load_randomization_state(self, text: str) -> None:
        """Restore :meth:`randomization_state`'s output: the same next draws and the same current plant."""
        data = json.loads(text)
        for name, saved in data["generators"].items():
            self.randomization_generators[name].bit_generator.state = saved
        self._use_plant(data["curvature_scales"], data["length_offsets_m"], data["command_delay_steps"], data.get("manufacture_seed", -1))
