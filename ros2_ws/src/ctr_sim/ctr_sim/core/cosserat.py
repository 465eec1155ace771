"""Torsionally compliant (Cosserat) kinematics of an unloaded concentric tube robot.

The second plant beside dominant stiffness (:mod:`ctr_sim.core.kinematics`): the same joints, tube
ordering and base frame, but each tube bends and twists. The model is the torsionally compliant,
externally unloaded model of Dupont et al. (2010, IEEE T-RO, "Design and control of concentric-tube
robots") and Rucker et al. (2010, IEEE T-RO, "A geometrically exact model for externally loaded
concentric-tube continuum robots", the unloaded case), with piecewise-constant in-plane
pre-curvature as in Table 1 of Iyengar et al. (2020).

Conventions (as :mod:`ctr_sim.core.kinematics`): tube 1 innermost; tube i occupies arc length
``s in [beta_i, beta_i + L_i]``; the part ``s < 0`` lies behind the base plate, held straight;
``alpha_i`` is the rotation applied at the tube's base (at ``s = beta_i``).

Equations. Let ``psi_i(s)`` be the angle of tube i's curvature plane about the backbone, measured in
the backbone's parallel-transport (Bishop) frame, which starts as ``ctr_base`` at ``s = 0``. At each
``s`` the tubes present (``s < L_i + beta_i``) share one backbone whose bending curvature balances
their bending moments,

    u_xy(s) = sum_j K_j kappa_j(s) d(psi_j) / sum_j K_j,   d(psi) = (-sin psi, cos psi),

(``K_j = E_j I_j``, ``kappa_j(s)`` the pre-curvature of tube j at s: 0 on its straight part), so a
tube of angle ``alpha`` bends towards ``(cos alpha, sin alpha)`` as in Eq. 10. The torsion of each
tube follows from the balance of torsional moments (the Euler-Lagrange equation of the elastic
energy; Dupont 2010, Eq. 13),

    G_i J_i psi_i'' = (K_i kappa_i / sum_j K_j) sum_j K_j kappa_j sin(psi_i - psi_j),

with the boundary conditions

    psi_i'(L_i + beta_i) = 0                       (no torsional moment at the free tip),
    psi_i(0) = alpha_i - beta_i psi_i'(0)          (the straight transmission length -beta_i
                                                    behind the plate twists uniformly).

The backbone follows ``R' = R [u_x, u_y, 0]^, p' = R e_3`` from ``R(0) = I, p(0) = 0``; the tip is
``p(L_1 + beta_1)``. Between the breakpoints (tube tips, starts of curved parts) the coefficients
are constant; each piece is integrated with classic RK4 at a step of at most ``step_m``.

Solution. Shooting on the unknown base torsions ``v_i = psi_i'(0)``: Newton's method on the tip
residuals ``psi_i'(L_i + beta_i)``, with the exact Jacobian from the variational equations
integrated alongside, and a backtracking line search. A solve starts from a guess (the previous
solution when the robot has moved by a step: :class:`CosseratTracker`), or cold from ``v = 0``;
when the cold Newton fails, a homotopy in the coupling (0 -> 1, the untwisted robot at 0) follows
the branch that grows from the untwisted state, and a multi-start from fixed base torsions is the
last resort. A solve that does not converge raises
:class:`CosseratConvergenceError` naming the joints; it never returns NaN or an unconverged tip.

Multiple solutions and snapping. Beyond a critical overlap length (for two fully curved tubes
``L sqrt((1 + nu) kappa_1 kappa_2) > pi / 2`` without transmission length, less with it) the
boundary value problem has several solutions at the same joints, and a robot moving along one
branch can reach a fold and snap to another. :class:`CosseratTracker` follows the branch it is on
(warm start); when the warm Newton fails it re-solves cold and reports the step as a snap
(``tracker.snaps``). :func:`solution_branches` finds the distinct solutions from several starts.
docs/cosserat.md documents where the Table 1 sets are multi-stable.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from ctr_sim.core.tubes import TubeSet, TubeSetError

__all__ = [
    "CosseratConvergenceError",
    "CosseratModel",
    "CosseratTracker",
    "CosseratSolution",
    "solution_branches",
    "DEFAULT_STEP_M",
]

DEFAULT_STEP_M = 5.0e-3  # RK4 step (m); tips agree with a 0.1 mm step within 1e-4 mm (test_cosserat)
DEFAULT_TOLERANCE_PER_M = 1e-8  # Newton stops when every tip torsion |psi_i'(tip)| is below this (rad/m)
MAX_NEWTON_ITERATIONS = 40
HOMOTOPY_STEPS = 8
# base torsions (rad/m) of the last-resort starts; the Table 1 sets' solutions lie within +-40 rad/m
MULTI_START_MAGNITUDES = np.array([5.0, -5.0, 10.0, -10.0, 20.0, -20.0, 40.0, -40.0])


class CosseratConvergenceError(ValueError):
    """The boundary value problem did not converge at these joints (the message names them)."""


# --------------------------------------------------------------------------- compiled core
@numba.njit(cache=True, nogil=True)
def _breakpoints(beta, lengths, straights):
    """Sorted unique arc lengths (m) where the coefficients change: 0, tube tips, curve starts."""
    n = beta.shape[0]
    tip1 = lengths[0] + beta[0]
    pts = np.empty(2 * n + 1)
    count = 0
    pts[count] = 0.0
    count += 1
    for i in range(n):
        tip = lengths[i] + beta[i]
        if tip > 0.0:
            pts[count] = tip
            count += 1
        c = beta[i] + straights[i]
        if 0.0 < c < tip and c < tip1:
            pts[count] = c
            count += 1
    pts = np.sort(pts[:count])
    out = np.empty(count)
    m = 0
    for k in range(count):
        if m == 0 or pts[k] > out[m - 1] + 1e-15:
            out[m] = pts[k]
            m += 1
    return out[:m]


@numba.njit(cache=True, nogil=True)
def _coefficients(a_lo, beta, lengths, straights, kappa, k_bend, gj, coupling, a_out, b_out, present):
    """Coefficients of the interval starting at ``a_lo``: a_i = K_i kappa_i / (G_i J_i sum K),
    b_j = K_j kappa_j (0 where tube j is straight there or absent); ``present`` marks the tubes there."""
    n = beta.shape[0]
    total = 0.0
    for i in range(n):
        present[i] = lengths[i] + beta[i] > a_lo + 1e-15
        if present[i]:
            total += k_bend[i]
    for i in range(n):
        curved = present[i] and (beta[i] + straights[i] <= a_lo + 1e-15)
        b_out[i] = k_bend[i] * kappa[i] if curved else 0.0
        a_out[i] = coupling * b_out[i] / (gj[i] * total) if (curved and total > 0.0) else 0.0
    return total


@numba.njit(cache=True, nogil=True)
def _rhs(y, a, b, present, n, with_jac, dy):
    """d/ds of [psi (n), psi' (n), dpsi/dv (n x n), dpsi'/dv (n x n)] (the last two when with_jac)."""
    for i in range(n):
        if not present[i]:
            dy[i] = 0.0
            dy[n + i] = 0.0
            continue
        acc = 0.0
        for j in range(n):
            if b[j] != 0.0:
                acc += b[j] * math.sin(y[i] - y[j])
        dy[i] = y[n + i]
        dy[n + i] = a[i] * acc
    if with_jac:
        base_p = 2 * n
        base_d = 2 * n + n * n
        for i in range(n):
            for k in range(n):
                if not present[i]:
                    dy[base_p + i * n + k] = 0.0
                    dy[base_d + i * n + k] = 0.0
                    continue
                dy[base_p + i * n + k] = y[base_d + i * n + k]
                acc = 0.0
                if a[i] != 0.0:
                    diag = 0.0
                    for j in range(n):
                        if j != i and b[j] != 0.0:
                            c = b[j] * math.cos(y[i] - y[j])
                            diag += c
                            acc -= c * y[base_p + j * n + k]
                    acc += diag * y[base_p + i * n + k]
                    acc *= a[i]
                dy[base_d + i * n + k] = acc


@numba.njit(cache=True, nogil=True)
def _shoot(v, alpha, beta, lengths, straights, kappa, k_bend, gj, coupling, step_m, with_jac, residual, jac):
    """Integrate the torsion equations from s = 0 with base torsions ``v``; fill the tip residuals
    psi_i'(tip_i) and (with_jac) their Jacobian d residual / d v."""
    n = alpha.shape[0]
    size = 2 * n + (2 * n * n if with_jac else 0)
    y = np.zeros(size)
    for i in range(n):
        y[i] = alpha[i] - beta[i] * v[i]
        y[n + i] = v[i]
        if with_jac:
            y[2 * n + i * n + i] = -beta[i]
            y[2 * n + n * n + i * n + i] = 1.0
    done = np.zeros(n, dtype=np.bool_)
    for i in range(n):  # tubes whose tip is at (or behind) the plate: free end at s = 0
        if lengths[i] + beta[i] <= 1e-15:
            done[i] = True
            residual[i] = y[n + i]
            if with_jac:
                for k in range(n):
                    jac[i, k] = y[2 * n + n * n + i * n + k]
    pts = _breakpoints(beta, lengths, straights)
    a = np.empty(n)
    b = np.empty(n)
    present = np.empty(n, dtype=np.bool_)
    k1 = np.empty(size)
    k2 = np.empty(size)
    k3 = np.empty(size)
    k4 = np.empty(size)
    tmp = np.empty(size)
    for p in range(pts.shape[0] - 1):
        lo, hi = pts[p], pts[p + 1]
        _coefficients(lo, beta, lengths, straights, kappa, k_bend, gj, coupling, a, b, present)
        steps = max(1, int(math.ceil((hi - lo) / step_m - 1e-9)))
        h = (hi - lo) / steps
        for _ in range(steps):
            _rhs(y, a, b, present, n, with_jac, k1)
            for q in range(size):
                tmp[q] = y[q] + 0.5 * h * k1[q]
            _rhs(tmp, a, b, present, n, with_jac, k2)
            for q in range(size):
                tmp[q] = y[q] + 0.5 * h * k2[q]
            _rhs(tmp, a, b, present, n, with_jac, k3)
            for q in range(size):
                tmp[q] = y[q] + h * k3[q]
            _rhs(tmp, a, b, present, n, with_jac, k4)
            for q in range(size):
                y[q] += h / 6.0 * (k1[q] + 2.0 * k2[q] + 2.0 * k3[q] + k4[q])
        for i in range(n):
            if not done[i] and lengths[i] + beta[i] <= hi + 1e-15:
                done[i] = True
                residual[i] = y[n + i]
                if with_jac:
                    for k in range(n):
                        jac[i, k] = y[2 * n + n * n + i * n + k]


