"""Dominant-stiffness forward kinematics of a concentric tube robot (Iyengar et al. 2020, Eqs. 4, 5, 10, 11).

Conventions (all SI):
    * Tube 1 is the innermost tube, tube n the outermost (paper Fig. 2).
    * ``alpha`` (rad) is the absolute rotation of each tube base about the insertion axis,
      wrapped to (-pi, pi]. ``beta`` (m) is the extension joint: tube i occupies arc length
      ``s`` in ``[beta_i, beta_i + L_i]``; only ``s >= 0`` is in front of the base plate, so the
      tip of tube i is at ``s = L_i + beta_i``.
    * The base frame ``ctr_base`` has z along the insertion axis; the tip position is in metres.

Dominant-stiffness model: section k runs from the tip of tube k+1 (the next-outer tube; s = 0
for k = n) to the tip of tube k, and follows the shape of tube k, the stiffest tube present
there. Inside the section tube k may first be straight (its straight part) and then curved
with curvature kappa_k in the plane set by alpha_k. Each curved part is a twist-free
constant-curvature arc, Eq. 10,

    T_curv(alpha, kappa, l) = Rz(alpha) . [[Ry(kappa l), p(kappa, l)], [0, 1]] . Rz(-alpha),
    p(kappa, l) = ((1 - cos(kappa l)) / kappa, 0, sin(kappa l) / kappa),

(the closed form in the paper, written out by Webster & Jones), and Eq. 11 chains the sections
from the base (section n) to the tip (section 1): T_ee = T_n . T_{n-1} ... T_1.

The batched :func:`tip_positions` evaluates Eq. 11 from the tip backwards, so that only the
3-vector of the tip is carried instead of a 4x4 matrix, in chunks that stay in cache.
:mod:`ctr_sim.core.kinematics_reference` is an independent per-sample 4x4 implementation used to
check it.
"""

from __future__ import annotations

import math

import numpy as np

from ctr_sim.core.tubes import Tube, TubeSet, TubeSetError, load_tubes_yaml, paper_tubes, resolve_tubes

__all__ = [
    "Tube",
    "TubeSet",
    "TubeSetError",
    "paper_tubes",
    "load_tubes_yaml",
    "resolve_tubes",
    "wrap_angle_rad",
    "project_extensions",
    "extensions_feasible",
    "sample_joints",
    "tip_distances_m",
    "section_lengths_m",
    "tip_positions",
    "tip_frame",
    "backbone_points",
]

_SCALAR_MAX = 8  # up to this many values, one robot's joints take the Python-float paths below
_TWO_PI = 2.0 * math.pi
_CHUNK = 4096  # samples per chunk: keeps ~20 temporaries of 32 KiB each in L2 cache

# Curvatures below this (1/m; a bend radius above 10^6 km) are computed as straight sections: the arc
# differs from a straight one by less than kappa L^2 / 2 < 1e-9 m per metre, and 1 / kappa (which the
# arc formulas of Eq. 10 divide by) would overflow for subnormal curvatures (found by test_fuzz_files).
STRAIGHT_BELOW_PER_M = 1e-9


def wrap_angle_rad(alpha: np.ndarray) -> np.ndarray:
    """Wrap angles (rad) to the half-open interval (-pi, pi]."""
    alpha = np.asarray(alpha)
    if alpha.ndim == 1 and alpha.size <= _SCALAR_MAX and alpha.dtype == np.float64:
        # One robot's joints (the nodes' per-command path): Python floats, the same IEEE operations
        # as np.mod (fmod with the sign of the divisor), so the same bits, at a third of the cost.
        out = [(a + math.pi) % _TWO_PI - math.pi for a in alpha.tolist()]
        return np.array([math.pi if w == -math.pi else w for w in out])
    wrapped = np.mod(alpha + np.pi, 2.0 * np.pi) - np.pi  # in [-pi, pi)
    return np.where(wrapped == -np.pi, np.pi, wrapped).astype(alpha.dtype if alpha.dtype.kind == "f" else float)


