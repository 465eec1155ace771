"""A model-based baseline: damped-least-squares Jacobian control on the nominal kinematics (ROS-free).

Batched over many robots (one NumPy call per step), closed loop on the *measured* tip. With the
joints q = (alpha_1, beta_1, ..., alpha_n, beta_n) in the action order of Eq. 7 and the action
a in [-1, 1]^(2n) (an increment of a * the per-step limit, exactly what the environment applies):

1. ``e = goal - measured_tip`` (m), shortened to at most ``max_error_step_m`` so that far from the
   goal every step stays where the linearisation holds.
2. ``J_a = d tip / d q * diag(step limits)``: forward differences of the dominant-stiffness tip of
   Eq. 11 (:func:`ctr_sim.core.kinematics.tip_positions`) with the controller's own (nominal) tube set,
   so ``J_a a`` is the tip motion (m) of action ``a``.
3. Damped least squares, ``a = J_a^T (J_a J_a^T + lambda^2 I)^-1 (gain e)`` plus a null-space
   term ``(I - J_a^# J_a) z`` whose ``z`` moves the extensions away from the constraints of
   Eqs. 4 and 5 (a quadratic penalty on every constraint closer than ``limit_margin_m``).
4. The constraint projection the environment applies: a constraint row of Eqs. 4-5 that the
   commanded extensions would cross becomes an equality (active set): the step is solved again in
   the joint directions that keep that row's slack (a bound freezes one extension; an ordering row
   lets the two tubes move only together), up to ``projection_passes`` times.
5. The action is scaled down uniformly (direction kept) until every entry is within [-1, 1]; the
   environment then clips, wraps alpha and projects beta as for any other controller.

The controller needs only the joints (read from the observation, Eq. 2: cos, sin, beta per tube)
and the measured tip (the observation's last three entries), so it runs on the same inputs as the
learned policy. Tuning is in docs/precision.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ctr_sim.core.limits import StepLimits
from ctr_sim.core.mdp import action_size, joints_from_observation
from ctr_sim.core.kinematics import tip_positions
from ctr_sim.core.tubes import TubeSet, resolve_tubes


def extension_constraints(tubes: TubeSet) -> tuple[np.ndarray, np.ndarray]:
    """Eqs. 4 and 5 as linear inequalities ``G beta <= h`` (G: (rows, n), h: (rows,) in m).

    Rows: beta_i <= 0, -beta_i <= L_i, beta_i - beta_{i+1} <= 0 (bases ordered) and
    beta_{i+1} - beta_i <= L_i - L_{i+1} (tips ordered).
    """
    n = tubes.n_tubes
    lengths = np.asarray(tubes.lengths_m, dtype=float)
    rows, bounds = [], []
    for i in range(n):
        row = np.zeros(n)
        row[i] = 1.0
        rows.append(row)
        bounds.append(0.0)
        rows.append(-row)
        bounds.append(lengths[i])
    for i in range(n - 1):
        row = np.zeros(n)
        row[i], row[i + 1] = 1.0, -1.0
        rows.append(row)
        bounds.append(0.0)
        rows.append(-row)
        bounds.append(lengths[i] - lengths[i + 1])
    return np.asarray(rows), np.asarray(bounds)


def tip_jacobian(tubes: TubeSet, alpha_rad: np.ndarray, beta_m: np.ndarray, rotation_step_m: float = 1e-6,
                 extension_step_m: float = 1e-7, cosserat_tracker=None) -> np.ndarray:
    """d tip / d q (m per rad or m per m), shape (N, 3, 2n), columns in the order of Eq. 7.

    Forward differences of Eq. 11 in float64 (one batched kinematics call of N * 2n samples). With
    ``cosserat_tracker`` (:class:`ctr_sim.core.cosserat.CosseratTracker`) the model is the Cosserat one:
    the base solve is warm-started from the tracker's last solution and every shifted solve from the
    base's, so all 2n + 1 tips lie on one branch.
    """
    alpha = np.asarray(alpha_rad, dtype=float)
    beta = np.asarray(beta_m, dtype=float)
    count, n = alpha.shape
    a, b, steps = _shifted_joints(alpha, beta, rotation_step_m, extension_step_m)
    if cosserat_tracker is not None:
        solution = cosserat_tracker.solve(alpha, beta)
        base = solution.tips_m
        guess = np.broadcast_to(solution.base_torsion_per_m, (2 * n, count, n)).reshape(-1, n)
        shifted = cosserat_tracker.model.solve(a, b, guess).tips_m
    else:
        base = tip_positions(tubes, alpha, beta)
        shifted = tip_positions(tubes, a, b)
    return np.transpose((shifted.reshape(2 * n, count, 3) - base[None]) / steps[:, None, None], (1, 2, 0))


def _shifted_joints(alpha, beta, rotation_step_m, extension_step_m):
    """The 2n forward-difference copies of a batch of joints, flattened to (2n * N, n) each, in the order
    of Eq. 7 (rotation j, extension j), and the step of each column."""
    count, n = alpha.shape
    steps = np.tile([rotation_step_m, extension_step_m], n)
    a = np.broadcast_to(alpha, (2 * n, count, n)).copy()
    b = np.broadcast_to(beta, (2 * n, count, n)).copy()
    for j in range(n):
        a[2 * j, :, j] += rotation_step_m
        b[2 * j + 1, :, j] += extension_step_m
    return a.reshape(-1, n), b.reshape(-1, n), steps


def damped_least_squares(jacobian: np.ndarray, error: np.ndarray, damping: float) -> tuple[np.ndarray, np.ndarray]:
    """``x = J^T (J J^T + damping^2 I)^-1 error`` for a batch, and the damped pseudo-inverse J^#.

    ``jacobian`` (N, 3, m), ``error`` (N, 3); returns ``x`` (N, m) and ``J^#`` (N, m, 3).
    """
    jjt = jacobian @ np.swapaxes(jacobian, 1, 2)
    jjt = jjt + (damping**2) * np.eye(3)[None]
    pinv = np.swapaxes(np.linalg.solve(jjt, jacobian), 1, 2)  # J^T (J J^T + l^2 I)^-1, (N, m, 3)
    return np.einsum("nmk,nk->nm", pinv, error), pinv


@dataclass
class JacobianSettings:
    """Gains of :class:`JacobianController` (tuned on seeds 101 and 102, see docs/precision.md)."""

    gain: float = 1.0
    """Fraction of the (shortened) error to remove per step."""
    damping_m: float = 2.0e-4
    """lambda of the damped least squares, in metres of tip motion per unit action."""
    max_error_step_m: float = 0.004
    """Longest error vector (m) one step aims to remove."""
    limit_margin_m: float = 0.01
    """Extension constraints closer than this (m) are pushed away from in the null space."""
    limit_gain: float = 2.0
    """Null-space step per metre of margin violation, in units of the extension step limit."""
    projection_passes: int = 3
    """Re-solves with blocked extensions removed (step 4 of the module docstring)."""

    def __post_init__(self) -> None:
        for name in ("gain", "damping_m", "max_error_step_m", "limit_margin_m"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value > 0.0):
                raise ValueError(f"{name}: must be a finite number > 0, got {value!r}")
        if not (np.isfinite(self.limit_gain) and self.limit_gain >= 0.0):
            raise ValueError(f"limit_gain: must be a finite number >= 0, got {self.limit_gain!r}")
        if self.projection_passes < 1:
            raise ValueError(f"projection_passes: must be >= 1, got {self.projection_passes!r}")


class JacobianController:
    """Damped-least-squares tip control on a (nominal) tube set; ``act(obs, goal)`` like a policy.

    Args:
        tubes: the tube set of the controller's model (a plant may differ: model mismatch).
        limits: the per-step limits an action of magnitude 1 means (as the environment's).
        settings: gains, see :class:`JacobianSettings`.
    """

    def __init__(self, tubes, limits: StepLimits | None = None, settings: JacobianSettings | None = None,
                 model: str = "dominant_stiffness"):
        self.tubes = resolve_tubes(tubes)
        self.n_tubes = self.tubes.n_tubes
        self.limits = limits or StepLimits()
        self.settings = settings or JacobianSettings()
        self._scale = self.limits.scale(self.n_tubes)
        self._g, self._h = extension_constraints(self.tubes)
        self.model = model
        self._tracker = None
        if model == "cosserat":  # the strongest model-based baseline: the Cosserat model, nominal parameters
            from ctr_sim.core.plants import make_plant

            self._tracker = make_plant(self.tubes, "cosserat").tracker()
        elif model != "dominant_stiffness":
            raise ValueError(f"model: must be 'dominant_stiffness' or 'cosserat', got {model!r}")

    def reset(self, num_envs: int) -> None:
        """Forget the Cosserat model's warm start (no other state between steps)."""
        if self._tracker is not None:
            self._tracker.forget()

    def act(self, obs: np.ndarray, goal_m: np.ndarray) -> np.ndarray:
        """Actions (N, 2n) in [-1, 1] for observations (N, 3n + 3) and goals (N, 3), in metres."""
        s = self.settings
        alpha, beta, tip = joints_from_observation(obs, self.n_tubes)
        error = np.asarray(goal_m, dtype=float) - tip
        norm = np.linalg.norm(error, axis=1, keepdims=True)
        error = error * np.minimum(1.0, s.max_error_step_m / np.maximum(norm, 1e-300))
        jac = tip_jacobian(self.tubes, alpha, beta, cosserat_tracker=self._tracker) * self._scale[None, None, :]
        # null-space direction z: away from extension constraints closer than the margin
        slack = self._h[None] - beta @ self._g.T  # (N, rows), m
        push = np.maximum(0.0, s.limit_margin_m - slack)  # m of violation of the margin
        z = np.zeros((len(beta), action_size(self.n_tubes)))
        z[:, 1::2] = -s.limit_gain * (push @ self._g) / s.limit_margin_m
        m = action_size(self.n_tubes)
        active = np.zeros((len(beta), len(self._h)), dtype=bool)  # constraint rows held as equalities
        allowed = np.broadcast_to(np.eye(m), (len(beta), m, m))
        for _ in range(s.projection_passes):
            jac_free = jac @ allowed
            z_free = np.einsum("nij,nj->ni", allowed, z)
            primary, pinv = damped_least_squares(jac_free, s.gain * error, s.damping_m)
            null = z_free - np.einsum("nmk,nkj,nj->nm", pinv, jac_free, z_free)
            action = np.einsum("nij,nj->ni", allowed, primary + null)
            peak = np.max(np.abs(action), axis=1, keepdims=True)
            action = action / np.maximum(peak, 1.0)
            newly = self._violated(beta, action) & ~active
            if not newly.any():
                break
            active |= newly
            allowed = self._allowed_directions(active)
        return action.astype(np.float32)

    def _violated(self, beta: np.ndarray, action: np.ndarray) -> np.ndarray:
        """Constraint rows (N, rows) of Eqs. 4-5 that the commanded extensions would cross."""
        delta = action[:, 1::2] * self.limits.extension_m
        new_slack = self._h[None] - (beta + delta) @ self._g.T
        return (new_slack < -1e-12) & ((delta @ self._g.T) > 0.0)

    def _allowed_directions(self, active: np.ndarray) -> np.ndarray:
        """Projector (N, 2n, 2n) onto joint motions that keep every active row's slack constant.

        Rotations are free; for the extensions it is I - G_a^+ G_a with G_a the active rows (a
        single bound removes one extension; an ordering row keeps the two tubes moving together,
        which is how the carriages push each other in the projection of Eqs. 4-5).
        """
        g_active = np.where(active[:, :, None], self._g[None], 0.0)  # (N, rows, n)
        n = self.n_tubes
        ext = np.eye(n)[None] - np.linalg.pinv(g_active) @ g_active
        out = np.zeros((len(active), 2 * n, 2 * n))
        out[:, 0::2, 0::2] = np.eye(n)[None]
        out[:, 1::2, 1::2] = ext
        return out