@numba.njit(cache=True, nogil=True)
def _solve_linear(matrix, rhs):
    """x with matrix x = rhs: Gaussian elimination with partial pivoting for the n <= 10 unknowns
    (numba's np.linalg.solve needs SciPy's LAPACK, which is not a dependency). A zero pivot gets a
    tiny ridge so that a fold of the branch (singular Jacobian) still gives a finite step."""
    n = rhs.shape[0]
    m = matrix.copy()
    x = rhs.copy()
    for col in range(n):
        pivot = col
        for row in range(col + 1, n):
            if abs(m[row, col]) > abs(m[pivot, col]):
                pivot = row
        if pivot != col:
            for k in range(n):
                m[col, k], m[pivot, k] = m[pivot, k], m[col, k]
            x[col], x[pivot] = x[pivot], x[col]
        if abs(m[col, col]) < 1e-300:
            m[col, col] = 1e-12
        for row in range(col + 1, n):
            f = m[row, col] / m[col, col]
            if f != 0.0:
                for k in range(col, n):
                    m[row, k] -= f * m[col, k]
                x[row] -= f * x[col]
    for col in range(n - 1, -1, -1):
        acc = x[col]
        for k in range(col + 1, n):
            acc -= m[col, k] * x[k]
        x[col] = acc / m[col, col]
    return x