def _lengths(tubes: TubeSet, dtype=float) -> np.ndarray:
    return np.asarray(tubes.lengths_m, dtype=dtype)


def project_extensions(tubes: TubeSet, beta: np.ndarray) -> np.ndarray:
    """Project extension joints ``beta`` (m, shape (..., n)) onto the constraints of Eqs. 4 and 5.

    Constraints: -L_i <= beta_i <= 0, the bases ordered beta_1 <= beta_2 <= ... <= beta_n (Eq. 4)
    and the tips ordered 0 <= L_n + beta_n <= ... <= L_1 + beta_1 (Eq. 5). For consecutive tubes
    they say that beta_i lies in the window [beta_{i+1} - (L_i - L_{i+1}), beta_{i+1}].

    Projection (outer tube first): beta_n is clipped to [-L_n, 0]; then, for i = n-1 .. 1,
    beta_i is clipped to its window under the already projected beta_{i+1}. This is what a
    carriage-driven robot does when an outer tube pushes or pulls the tubes inside it. The
    result always satisfies both constraints, a feasible input is returned unchanged, and the
    projection is idempotent (all property-tested). It is not the Euclidean projection: the
    outer tube has priority.
    """
    n = tubes.n_tubes
    if isinstance(beta, np.ndarray) and beta.shape == (n,) and beta.dtype == np.float64 and n <= _SCALAR_MAX:
        values = beta.tolist()
        if all(b == b for b in values):  # no NaN (Python's min / max do not propagate it)
            return _project_extensions_one(tubes.lengths_m, values)
    beta = np.array(beta, dtype=np.result_type(beta, np.float32), copy=True)
    lengths = _lengths(tubes, beta.dtype)
    if beta.shape[-1:] != (n,):
        raise ValueError(f"beta: expected last dimension {n} (one extension per tube), got shape {beta.shape}")
    beta[..., n - 1] = np.clip(beta[..., n - 1], -lengths[n - 1], 0.0)
    for i in range(n - 2, -1, -1):
        upper = beta[..., i + 1]
        lower = upper - (lengths[i] - lengths[i + 1])
        beta[..., i] = np.minimum(np.maximum(beta[..., i], lower), upper)
    return beta


def _project_extensions_one(lengths_m: tuple[float, ...], beta: list[float]) -> np.ndarray:
    """:func:`project_extensions` of one robot's extensions (m, no NaN) in Python floats: the same
    clips in the same order, so the same bits at a fraction of the cost of NumPy on n values."""
    n = len(beta)
    out = beta[:]
    b, lower = out[n - 1], -lengths_m[n - 1]
    out[n - 1] = lower if b < lower else (0.0 if b > 0.0 else b)  # np.clip keeps x on a tie (-0.0 stays)
    for i in range(n - 2, -1, -1):
        upper = out[i + 1]
        lower = upper - (lengths_m[i] - lengths_m[i + 1])
        b = out[i]
        b = b if b > lower else lower  # np.maximum and np.minimum take the second operand on a tie
        out[i] = b if b < upper else upper
    return np.array(out)


def extensions_feasible(tubes: TubeSet, beta: np.ndarray, atol_m: float = 1e-12) -> np.ndarray:
    """Boolean array (...,): whether each extension vector satisfies Eqs. 4 and 5 within ``atol_m``."""
    beta = np.asarray(beta, dtype=float)
    lengths = _lengths(tubes)
    ok = np.all((beta <= atol_m) & (beta >= -lengths - atol_m), axis=-1)
    if tubes.n_tubes > 1:
        bases_ordered = np.all(beta[..., :-1] <= beta[..., 1:] + atol_m, axis=-1)
        tips = beta + lengths
        tips_ordered = np.all(tips[..., 1:] <= tips[..., :-1] + atol_m, axis=-1)
        ok = ok & bases_ordered & tips_ordered
    return ok


