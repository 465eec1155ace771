"""Independent per-sample reference of the dominant-stiffness kinematics (Eqs. 10 and 11).

Written for clarity, not speed: one 4x4 homogeneous matrix per section, built from the explicit
Webster & Jones closed form of Eq. 10 and multiplied from the base to the tip (Eq. 11). Used by
the tests to check :func:`ctr_sim.core.kinematics.tip_positions` and by the benchmark as the baseline.
"""

from __future__ import annotations

import math

import numpy as np

from ctr_sim.core.tubes import TubeSet


def arc_transform(alpha_rad: float, kappa_per_m: float, length_m: float) -> np.ndarray:
    """Eq. 10: transform of a constant-curvature arc of ``length_m`` bent in the plane at ``alpha_rad``."""
    ca, sa = math.cos(alpha_rad), math.sin(alpha_rad)
    theta = kappa_per_m * length_m
    ct, st = math.cos(theta), math.sin(theta)
    if kappa_per_m > 1e-9:  # as ctr_sim.core.kinematics.STRAIGHT_BELOW_PER_M: a subnormal curvature overflows 1 / kappa
        px, pz = (1.0 - ct) / kappa_per_m, st / kappa_per_m
    else:
        px, pz = 0.0, length_m
    return np.array(
        [
            [ca * ca * (ct - 1.0) + 1.0, sa * ca * (ct - 1.0), ca * st, ca * px],
            [sa * ca * (ct - 1.0), ca * ca * (1.0 - ct) + ct, sa * st, sa * px],
            [-ca * st, -sa * st, ct, pz],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def straight_transform(length_m: float) -> np.ndarray:
    """A straight run of ``length_m`` along the local z axis."""
    t = np.eye(4)
    t[2, 3] = length_m
    return t


def tip_position_one(tubes: TubeSet, alpha_rad, beta_m) -> np.ndarray:
    """Tip (m) of one joint configuration: walk the sections from the base, Eq. 11."""
    return tip_frame_one(tubes, alpha_rad, beta_m)[:3, 3].copy()


def tip_frame_one(tubes: TubeSet, alpha_rad, beta_m) -> np.ndarray:
    """4x4 tip frame of one joint configuration: the product of Eq. 11, section by section."""
    n = tubes.n_tubes
    frame = np.eye(4)
    tip_s = [tubes.tubes[i].length_m + float(beta_m[i]) for i in range(n)]
    for k in range(n - 1, -1, -1):  # section k+1 is driven by tube k+1; the outermost comes first
        tube = tubes.tubes[k]
        start = tip_s[k + 1] if k + 1 < n else 0.0
        end = tip_s[k]
        if end <= start:
            continue
        curve_start = float(beta_m[k]) + tube.straight_length_m
        straight_len = min(max(curve_start - start, 0.0), end - start)
        curved_len = (end - start) - straight_len
        frame = frame @ straight_transform(straight_len)
        frame = frame @ arc_transform(float(alpha_rad[k]), tube.curvature_per_m, curved_len)
    return frame


def tip_positions_loop(tubes: TubeSet, alpha_rad: np.ndarray, beta_m: np.ndarray) -> np.ndarray:
    """Per-sample loop over :func:`tip_position_one`; shape (N, n) -> (N, 3)."""
    alpha_rad = np.asarray(alpha_rad, dtype=float).reshape(-1, tubes.n_tubes)
    beta_m = np.asarray(beta_m, dtype=float).reshape(-1, tubes.n_tubes)
    return np.array([tip_position_one(tubes, a, b) for a, b in zip(alpha_rad, beta_m)])