@numba.njit(cache=True, nogil=True)
def _newton(v, alpha, beta, lengths, straights, kappa, k_bend, gj, coupling, step_m, tol, max_iter):
    """Newton's method with backtracking on the tip residuals; returns (converged, iterations, |r|_inf).
    ``v`` (the guess) is updated in place."""
    n = alpha.shape[0]
    r = np.empty(n)
    jac = np.empty((n, n))
    r_try = np.empty(n)
    jac_try = np.empty((n, n))
    _shoot(v, alpha, beta, lengths, straights, kappa, k_bend, gj, coupling, step_m, True, r, jac)
    norm = np.max(np.abs(r))
    it = 0
    while norm > tol and it < max_iter:
        it += 1
        if not np.all(np.isfinite(jac)):
            return False, it, norm
        delta = _solve_linear(jac, -r)
        step = 1.0
        accepted = False
        merit = np.sum(r * r)
        for _ in range(20):  # backtracking on the squared 2-norm (Newton's step descends it)
            v_try = v + step * delta
            # the trial carries its Jacobian: the full step is almost always taken, so this saves a shot
            _shoot(v_try, alpha, beta, lengths, straights, kappa, k_bend, gj, coupling, step_m, True, r_try, jac_try)
            merit_try = np.sum(r_try * r_try)
            if np.isfinite(merit_try) and merit_try < merit:
                v[:] = v_try
                r[:] = r_try
                jac[:, :] = jac_try
                accepted = True
                break
            step *= 0.5
        if not accepted:
            return False, it, norm
        norm = np.max(np.abs(r))
    return norm <= tol, it, norm