def sample_joints(tubes: TubeSet, rng: np.random.Generator, size: int | tuple = ()) -> tuple[np.ndarray, np.ndarray]:
    """Joints drawn uniformly from the valid joint space: alpha ~ U(-pi, pi], beta ~ U(feasible polytope).

    beta is drawn by rejection from the box prod_i [-L_i, 0], which is exactly uniform on the
    polytope of Eqs. 4 and 5. Returns ``(alpha_rad, beta_m)`` of shape ``size + (n,)``.

    The rejection's acceptance rate is the polytope's share of the box,
    L_n * prod_i (L_i - L_{i+1}) / prod_i L_i (7 % for the 4 Table 1 tubes, 0 for two tubes of
    equal length, about 1e-5 for 8 tubes); below :data:`MIN_REJECTION_ACCEPTANCE` the sampler
    draws directly in the polytope's own coordinates instead, which is bounded and also exactly
    uniform: beta_n ~ U[-L_n, 0] and each gap beta_{i+1} - beta_i ~ U[0, L_i - L_{i+1}] (Eqs. 4
    and 5 say exactly that; the map to beta is linear with unit determinant). The Table 1 sets
    keep the rejection sampler, so their seeded draws are unchanged.
    """
    shape = (size,) if isinstance(size, (int, np.integer)) else tuple(size)
    count = int(np.prod(shape)) if shape else 1
    n = tubes.n_tubes
    lengths = _lengths(tubes)
    if rejection_acceptance(tubes) < MIN_REJECTION_ACCEPTANCE:
        gaps = rng.random((count, n)) * np.r_[lengths[:-1] - lengths[1:], lengths[-1]]
        beta = -np.cumsum(gaps[:, ::-1], axis=1)[:, ::-1]  # beta_i = -(L_n part + gaps outside tube i)
        beta = project_extensions(tubes, beta).reshape(shape + (n,))  # rounding only
        alpha = wrap_angle_rad(rng.uniform(-np.pi, np.pi, size=shape + (n,)))
        return alpha, beta
    accepted: list[np.ndarray] = []
    have = 0
    while have < count:
        draw = max(64, 4 * (count - have))
        candidate = -rng.random((draw, n)) * lengths
        candidate = candidate[extensions_feasible(tubes, candidate, atol_m=0.0)]
        accepted.append(candidate)
        have += len(candidate)
    beta = np.concatenate(accepted)[:count].reshape(shape + (n,))
    alpha = wrap_angle_rad(rng.uniform(-np.pi, np.pi, size=shape + (n,)))
    return alpha, beta


MIN_REJECTION_ACCEPTANCE = 0.01


def default_initial_joints(tubes: TubeSet) -> tuple[np.ndarray, np.ndarray]:
    """The documented default start: every rotation 0 rad, every tube half extended.

    Half extended means beta_i = -L_i / 2 (m), then projected onto Eqs. 4 and 5 (it is already
    feasible for non-increasing lengths).
    """
    lengths = np.asarray(tubes.lengths_m, dtype=float)
    return np.zeros(tubes.n_tubes), project_extensions(tubes, -0.5 * lengths)


def rejection_acceptance(tubes: TubeSet) -> float:
    """Share of the box prod_i [-L_i, 0] that satisfies Eqs. 4 and 5 (see :func:`sample_joints`)."""
    lengths = _lengths(tubes)
    gaps = np.r_[lengths[:-1] - lengths[1:], lengths[-1]]
    return float(np.prod(gaps / lengths))


def tip_distances_m(tubes: TubeSet, beta: np.ndarray) -> np.ndarray:
    """Arc length s = L_i + beta_i (m) of every tube tip in front of the base plate."""
    return np.asarray(beta) + _lengths(tubes, np.result_type(beta, np.float32))


