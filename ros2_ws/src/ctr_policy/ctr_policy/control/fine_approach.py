"""A model-free fine-approach stage: a local Jacobian estimated from the robot's own recent motions.

No kinematic model is used: the controller knows only the number of tubes and the per-step limits
(what an action of magnitude 1 means), and observes the joints (encoders, Eq. 2) and the measured
tip. Batched over many robots.

Estimate (:class:`LocalJacobian`): after every step it stores the pair (dq, dp) of the joint motion
that actually happened, in action units (wrapped rotation / rotation step, extension / extension
step; a joint held by a constraint of Eqs. 4-5 shows no motion), and the measured tip motion (m).
Over the last ``window`` pairs it solves the ridge-regularised least squares

    J = argmin sum_k ||dp_k - J dq_k||^2 + ridge ||J - J_prev||^2
      = (sum_k dp_k dq_k^T + ridge J_prev) (sum_k dq_k dq_k^T + ridge I)^-1,

so directions the recent motions did not excite keep the previous estimate (the prior starts at
zero, so such directions are simply not used).

Control (:class:`FineApproach`): damped least squares on the estimate, ``a = J^T (J J^T +
lambda^2 I)^-1 gain e`` with ``e`` the measured error shortened to ``max_error_step_m``, restricted
to steps that keep the tube bases in the order of Eq. 4 (:func:`base_ordered_step`), scaled
down uniformly to ``max_action``. Before the window holds ``2n`` pairs (a cold start) it probes:
one joint at a time, ``probe_action`` in alternating directions.

Combined (:class:`PolicyWithFineApproach`): the learned policy drives the robot until the measured
error falls within ``switch_radius_m``, then the fine stage takes over (the window is already
filled by the policy's own approach motions, so no probing); back to the policy beyond
``exit_radius_m`` or when the fine stage stalls (no 10 % cut of its best error in
``patience_steps``, counted from the error at which the goal last changed, so a path's next
waypoint is not judged by the error reached on the last one), for
``cooldown_steps``. A policy that stalls on a goal (no 10 % cut in ``policy_patience_steps``)
within ``stall_switch_radius_m`` hands over too (3 and more tubes: 2 mm). The hand-over depends on the tube count when no
settings are given (:func:`combined_settings`: 3 mm for 2 tubes, with a probe on entry for a path's
later waypoints only; 1 mm and no probe on entry for 3 and more). The success rule noise cannot end early is the evaluation's
:class:`ctr_policy.evaluation.rollout.StopRule` (a filtered tip and a dwell), which applies to any
controller. Tuning and figures: docs/precision.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctr_policy.control.jacobian_controller import damped_least_squares
from ctr_sim.core.mdp import joints_from_observation
from ctr_sim.core.limits import StepLimits
from ctr_sim.core.kinematics import wrap_angle_rad


@dataclass
class FineSettings:
    """Settings of the model-free fine stage (tuned on seeds 101 and 102, see docs/precision.md)."""

    window: int = 12
    """(dq, dp) pairs in the least-squares window."""
    ridge: float = 1e-2
    """Ridge weight (action units squared) pulling the estimate to the previous one."""
    min_motion: float = 1e-3
    """Pairs whose joint motion (action units, Euclidean) is smaller are not stored."""
    gain: float = 0.6
    """Fraction of the (shortened) error to remove per step."""
    damping_m: float = 1e-4
    """lambda of the damped least squares (m per unit action)."""
    max_error_step_m: float = 0.002
    """Longest error vector (m) one step aims to remove."""
    max_action: float = 0.5
    """Largest action entry of the fine stage (a fraction of the per-step limits)."""
    probe_action: float = 0.2
    """Action of the probing moves of a cold start."""
    switch_radius_m: float = 0.003
    """Combined controller: the fine stage takes over within this measured error (m)."""
    exit_radius_m: float = 0.006
    """Combined controller: back to the policy beyond this measured error (m)."""
    patience_steps: int = 15
    """Combined controller: back to the policy when the fine stage has not cut its best error by
    10 % for this many steps (while the error exceeds ``settled_m``)."""
    settled_m: float = 5e-5
    """Combined controller: below this measured error (m) a stall is convergence, not a failure."""
    cooldown_steps: int = 10
    """Combined controller: steps the policy keeps control after a stall before the fine stage may
    take over again (its motions also refresh the estimate), unless the policy stalls itself first
    (``stall_switch_radius_m``)."""
    respect_base_order: bool = True
    """Solve the damped least squares for a motion the tube bases can make: the extensions keep the
    base order of Eq. 4 (beta_1 <= ... <= beta_n <= 0) after the step. Joints that would cross are
    moved together (tied at the neighbour's new position) and the solve repeated on the remaining
    joints (:func:`base_ordered_step`); without it, a step that pushes a base into its neighbour is
    changed by the robot's projection into a motion the estimate did not plan. Needs no kinematic
    model: the joints are the encoders, and the base order is the robot's build. Only the order is
    kept: the other bounds of Eqs. 4-5 (beta_i >= -L_i and the tip order, which need the lengths) are
    still the robot's projection's, and so are the probing moves of a cold start. The order is
    checked on the step before it is scaled down to ``max_action``."""
    stall_switch_radius_m: float = 0.0
    """Combined controller: the fine stage also takes over within this measured error (m) when the
    policy has not cut its best error on the goal by 10 % for ``policy_patience_steps`` steps, and
    then also during the ``cooldown_steps`` after a stall of its own (0: off). At most
    ``exit_radius_m``, or the fine stage would hand back at once."""
    policy_patience_steps: int = 4
    """Combined controller: steps of the policy without a 10 % cut that count as a stall (see
    ``stall_switch_radius_m``)."""
    probe_on_entry: bool = True
    """Combined controller: on taking over a goal that replaced an earlier one since the last reset
    (a path's next waypoint), forget the pairs of the policy's (large, far) motions and probe the 2n
    joints one at a time around the current pose first. The first goal after a reset (a reach goal,
    an evaluation episode) is taken over without the probe: its moves (``probe_action``) are of the
    size of a 0.25 mm tip noise, and the estimate they give under noise cost 2-4 points of goals held
    (docs/precision.md, "The 2-tube hand-over under tip noise"), while on a path the probe is what
    lets the fine stage follow the moving goal."""

    def __post_init__(self) -> None:
        if self.window < 1:
            raise ValueError(f"window: must be >= 1, got {self.window!r}")
        for name in ("ridge", "gain", "damping_m", "max_error_step_m", "max_action", "probe_action", "switch_radius_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        if not (np.isfinite(self.stall_switch_radius_m) and self.stall_switch_radius_m >= 0.0):
            raise ValueError(f"stall_switch_radius_m: must be a finite number >= 0, got {self.stall_switch_radius_m!r}")
        if self.stall_switch_radius_m > self.exit_radius_m:
            raise ValueError(f"stall_switch_radius_m: must be <= exit_radius_m ({self.exit_radius_m}), got {self.stall_switch_radius_m!r}")
        if self.policy_patience_steps < 1:
            raise ValueError(f"policy_patience_steps: must be >= 1, got {self.policy_patience_steps!r}")
        if self.patience_steps < 1 or self.cooldown_steps < 0:
            raise ValueError(f"patience_steps must be >= 1 and cooldown_steps >= 0, got {self.patience_steps!r}, {self.cooldown_steps!r}")
        if not self.exit_radius_m >= self.switch_radius_m:
            raise ValueError(f"exit_radius_m: must be >= switch_radius_m ({self.switch_radius_m}), got {self.exit_radius_m!r}")


# Hand-over of the combined controller by tube count: FineSettings fields that differ from the
# defaults. Chosen on the tuning seeds 101 / 102 and confirmed on the reported seeds 11 / 13
# (docs/precision.md, "Hand-over by tube count"): on 2 tubes the early 3 mm hand-over (the
# defaults) is better; on 3 and 4 tubes a 1 mm one, so that the slower fine stage does not cost the
# far goals their last steps, and without the probe on entry, whose moves at the 1 mm edge kept a
# filtered stop rule (window 5, dwell 3) from ending the episode on a true tip within tolerance.
# The stall hand-over at 2 mm (3 and more tubes) was chosen on the paper's shapes (docs/precision.md,
# "Where the bases meet"): it is what lets the fine stage take a waypoint the policy cannot close.
HANDOVER_BY_TUBES = {2: {}}
HANDOVER_DEFAULT = {"switch_radius_m": 0.001, "exit_radius_m": 0.002, "probe_on_entry": False, "stall_switch_radius_m": 0.002}


def combined_settings(n_tubes: int) -> FineSettings:
    """The default :class:`FineSettings` of :class:`PolicyWithFineApproach` for ``n_tubes`` tubes."""
    return FineSettings(**HANDOVER_BY_TUBES.get(int(n_tubes), HANDOVER_DEFAULT))


BASE_ORDER_SLACK_M = 1e-12
"""Extensions within this (m) of their neighbour's (or of 0) count as in order: rounding, not a crossing."""


def base_order_violated(beta_m: np.ndarray, extension_action: np.ndarray, extension_step_m: float,
                        slack_m: float = BASE_ORDER_SLACK_M) -> np.ndarray:
    """Robots (N,) whose extensions ``beta_m`` (N, n) moved by ``extension_action`` (N, n, units of
    ``extension_step_m``) would leave the base order of Eq. 4: beta_1 <= ... <= beta_n <= 0."""
    after = beta_m + extension_action * extension_step_m
    return np.any(after[:, :-1] > after[:, 1:] + slack_m, axis=1) | (after[:, -1] > slack_m)


def base_ordered_step(jacobian: np.ndarray, target_m: np.ndarray, beta_m: np.ndarray, extension_step_m: float,
                      damping_m: float) -> np.ndarray:
    """The damped least-squares action (2n,) of one robot for the tip motion ``target_m`` (3,) on the
    estimate ``jacobian`` (3, 2n), restricted to motions that keep the base order of Eq. 4.

    Active set, grown until the step is feasible (at most n + 1 solves): a pair of tubes whose bases
    would cross is tied (both end the step at the same extension; the group moves as one joint of
    the outer tube's column plus the inner tubes' fixed offsets), and an outer tube that would leave
    its carriage's travel (beta_n > 0) is pinned at 0. The current extensions must satisfy the order
    (they do: the robot projects every command onto Eqs. 4-5). A constraint once added stays for the
    step (no release test), so the result is feasible but not always the constrained optimum.
    """
    m = jacobian.shape[1]
    n = m // 2
    beta = np.asarray(beta_m, dtype=float)
    tied = np.zeros(n - 1, dtype=bool)  # tied[i]: tube i ends the step at tube i + 1's extension
    pinned = False  # the group of the outer tube ends the step at 0
    for _ in range(n + 1):
        # the extension joint that carries each tube's motion: the outermost tube of its tied group
        carrier = np.arange(n)
        for i in range(n - 2, -1, -1):
            if tied[i]:
                carrier[i] = carrier[i + 1]
        basis = np.zeros((m, m))
        offset = np.zeros(m)
        columns: dict[int, int] = {}
        for j in range(m):
            if j % 2 == 0:  # rotations are free
                columns.setdefault(j, len(columns))
                basis[j, columns[j]] = 1.0
                continue
            tube = j // 2
            outer = carrier[tube]
            if pinned and outer == n - 1:
                offset[j] = -beta[tube] / extension_step_m
                continue
            # a_j = a_outer + (beta_outer - beta_j) / step: the tube ends at the carrier's new extension
            offset[j] = (beta[outer] - beta[tube]) / extension_step_m
            key = 2 * outer + 1
            columns.setdefault(key, len(columns))
            basis[j, columns[key]] = 1.0
        basis = basis[:, : len(columns)]
        reduced, _ = damped_least_squares((jacobian @ basis)[None], (target_m - jacobian @ offset)[None], damping_m)
        action = basis @ reduced[0] + offset
        after = beta + action[1::2] * extension_step_m
        cross = (after[:-1] > after[1:] + BASE_ORDER_SLACK_M) & ~tied
        out = bool(after[-1] > BASE_ORDER_SLACK_M) and not pinned
        if not cross.any() and not out:
            return action
        tied |= cross
        pinned = pinned or out
    return action


class LocalJacobian:
    """Per-robot tip Jacobian (N, 3, 2n) in metres per unit action, from recent (dq, dp) pairs."""

    def __init__(self, num_envs: int, n_tubes: int, limits: StepLimits, settings: FineSettings):
        self.num_envs, self.n_tubes, self.limits, self.settings = int(num_envs), int(n_tubes), limits, settings
        m = 2 * self.n_tubes
        self.dq = np.zeros((self.num_envs, settings.window, m))
        self.dp = np.zeros((self.num_envs, settings.window, 3))
        self.filled = np.zeros(self.num_envs, dtype=np.int64)  # valid pairs (at most window)
        self.slot = np.zeros(self.num_envs, dtype=np.int64)  # next ring-buffer slot
        self.jacobian = np.zeros((self.num_envs, 3, m))
        self._last: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    def observe(self, alpha_rad: np.ndarray, beta_m: np.ndarray, tip_m: np.ndarray) -> None:
        """Record the motion since the last call and refresh the estimate."""
        if self._last is not None:
            alpha0, beta0, tip0 = self._last
            dq = np.empty((self.num_envs, 2 * self.n_tubes))
            dq[:, 0::2] = wrap_angle_rad(alpha_rad - alpha0) / self.limits.rotation_rad
            dq[:, 1::2] = (beta_m - beta0) / self.limits.extension_m
            moved = np.linalg.norm(dq, axis=1) >= self.settings.min_motion
            rows = np.flatnonzero(moved)
            self.dq[rows, self.slot[rows]] = dq[rows]
            self.dp[rows, self.slot[rows]] = (tip_m - tip0)[rows]
            self.slot[rows] = (self.slot[rows] + 1) % self.settings.window
            self.filled[rows] = np.minimum(self.filled[rows] + 1, self.settings.window)
            if rows.size:
                self._refresh(rows)
        self._last = (alpha_rad.copy(), beta_m.copy(), np.array(tip_m, dtype=float, copy=True))

    def _refresh(self, rows: np.ndarray) -> None:
        ridge = self.settings.ridge
        dq, dp = self.dq[rows], self.dp[rows]
        gram = np.swapaxes(dq, 1, 2) @ dq + ridge * np.eye(dq.shape[2])[None]  # (r, m, m)
        cross = np.swapaxes(dp, 1, 2) @ dq + ridge * self.jacobian[rows]  # (r, 3, m)
        # J gram = cross  ->  gram^T J^T = cross^T (gram is symmetric)
        self.jacobian[rows] = np.swapaxes(np.linalg.solve(gram, np.swapaxes(cross, 1, 2)), 1, 2)

    def forget(self, rows: np.ndarray) -> None:
        """Drop the pairs and the estimate of the robots ``rows`` (a boolean mask or indices)."""
        self.filled[rows] = 0
        self.slot[rows] = 0
        self.jacobian[rows] = 0.0

    def ready(self) -> np.ndarray:
        """Robots whose window holds at least 2n pairs."""
        return self.filled >= 2 * self.n_tubes


class FineApproach:
    """Model-free damped-least-squares control on :class:`LocalJacobian` (see the module docstring)."""

    def __init__(self, n_tubes: int, limits: StepLimits | None = None, settings: FineSettings | None = None):
        self.n_tubes = int(n_tubes)
        self.limits = limits or StepLimits()
        self.settings = settings or FineSettings()
        self.estimate: LocalJacobian | None = None
        self._probe_step = None
        self._beta_m: np.ndarray | None = None  # the extensions of the last observe()

    def reset(self, num_envs: int) -> None:
        """Forget every estimate (new episodes)."""
        self.estimate = LocalJacobian(num_envs, self.n_tubes, self.limits, self.settings)
        self._probe_step = np.zeros(num_envs, dtype=np.int64)

    @property
    def probe_steps(self) -> np.ndarray | None:
        """Per robot, how many probe actions it has been sent since its estimate was last
        forgotten (None before :meth:`reset`): the next probe moves joint ``k % 2n``."""
        return self._probe_step

    def restart_probe(self, rows: np.ndarray) -> None:
        """Forget the estimate of the robots ``rows`` (a boolean mask or indices) and start their
        probe sequence anew, as on a fresh estimate (a path's later waypoint, see
        :attr:`FineSettings.probe_on_entry`)."""
        self.estimate.forget(rows)
        self._probe_step[rows] = 0

    def observe(self, obs: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        alpha, beta, tip = joints_from_observation(obs, self.n_tubes)
        if self.estimate is None or self.estimate.num_envs != len(alpha):
            self.reset(len(alpha))
        self.estimate.observe(alpha, beta, tip)
        self._beta_m = np.array(beta, dtype=float)
        return alpha, beta, tip

    def command(self, tip_m: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        """Fine-stage actions (N, 2n) from the current estimate (probing where it is not ready)."""
        s = self.settings
        error = np.asarray(goal_m, dtype=float) - tip_m
        norm = np.linalg.norm(error, axis=1, keepdims=True)
        error = error * np.minimum(1.0, s.max_error_step_m / np.maximum(norm, 1e-300))
        if self._beta_m is None or len(self._beta_m) != len(error):
            raise RuntimeError("FineApproach.command: call observe() with the robots' observations first")
        target = s.gain * error
        action, _ = damped_least_squares(self.estimate.jacobian, target, s.damping_m)
        if s.respect_base_order:
            step_m = self.limits.extension_m
            for r in np.flatnonzero(base_order_violated(self._beta_m, action[:, 1::2], step_m)):
                action[r] = base_ordered_step(self.estimate.jacobian[r], target[r], self._beta_m[r], step_m, s.damping_m)
        peak = np.max(np.abs(action), axis=1, keepdims=True)
        action = action * np.minimum(1.0, s.max_action / np.maximum(peak, 1e-300))
        cold = ~self.estimate.ready()
        if cold.any():
            m = 2 * self.n_tubes
            k = self._probe_step[cold]
            probe = np.zeros((int(cold.sum()), m))
            probe[np.arange(len(k)), k % m] = s.probe_action * np.where((k // m) % 2 == 0, 1.0, -1.0)
            action[cold] = probe
            self._probe_step[cold] += 1
        return action

    def act(self, obs: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        """Actions (N, 2n) in [-1, 1] for observations (N, 3n + 3) and goals (N, 3) in metres."""
        _, _, tip = self.observe(obs)
        return self.command(tip, goal_m).astype(np.float32)


class PolicyWithFineApproach:
    """The learned policy far from the goal, :class:`FineApproach` near it (see the module docstring)."""

    def __init__(self, policy_act, n_tubes: int, limits: StepLimits | None = None, settings: FineSettings | None = None):
        self.policy_act = policy_act
        self.fine = FineApproach(n_tubes, limits, settings if settings is not None else combined_settings(n_tubes))
        self.settings = self.fine.settings
        self.fine_mode: np.ndarray | None = None

    def reset(self, num_envs: int) -> None:
        self.fine.reset(num_envs)
        self.fine_mode = np.zeros(num_envs, dtype=bool)
        self._best_m = np.full(num_envs, np.inf)
        self._since_best = np.zeros(num_envs, dtype=np.int64)
        self._cooldown = np.zeros(num_envs, dtype=np.int64)
        self._goal_m = np.full((num_envs, 3), np.nan)
        self._goals_seen = np.zeros(num_envs, dtype=np.int64)  # distinct goals since the reset
        self._policy_best_m = np.full(num_envs, np.inf)  # the policy's stall watch (stall_switch_radius_m)
        self._policy_since_best = np.zeros(num_envs, dtype=np.int64)

    def act(self, obs: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        s = self.settings
        _, _, tip = self.fine.observe(obs)
        if self.fine_mode is None or len(self.fine_mode) != len(tip):
            self.reset(len(tip))
            self.fine.observe(obs)
        goal = np.asarray(goal_m, dtype=float)
        error = np.linalg.norm(goal - tip, axis=1)
        # A new goal (the next waypoint of a path) resets the error the stall watch must cut by 10 %
        # to the error at that moment: the best error of the old goal is not held against the new
        # one, while the steps since the last cut keep counting (a stuck robot still stalls).
        moved = np.any(goal != self._goal_m, axis=1)
        self._goal_m = goal.copy()
        self._goals_seen += moved
        self._best_m = np.where(moved, error, self._best_m)
        improved = error < 0.9 * self._best_m
        self._best_m = np.where(self.fine_mode & improved, error, self._best_m)
        self._since_best = np.where(self.fine_mode & ~improved, self._since_best + 1, 0)
        stalled = self.fine_mode & (self._since_best >= s.patience_steps) & (error > s.settled_m)
        leave = self.fine_mode & ((error > s.exit_radius_m) | stalled)
        self._cooldown = np.where(leave, s.cooldown_steps, np.maximum(self._cooldown - 1, 0))
        # the policy's stall watch: steps on this goal without a 10 % cut of its best error
        policy_improved = error < 0.9 * self._policy_best_m
        restart = moved | self.fine_mode | policy_improved
        self._policy_best_m = np.where(restart, error, self._policy_best_m)
        self._policy_since_best = np.where(restart, 0, self._policy_since_best + 1)
        policy_stalled = (self._policy_since_best >= s.policy_patience_steps) & (error <= s.stall_switch_radius_m)
        # a stalled policy has had the chance the cooldown gives it: its stall ends the cooldown
        enter = ~self.fine_mode & (((self._cooldown == 0) & (error <= s.switch_radius_m)) | policy_stalled)
        self._best_m = np.where(enter, error, self._best_m)
        self._since_best = np.where(enter, 0, self._since_best)
        self.fine_mode = (self.fine_mode & ~leave) | enter
        # the probe: on taking over a later goal, or on the first goal change in fine mode (a path's second waypoint)
        later = self._goals_seen >= 2
        probe = (enter & later) | (self.fine_mode & ~enter & moved & (self._goals_seen == 2)) if s.probe_on_entry else np.zeros_like(enter)
        if probe.any():  # a path's later waypoint (see FineSettings.probe_on_entry)
            self.fine.restart_probe(probe)
        action = np.asarray(self.policy_act(obs, goal_m), dtype=float).copy()
        if self.fine_mode.any():
            fine = self.fine.command(tip, goal_m)
            action[self.fine_mode] = fine[self.fine_mode]
        return action.astype(np.float32)