@numba.njit(cache=True, nogil=True)
def _shape(v, alpha, beta, lengths, straights, kappa, k_bend, gj, step_m, n_points, s_points, frame_out, points_out):
    """Integrate psi with the backbone frame R and position p for a converged ``v``; fill the 4x4 tip
    frame and the backbone points at the arc lengths ``s_points`` (sorted, within [0, tip])."""
    n = alpha.shape[0]
    size = 2 * n + 12  # psi, psi', R (row-major 3x3), p
    y = np.zeros(size)
    for i in range(n):
        y[i] = alpha[i] - beta[i] * v[i]
        y[n + i] = v[i]
    y[2 * n + 0] = 1.0
    y[2 * n + 4] = 1.0
    y[2 * n + 8] = 1.0
    pts = _breakpoints(beta, lengths, straights)
    a = np.empty(n)
    b = np.empty(n)
    present = np.empty(n, dtype=np.bool_)
    ks = np.empty((4, size))
    tmp = np.empty(size)
    prev = np.empty(size)
    next_point = 0
    while next_point < n_points and s_points[next_point] <= 0.0:
        points_out[next_point, :] = 0.0
        next_point += 1
    for p in range(pts.shape[0] - 1):
        lo, hi = pts[p], pts[p + 1]
        total = _coefficients(lo, beta, lengths, straights, kappa, k_bend, gj, 1.0, a, b, present)
        steps = max(1, int(math.ceil((hi - lo) / step_m - 1e-9)))
        h = (hi - lo) / steps
        s = lo
        for _ in range(steps):
            prev[:] = y
            for stage in range(4):
                if stage == 0:
                    tmp[:] = y
                elif stage < 3:
                    for q in range(size):
                        tmp[q] = y[q] + 0.5 * h * ks[stage - 1, q]
                else:
                    for q in range(size):
                        tmp[q] = y[q] + h * ks[2, q]
                dy = ks[stage]
                _rhs(tmp, a, b, present, n, False, dy)  # the torsion part: dy[:2n]
                ux = 0.0
                uy = 0.0
                for j in range(n):
                    if b[j] != 0.0:
                        ux -= b[j] * math.sin(tmp[j])
                        uy += b[j] * math.cos(tmp[j])
                if total > 0.0:
                    ux /= total
                    uy /= total
                # R' = R [u]^ with u = (ux, uy, 0): column 0 <- -uy * col2, column 1 <- ux * col2,
                # column 2 <- uy * col0 - ux * col1; p' = R e3 = column 2
                r = 2 * n
                for row in range(3):
                    c0 = tmp[r + 3 * row + 0]
                    c1 = tmp[r + 3 * row + 1]
                    c2 = tmp[r + 3 * row + 2]
                    dy[r + 3 * row + 0] = -uy * c2
                    dy[r + 3 * row + 1] = ux * c2
                    dy[r + 3 * row + 2] = uy * c0 - ux * c1
                    dy[r + 9 + row] = c2
            for q in range(size):
                y[q] += h / 6.0 * (ks[0, q] + 2.0 * ks[1, q] + 2.0 * ks[2, q] + ks[3, q])
            s_new = s + h
            while next_point < n_points and s_points[next_point] <= s_new + 1e-12:
                # linear interpolation inside the step (display points; the tip itself is exact)
                w = (s_points[next_point] - s) / h
                if w > 1.0:
                    w = 1.0
                for c in range(3):
                    points_out[next_point, c] = (1.0 - w) * prev[2 * n + 9 + c] + w * y[2 * n + 9 + c]
                next_point += 1
            s = s_new
    r = 2 * n
    # RK4 keeps R orthonormal only to its truncation error: re-orthonormalise (Gram-Schmidt from the
    # tangent z, which the tip position's integration used)
    zx, zy, zz = y[r + 2], y[r + 5], y[r + 8]
    norm = math.sqrt(zx * zx + zy * zy + zz * zz)
    zx, zy, zz = zx / norm, zy / norm, zz / norm
    xx, xy, xz = y[r + 0], y[r + 3], y[r + 6]
    dot = xx * zx + xy * zy + xz * zz
    xx, xy, xz = xx - dot * zx, xy - dot * zy, xz - dot * zz
    norm = math.sqrt(xx * xx + xy * xy + xz * xz)
    xx, xy, xz = xx / norm, xy / norm, xz / norm
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    frame_out[0, 0], frame_out[1, 0], frame_out[2, 0] = xx, xy, xz
    frame_out[0, 1], frame_out[1, 1], frame_out[2, 1] = yx, yy, yz
    frame_out[0, 2], frame_out[1, 2], frame_out[2, 2] = zx, zy, zz
    for row in range(3):
        frame_out[row, 3] = y[r + 9 + row]
    frame_out[3, 0] = 0.0
    frame_out[3, 1] = 0.0
    frame_out[3, 2] = 0.0
    frame_out[3, 3] = 1.0
    while next_point < n_points:  # points at the tip (rounding)
        for c in range(3):
            points_out[next_point, c] = y[r + 9 + c]
        next_point += 1