def section_lengths_m(tubes: TubeSet, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Straight and curved lengths (m) of every section, each of shape (..., n); index k = section k+1.

    Section k spans s in [tip_{k+1}, tip_k] (tip_{n+1} = 0); tube k is straight until
    s = beta_k + straight_length_k and curved after it.
    """
    beta = np.asarray(beta)
    tips = tip_distances_m(tubes, beta)
    starts = np.concatenate([tips[..., 1:], np.zeros_like(tips[..., :1])], axis=-1)
    total = np.maximum(tips - starts, 0.0)
    curve_start = beta + np.asarray(tubes.straight_lengths_m, dtype=tips.dtype)
    straight = np.clip(curve_start - starts, 0.0, total)
    return straight, total - straight


def _check_joints(tubes: TubeSet, alpha: np.ndarray, beta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    alpha = np.asarray(alpha)
    beta = np.asarray(beta)
    n = tubes.n_tubes
    if alpha.shape[-1:] != (n,):
        raise ValueError(f"alpha: expected last dimension {n} (one rotation per tube), got shape {alpha.shape}")
    if beta.shape[-1:] != (n,):
        raise ValueError(f"beta: expected last dimension {n} (one extension per tube), got shape {beta.shape}")
    if alpha.shape != beta.shape:
        alpha, beta = np.broadcast_arrays(alpha, beta)
    dtype = np.float32 if (alpha.dtype == np.float32 and beta.dtype == np.float32) else np.float64
    return alpha.astype(dtype, copy=False), beta.astype(dtype, copy=False)


def tip_positions(tubes: TubeSet, alpha: np.ndarray, beta: np.ndarray) -> np.ndarray:
    """Tip positions (m) of the dominant-stiffness model, Eq. 11, batched.

    Args:
        tubes: the tube set.
        alpha: rotations in rad, shape (..., n).
        beta: extensions in m, shape (..., n), expected to satisfy Eqs. 4 and 5 (see
            :func:`project_extensions`); infeasible sections of negative length are treated as 0.

    Returns:
        Tips of shape (..., 3) in the base frame, in float32 when both inputs are float32 and
        float64 otherwise.
    """
    alpha, beta = _check_joints(tubes, alpha, beta)
    batch_shape = alpha.shape[:-1]
    n = tubes.n_tubes
    flat_alpha = alpha.reshape(-1, n)
    flat_beta = beta.reshape(-1, n)
    out = np.empty((flat_alpha.shape[0], 3), dtype=alpha.dtype)
    for start in range(0, flat_alpha.shape[0], _CHUNK):
        stop = start + _CHUNK
        _tips_chunk(tubes, flat_alpha[start:stop], flat_beta[start:stop], out[start:stop])
    return out.reshape(batch_shape + (3,))


def _tips_chunk(tubes: TubeSet, alpha: np.ndarray, beta: np.ndarray, out: np.ndarray) -> None:
    """Eq. 11 evaluated from the tip backwards for one chunk of samples (rows)."""
    n = tubes.n_tubes
    lengths = tubes.lengths_m
    kappas = tubes.curvatures_per_m
    straights = tubes.straight_lengths_m
    fully_curved = tubes.fully_curved
    # Arc-length position of every tube tip: s_i = L_i + beta_i.
    tips = beta + np.asarray(lengths, dtype=beta.dtype)
    x = y = z = None
    for k in range(n):  # section k+1, from the tip section (k = 0) to the base section (k = n-1)
        start = tips[:, k + 1] if k + 1 < n else 0.0
        total = np.maximum(tips[:, k] - start, 0.0)
        if fully_curved:
            curved = total
            straight = None
        else:
            straight = np.clip(beta[:, k] + straights[k] - start, 0.0, total)
            curved = total - straight
        c_a = np.cos(alpha[:, k])
        s_a = np.sin(alpha[:, k])
        kappa = kappas[k]
        if kappa > STRAIGHT_BELOW_PER_M:
            theta = curved * kappa
            c_t = np.cos(theta)
            s_t = np.sin(theta)
            p_x = (1.0 - c_t) * (1.0 / kappa)
            p_z = s_t * (1.0 / kappa)
        else:
            c_t = s_t = None
            p_x = 0.0
            p_z = curved
        if x is None:
            # v = T_1 . 0 = Rz(alpha) p
            x = c_a * p_x
            y = s_a * p_x
            z = p_z if not np.isscalar(p_z) else np.full_like(c_a, p_z)
            z = np.array(z, copy=True)
        else:
            # v <- Rz(alpha) (Ry(theta) Rz(-alpha) v + p)
            u_x = c_a * x + s_a * y
            u_y = c_a * y - s_a * x
            if c_t is not None:
                w_x = c_t * u_x + s_t * z + p_x
                w_z = c_t * z - s_t * u_x + p_z
            else:
                w_x = u_x
                w_z = z + p_z
            x = c_a * w_x - s_a * u_y
            y = s_a * w_x + c_a * u_y
            z = w_z
        if straight is not None:
            z = z + straight  # the straight part precedes the arc and runs along the local z
    out[:, 0] = x
    out[:, 1] = y
    out[:, 2] = z


def tip_frame(tubes: TubeSet, alpha, beta) -> np.ndarray:
    """4x4 pose of the tip of ONE configuration in the base frame: Eq. 11's chain of Eq. 10 sections.

    ``alpha`` (rad) and ``beta`` (m) have shape (n,) and ``beta`` is expected to satisfy Eqs. 4
    and 5 (:func:`project_extensions`); infeasible sections are treated as length 0, as in
    :func:`tip_positions`. The translation is the tip of Eq. 11; the z axis is the backbone
    tangent at the tip. Scalar float math: this is the per-command path of ``sim_node`` (a few
    microseconds, where the batched NumPy functions cost tens of microseconds for one sample).
    """
    n = tubes.n_tubes
    alpha, beta = np.asarray(alpha, dtype=float), np.asarray(beta, dtype=float)
    if alpha.shape != (n,) or beta.shape != (n,):
        raise ValueError(f"alpha, beta: expected shape ({n},) each (one value per tube), got {alpha.shape} and {beta.shape}")
    a, b = alpha.tolist(), beta.tolist()
    lengths, straights, kappas = tubes.lengths_m, tubes.straight_lengths_m, tubes.curvatures_per_m
    tips = [b[i] + lengths[i] for i in range(n)]
    # rows of the 3x4 affine part, composed base (section n) to tip (section 1)
    r00, r01, r02, t0 = 1.0, 0.0, 0.0, 0.0
    r10, r11, r12, t1 = 0.0, 1.0, 0.0, 0.0
    r20, r21, r22, t2 = 0.0, 0.0, 1.0, 0.0
    for k in range(n - 1, -1, -1):
        start = tips[k + 1] if k + 1 < n else 0.0
        total = max(tips[k] - start, 0.0)
        straight = min(max(b[k] + straights[k] - start, 0.0), total)
        curved = total - straight
        kappa = kappas[k]
        c_a, s_a = math.cos(a[k]), math.sin(a[k])
        theta = kappa * curved
        c_t, s_t = math.cos(theta), math.sin(theta)
        if kappa > STRAIGHT_BELOW_PER_M:
            p_x, p_z = (1.0 - c_t) / kappa, s_t / kappa
        else:
            p_x, p_z = 0.0, curved
        # Eq. 10 (as _section_transform), the straight run added along the local z
        m00 = c_a * c_a * (c_t - 1.0) + 1.0
        m01 = s_a * c_a * (c_t - 1.0)
        m02 = c_a * s_t
        m11 = c_a * c_a * (1.0 - c_t) + c_t
        m12 = s_a * s_t
        m20, m21, m22 = -c_a * s_t, -s_a * s_t, c_t
        x, y, z = c_a * p_x, s_a * p_x, p_z + straight
        t0, t1, t2 = (r00 * x + r01 * y + r02 * z + t0, r10 * x + r11 * y + r12 * z + t1, r20 * x + r21 * y + r22 * z + t2)
        r00, r01, r02 = r00 * m00 + r01 * m01 + r02 * m20, r00 * m01 + r01 * m11 + r02 * m21, r00 * m02 + r01 * m12 + r02 * m22
        r10, r11, r12 = r10 * m00 + r11 * m01 + r12 * m20, r10 * m01 + r11 * m11 + r12 * m21, r10 * m02 + r11 * m12 + r12 * m22
        r20, r21, r22 = r20 * m00 + r21 * m01 + r22 * m20, r20 * m01 + r21 * m11 + r22 * m21, r20 * m02 + r21 * m12 + r22 * m22
    return np.array([[r00, r01, r02, t0], [r10, r11, r12, t1], [r20, r21, r22, t2], [0.0, 0.0, 0.0, 1.0]])


def backbone_points(tubes: TubeSet, alpha: np.ndarray, beta: np.ndarray, points_per_section: int = 10) -> np.ndarray:
    """Backbone points (m) from the base to the tip, shape (..., 1 + n * points_per_section, 3).

    The first point is the base origin; each section contributes ``points_per_section`` points
    evenly spaced in arc length, the last of which is that section's distal end. The final point
    equals :func:`tip_positions`.
    """
    if points_per_section < 1:
        raise ValueError(f"points_per_section: must be >= 1, got {points_per_section}")
    alpha, beta = _check_joints(tubes, alpha, beta)
    batch_shape = alpha.shape[:-1]
    n = tubes.n_tubes
    straight, curved = section_lengths_m(tubes, beta)
    frame = np.broadcast_to(np.eye(4, dtype=alpha.dtype), batch_shape + (4, 4)).copy()
    points = [frame[..., None, :3, 3].copy()]
    fractions = np.arange(1, points_per_section + 1, dtype=alpha.dtype) / points_per_section
    for k in range(n - 1, -1, -1):  # base section (tube n) first
        # All points_per_section points of the section in one batched evaluation (a trailing axis).
        s = fractions * (straight[..., k] + curved[..., k])[..., None]
        s_straight = np.minimum(s, straight[..., k, None])
        local = _section_transform(np.broadcast_to(alpha[..., k, None], s.shape), tubes.curvatures_per_m[k], s_straight, s - s_straight)
        # (frame @ local)[..., :3, 3]: the frame's rotation applied to each local offset, plus its origin.
        points.append(np.einsum("...ij,...pj->...pi", frame[..., :3, :3], local[..., :3, 3]) + frame[..., None, :3, 3])
        frame = frame @ local[..., -1, :, :]  # the last point is the section's distal end (fraction 1)
    return np.concatenate(points, axis=-2)


def _section_transform(alpha: np.ndarray, kappa: float, straight_m: np.ndarray, curved_m: np.ndarray) -> np.ndarray:
    """4x4 transform of one section: a straight run along z, then the arc of Eq. 10."""
    c_a, s_a = np.cos(alpha), np.sin(alpha)
    theta = kappa * curved_m
    c_t, s_t = np.cos(theta), np.sin(theta)
    if kappa > STRAIGHT_BELOW_PER_M:
        p_x = (1.0 - c_t) / kappa
        p_z = s_t / kappa
    else:
        p_x = np.zeros_like(curved_m)
        p_z = curved_m
    t = np.zeros(np.shape(alpha) + (4, 4), dtype=np.result_type(alpha, curved_m))
    # Eq. 10 (Webster & Jones closed form of Rz(alpha) Ry(theta) Rz(-alpha) with the arc offset).
    t[..., 0, 0] = c_a**2 * (c_t - 1.0) + 1.0
    t[..., 0, 1] = s_a * c_a * (c_t - 1.0)
    t[..., 0, 2] = c_a * s_t
    t[..., 1, 0] = s_a * c_a * (c_t - 1.0)
    t[..., 1, 1] = c_a**2 * (1.0 - c_t) + c_t
    t[..., 1, 2] = s_a * s_t
    t[..., 2, 0] = -c_a * s_t
    t[..., 2, 1] = -s_a * s_t
    t[..., 2, 2] = c_t
    t[..., 0, 3] = c_a * p_x
    t[..., 1, 3] = s_a * p_x
    t[..., 2, 3] = p_z + straight_m
    t[..., 3, 3] = 1.0
    return t