@numba.njit(cache=True, nogil=True)
def _solve_batch(alpha, beta, guess, lengths, straights, kappa, k_bend, gj, step_m, tol, max_iter, homotopy_steps,
                 use_guess, v_out, frames_out, status_out, iterations_out):
    """Solve every row: warm Newton from ``guess`` (where ``use_guess``), then cold Newton from 0, then
    the coupling homotopy, then the multi-start. status: 0 warm converged, 1 cold converged (a snap
    where a guess was given), 2 homotopy converged, 3 multi-start converged, -1 failed."""
    count, n = alpha.shape
    no_points = np.empty(0)
    points = np.empty((0, 3))
    for row in range(count):
        a_row = alpha[row]
        b_row = beta[row]
        v = np.empty(n)
        status = -1
        total_it = 0
        if use_guess[row]:
            v[:] = guess[row]
            ok, it, _ = _newton(v, a_row, b_row, lengths, straights, kappa, k_bend, gj, 1.0, step_m, tol, max_iter)
            total_it += it
            if ok:
                status = 0
        if status < 0:
            v[:] = 0.0
            ok, it, _ = _newton(v, a_row, b_row, lengths, straights, kappa, k_bend, gj, 1.0, step_m, tol, max_iter)
            total_it += it
            if ok:
                status = 1
        if status < 0:
            v[:] = 0.0
            ok = True
            for h in range(1, homotopy_steps + 1):
                ok, it, _ = _newton(v, a_row, b_row, lengths, straights, kappa, k_bend, gj, h / homotopy_steps,
                                    step_m, tol, max_iter)
                total_it += it
                if not ok:
                    break
            if ok:
                status = 2
        if status < 0:  # multi-start: uniform and alternating base torsions of growing size
            for attempt in range(2 * MULTI_START_MAGNITUDES.shape[0]):
                g = MULTI_START_MAGNITUDES[attempt // 2]
                for i in range(n):
                    v[i] = g if (attempt % 2 == 0 or i % 2 == 0) else -g
                ok, it, _ = _newton(v, a_row, b_row, lengths, straights, kappa, k_bend, gj, 1.0, step_m, tol, max_iter)
                total_it += it
                if ok:
                    status = 3
                    break
        status_out[row] = status
        iterations_out[row] = total_it
        v_out[row] = v
        if status >= 0:
            _shape(v, a_row, b_row, lengths, straights, kappa, k_bend, gj, step_m, 0, no_points, frames_out[row], points)


@numba.njit(cache=True, nogil=True)
def _backbone_batch(v, alpha, beta, lengths, straights, kappa, k_bend, gj, step_m, s_points, frames_out, points_out):
    for row in range(alpha.shape[0]):
        _shape(v[row], alpha[row], beta[row], lengths, straights, kappa, k_bend, gj, step_m, s_points.shape[1],
               s_points[row], frames_out[row], points_out[row])


# --------------------------------------------------------------------------- Python interface
@dataclass(frozen=True)
class CosseratSolution:
    """Solutions of a batch: tips (..., 3) in m, tip frames (..., 4, 4), base torsions v = psi'(0)
    (..., n) in rad/m, status (...,: 0 warm, 1 cold, 2 homotopy, 3 multi-start) and Newton
    iterations (...)."""

    tips_m: np.ndarray
    frames: np.ndarray
    base_torsion_per_m: np.ndarray
    status: np.ndarray
    iterations: np.ndarray


class CosseratModel:
    """The Cosserat plant of a tube set (every tube needs mechanics: :attr:`Tube.has_mechanics`).

    The same interface as the dominant-stiffness model (:mod:`ctr_sim.core.plants`): batched
    :meth:`tip_positions`, one :meth:`tip_frame`, batched :meth:`backbone_points`; joints as there
    (alpha in rad, beta in m, shape (..., n)), extensions expected feasible (Eqs. 4 and 5).
    ``step_m`` is the RK4 step; ``tolerance_per_m`` the Newton tolerance on the tip torsions.
    """

    name = "cosserat"

    def __init__(self, tubes: TubeSet, step_m: float = DEFAULT_STEP_M, tolerance_per_m: float = DEFAULT_TOLERANCE_PER_M) -> None:
        missing = [i for i, t in enumerate(tubes.tubes) if not t.has_mechanics]
        if missing:
            raise TubeSetError(
                f"tubes[{missing[0]}]: the cosserat model needs outer_diameter_m, inner_diameter_m, youngs_modulus_pa and "
                "shear_modulus_pa or poisson_ratio for every tube (docs/cosserat.md); "
                f"tube(s) {[i + 1 for i in missing]} lack them")
        if not (math.isfinite(step_m) and 1e-6 <= step_m <= 0.05):
            raise ValueError(f"step_m: must lie in [1e-6, 0.05] m, got {step_m!r}")
        if not (math.isfinite(tolerance_per_m) and tolerance_per_m > 0.0):
            raise ValueError(f"tolerance_per_m: must be > 0, got {tolerance_per_m!r}")
        self.tubes = tubes
        self.step_m = float(step_m)
        self.tolerance_per_m = float(tolerance_per_m)
        self._lengths = np.asarray(tubes.lengths_m, dtype=float)
        self._straights = np.asarray(tubes.straight_lengths_m, dtype=float)
        self._kappa = np.asarray(tubes.curvatures_per_m, dtype=float)
        self._k_bend = np.asarray([t.bending_stiffness_nm2 for t in tubes.tubes], dtype=float)
        self._gj = np.asarray([t.torsional_stiffness_nm2 for t in tubes.tubes], dtype=float)

    def _flat(self, alpha, beta):
        alpha = np.asarray(alpha, dtype=float)
        beta = np.asarray(beta, dtype=float)
        n = self.tubes.n_tubes
        if alpha.shape[-1:] != (n,):
            raise ValueError(f"alpha: expected last dimension {n} (one rotation per tube), got shape {alpha.shape}")
        if beta.shape[-1:] != (n,):
            raise ValueError(f"beta: expected last dimension {n} (one extension per tube), got shape {beta.shape}")
        alpha, beta = np.broadcast_arrays(alpha, beta)
        if not (np.all(np.isfinite(alpha)) and np.all(np.isfinite(beta))):
            raise ValueError("alpha, beta: must be finite (no NaN or inf)")
        shape = alpha.shape[:-1]
        return np.ascontiguousarray(alpha.reshape(-1, n)), np.ascontiguousarray(beta.reshape(-1, n)), shape

    def solve(self, alpha, beta, guess=None) -> CosseratSolution:
        """Solve every robot of the batch; ``guess`` (..., n) base torsions (rad/m) to warm-start from,
        rows of NaN meaning "no guess". Raises :class:`CosseratConvergenceError` naming the joints of
        the first robot that did not converge."""
        a, b, shape = self._flat(alpha, beta)
        count, n = a.shape
        if guess is None:
            g = np.zeros((count, n))
            use = np.zeros(count, dtype=np.bool_)
        else:
            g = np.array(np.broadcast_to(np.asarray(guess, dtype=float), shape + (n,))).reshape(count, n)
            use = np.all(np.isfinite(g), axis=1)
            g = np.where(use[:, None], g, 0.0)
        v = np.empty((count, n))
        frames = np.zeros((count, 4, 4))
        status = np.empty(count, dtype=np.int64)
        iterations = np.empty(count, dtype=np.int64)
        _solve_batch(a, b, g, self._lengths, self._straights, self._kappa, self._k_bend, self._gj, self.step_m,
                     self.tolerance_per_m, MAX_NEWTON_ITERATIONS, HOMOTOPY_STEPS, use, v, frames, status, iterations)
        failed = np.flatnonzero(status < 0)
        if failed.size:
            row = failed[0]
            raise CosseratConvergenceError(
                f"cosserat: the torsion boundary value problem did not converge at alpha_rad={a[row].tolist()}, "
                f"beta_m={b[row].tolist()} ({failed.size} of {count} robots failed)")
        return CosseratSolution(frames[:, :3, 3].reshape(shape + (3,)), frames.reshape(shape + (4, 4)),
                                v.reshape(shape + (n,)), status.reshape(shape), iterations.reshape(shape))

    def tip_positions(self, alpha, beta) -> np.ndarray:
        """Tips (m), shape (..., 3), each solved cold (no warm start: the same joints give the same tip)."""
        return self.solve(alpha, beta).tips_m

    def tip_frame(self, alpha, beta) -> np.ndarray:
        """4x4 pose of the tip of ONE configuration (z along the backbone tangent; parallel-transport
        frame from ``ctr_base``, as the dominant-stiffness tip frame)."""
        n = self.tubes.n_tubes
        alpha, beta = np.asarray(alpha, dtype=float), np.asarray(beta, dtype=float)
        if alpha.shape != (n,) or beta.shape != (n,):
            raise ValueError(f"alpha, beta: expected shape ({n},) each (one value per tube), got {alpha.shape} and {beta.shape}")
        return self.solve(alpha, beta).frames.copy()

    def backbone_points(self, alpha, beta, points_per_section: int = 10, base_torsion_per_m=None) -> np.ndarray:
        """Backbone points (m), shape (..., 1 + n * points_per_section, 3), at the arc lengths the
        dominant-stiffness :func:`ctr_sim.core.kinematics.backbone_points` uses (each section, tip_{k+1} to
        tip_k, split evenly); the last point is the tip. ``base_torsion_per_m`` skips the solve."""
        if points_per_section < 1:
            raise ValueError(f"points_per_section: must be >= 1, got {points_per_section}")
        a, b, shape = self._flat(alpha, beta)
        n = self.tubes.n_tubes
        v = (self.solve(a, b).base_torsion_per_m if base_torsion_per_m is None
             else np.ascontiguousarray(np.asarray(base_torsion_per_m, dtype=float).reshape(-1, n)))
        tips = np.maximum(b + self._lengths, 0.0)
        starts = np.concatenate([tips[:, 1:], np.zeros((len(a), 1))], axis=1)
        fractions = np.arange(1, points_per_section + 1) / points_per_section
        s = [np.zeros((len(a), 1))]
        for k in range(n - 1, -1, -1):
            lo, hi = starts[:, k], np.maximum(tips[:, k], starts[:, k])
            s.append(lo[:, None] + fractions[None, :] * (hi - lo)[:, None])
        s_points = np.ascontiguousarray(np.concatenate(s, axis=1))
        frames = np.zeros((len(a), 4, 4))
        points = np.zeros((len(a), s_points.shape[1], 3))
        _backbone_batch(v, a, b, self._lengths, self._straights, self._kappa, self._k_bend, self._gj, self.step_m,
                        s_points, frames, points)
        return points.reshape(shape + (s_points.shape[1], 3))


class CosseratTracker:
    """Warm-started solves for robots that move by steps (the env's and sim_node's plant state).

    Holds the base torsions of the last solution per robot; :meth:`tips` solves the new joints from
    them, so a robot stays on its branch of a multi-stable configuration. A row whose warm Newton
    fails is solved cold and counted in :attr:`snaps` (the robot snapped to another branch, or the
    step was too large to follow); :meth:`forget` drops the warm start (after a teleport, e.g. a
    reset to random joints)."""

    def __init__(self, model: CosseratModel) -> None:
        self.model = model
        self.guess: np.ndarray | None = None
        self.snaps = 0
        self.last: CosseratSolution | None = None

    def forget(self, rows=None) -> None:
        """Drop the warm start of every robot (``rows=None``) or of the given rows."""
        if rows is None or self.guess is None:
            self.guess = None
        else:
            self.guess[rows] = np.nan

    def solve(self, alpha, beta) -> CosseratSolution:
        n = self.model.tubes.n_tubes
        shape = np.broadcast_shapes(np.shape(alpha), np.shape(beta))[:-1]
        guess = self.guess if (self.guess is not None and self.guess.shape == shape + (n,)) else None
        solution = self.model.solve(alpha, beta, guess)
        if guess is not None:
            self.snaps += int(np.count_nonzero((solution.status >= 1) & np.all(np.isfinite(guess), axis=-1)))
        self.guess = np.array(solution.base_torsion_per_m, copy=True)
        self.last = solution
        return solution

    def tips(self, alpha, beta) -> np.ndarray:
        """Tips (m), shape (..., 3), warm-started from the last solution of the same batch shape."""
        return self.solve(alpha, beta).tips_m


def solution_branches(model: CosseratModel, alpha, beta, starts_per_m=(-40.0, -20.0, -10.0, 0.0, 10.0, 20.0, 40.0),
                      distinct_tip_m: float = 1e-6) -> list[CosseratSolution]:
    """The distinct solutions of ONE configuration found by Newton from several uniform base-torsion
    guesses (rad/m) and from the cold solve: more than one means the joints are multi-stable (a robot
    there can sit on either branch, and snap between them). Solutions whose tips lie within
    ``distinct_tip_m`` are the same. Not exhaustive: a branch no start reaches is missed."""
    alpha = np.asarray(alpha, dtype=float)
    beta = np.asarray(beta, dtype=float)
    n = model.tubes.n_tubes
    found: list[CosseratSolution] = []
    guesses = [np.full(n, np.nan)] + [np.full(n, g) for g in starts_per_m] + \
              [np.array([g if i % 2 == 0 else -g for i in range(n)]) for g in starts_per_m if g]
    for guess in guesses:
        solution = model.solve(alpha[None], beta[None], guess[None])
        if solution.status[0] != 0 and np.all(np.isfinite(guess)):
            continue  # the guess itself did not converge; the cold solution is already counted
        if all(np.linalg.norm(solution.tips_m[0] - f.tips_m) > distinct_tip_m for f in found):
            found.append(CosseratSolution(solution.tips_m[0], solution.frames[0], solution.base_torsion_per_m[0],
                                          solution.status[0], solution.iterations[0]))
    return found
