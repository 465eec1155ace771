"""Checks of what enters policy_node: policy files, robot state, requests and paths (ROS-free).

Each check returns a refusal message that names the field (or None / raises with such a message),
so the node can refuse, log and keep running with its state intact. The rules:

* A policy file must hold finite weights and a usable normaliser: every tensor of ``actor`` and
  of ``features`` finite, every normaliser ``std`` > 0 (Eq. 7's actions come out of that network;
  one NaN weight makes every action NaN).
* A robot state (joints in rad / m, tip in m) must be finite; a non-finite one is ignored.
* A request's own ``tolerance_m`` is 0 (the node's default) or in
  [:data:`MIN_TOLERANCE_M`, :data:`MAX_TOLERANCE_M`]; ``timeout_s`` is 0 (the default) or in
  (0, limit].
* A path has at most :data:`MAX_PATH_POSES` poses; its poses are checked in one vectorised pass.
* Text echoed from a sender (frame ids) is cut to :data:`ECHO_CHARS` characters.
"""

from __future__ import annotations

import math

import numpy as np

MIN_TOLERANCE_M = 1e-6
MAX_TOLERANCE_M = 0.02
MAX_PATH_POSES = 10_000
ECHO_CHARS = 64
from ctr_sim.core.frames import BASE_FRAME  # noqa: E402
ACCEPTED_FRAMES = (BASE_FRAME, "")


def format_xyz_m(xyz) -> str:
    """``(x, y, z)`` in metres, 4 decimals, or 3 significant digits for huge values (no 150-digit
    numbers in a refusal)."""
    return "(" + ", ".join(f"{v:.4f}" if abs(v) < 1e3 else f"{v:.3e}" for v in (float(c) for c in xyz)) + ")"


def short_repr(value, limit: int = ECHO_CHARS) -> str:
    """``repr(value)`` cut to about ``limit`` characters (senders' strings can be megabytes)."""
    if isinstance(value, str) and len(value) > limit:
        return f"{value[:limit]!r}... ({len(value)} characters)"
    text = repr(value)
    return text if len(text) <= limit + 20 else f"{text[:limit]}... ({len(text)} characters)"


def _tensor_problem(name: str, tensor) -> str | None:
    import torch

    if not isinstance(tensor, torch.Tensor):
        return None
    if tensor.is_floating_point() and not bool(torch.isfinite(tensor).all()):
        bad = int((~torch.isfinite(tensor)).sum())
        return f"{name}: {bad} of {tensor.numel()} values are not finite (NaN or inf)"
    return None


def policy_payload_problem(payload: dict) -> str | None:
    """Why the weights or normaliser of a policy payload are unusable (None when they are fine).

    Checks every floating tensor of ``payload['actor']`` and ``payload['features']`` for NaN/inf
    and every normaliser's ``std`` for values <= 0; the message names the tensor, e.g.
    ``actor['body.0.weight']`` or ``features['obs']['std']``.
    """
    actor = payload.get("actor")
    if isinstance(actor, dict):
        for key, tensor in actor.items():
            problem = _tensor_problem(f"actor[{key!r}]", tensor)
            if problem:
                return problem
    features = payload.get("features")
    if isinstance(features, dict):
        for group, stats in features.items():
            if not isinstance(stats, dict):
                continue
            for key, tensor in stats.items():
                name = f"features[{group!r}][{key!r}]"
                problem = _tensor_problem(name, tensor)
                if problem:
                    return problem
                if key == "std" and hasattr(tensor, "le") and bool((tensor <= 0).any()):
                    return f"{name}: a normaliser standard deviation must be > 0"
    return None


def finite_state_problem(field: str, values) -> str | None:
    """A refusal naming ``field[i]`` when a state vector holds NaN or inf, else None.

    Called on every state message of the control loop, so a finite state (the usual case) is
    checked in one step: ``math.fsum`` is finite only when every value is (it raises on an
    overflowing finite sum); otherwise the values are looked at one by one.
    """
    try:
        if math.isfinite(math.fsum(values)):
            return None
    except (TypeError, ValueError, OverflowError):  # nested, non-numeric, or a finite sum too large for fsum
        pass
    arr = np.asarray(values, dtype=float).reshape(-1)
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        return f"{field}[{int(bad[0])}]: must be finite, got {float(arr[bad[0]])!r}"
    return None


def robot_state_problem(rotation_rad, extension_m, tip_xyz_m, n_tubes: int) -> str | None:
    """A refusal naming the field when a RobotState's joints are not n finite values each or its tip
    position (x, y, z in m) is not finite, else None."""
    for name, values in (("rotation_rad", rotation_rad), ("extension_m", extension_m)):
        if len(values) != n_tubes:
            return f"robot_state.{name}: {len(values)} values, expected {n_tubes} (one per tube)"
        problem = finite_state_problem(f"robot_state.{name}", values)
        if problem:
            return problem
    return finite_state_problem("robot_state.tip.position", tip_xyz_m)


def tolerance_problem(tolerance_m: float, field: str = "tolerance_m") -> str | None:
    """A request's tolerance (m): 0 means the node's ``goal_tolerance_m``; else it must be finite
    and in [MIN_TOLERANCE_M, MAX_TOLERANCE_M]."""
    value = float(tolerance_m)
    if value == 0.0:
        return None
    if not math.isfinite(value) or not MIN_TOLERANCE_M <= value <= MAX_TOLERANCE_M:
        return (f"{field}: must be 0 (the node's goal_tolerance_m) or in [{MIN_TOLERANCE_M * 1e3:g}, "
                f"{MAX_TOLERANCE_M * 1e3:g}] mm, got {value!r} m")
    return None


def timeout_problem(timeout_s: float, limit_s: float, field: str = "timeout_s") -> str | None:
    """A request's time limit (s): 0 means the node's default; else finite in (0, limit_s]."""
    value = float(timeout_s)
    if value == 0.0:
        return None
    if not math.isfinite(value) or not 0.0 < value <= limit_s:
        return f"{field}: must be 0 (the node's default) or in (0, {limit_s:g}] s, got {value!r}"
    return None


def path_points(path, workspace, field_prefix: str = "path", accepted_frames=ACCEPTED_FRAMES) -> tuple[np.ndarray | None, str]:
    """Waypoints (m, shape (k, 3)) of a nav_msgs/Path, or (None, a refusal naming the field).

    Frames: a pose's own frame, or the path's when the pose's is empty, must be one of
    ``accepted_frames`` (``ctr_base`` or empty; policy_node transforms other frames first). Coordinates must be finite and every waypoint inside the workspace (one batched query).
    At most :data:`MAX_PATH_POSES` poses.
    """
    poses = path.poses
    count = len(poses)
    if count == 0:
        return None, f"{field_prefix}.poses: the path has no waypoints"
    if count > MAX_PATH_POSES:
        return None, f"{field_prefix}.poses: {count} poses is more than the limit of {MAX_PATH_POSES}; split the path"
    frame = path.header.frame_id
    for i, pose in enumerate(poses):  # a pose's own frame, else the path's
        own = pose.header.frame_id
        if (own or frame) not in accepted_frames:
            where = f"{field_prefix}.poses[{i}].header.frame_id" if own else f"{field_prefix}.header.frame_id"
            return None, f"{where}: must be '{accepted_frames[0] or accepted_frames[-1]}' (or empty), got {short_repr(own or frame)}"
    points = np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z) for p in poses], dtype=float)
    bad = np.argwhere(~np.isfinite(points))
    if bad.size:
        i, axis = int(bad[0][0]), "xyz"[int(bad[0][1])]
        return None, f"{field_prefix}.poses[{i}].pose.position.{axis}: must be finite, got {float(points[i, int(bad[0][1])])!r}"
    if workspace is not None:
        i, distance_m = first_outside(workspace, points)
        if i is not None:
            where = "more than one margin" if not distance_m < 1.0 else f"{distance_m * 1e3:.2f} mm"
            return None, (f"{field_prefix}.poses[{i}].pose.position: {format_xyz_m(points[i])} m is outside the "
                          f"workspace: {where} from the nearest reachable tip (workspace_margin_m = "
                          f"{workspace.margin_m * 1e3:.2f} mm)")
    return points, ""


def first_outside(workspace, points_m: np.ndarray, probe: int = 32) -> tuple[int | None, float]:
    """The index of the first point (k, 3) outside ``workspace`` and its distance (m), or (None, 0).

    Same rule as :meth:`Workspace.contains` (inside: a sampled reachable tip within the margin),
    in two vectorised stages: a point is inside at once when one of the first ``probe`` samples of
    its own voxel is within the margin (nearly every reachable point); only the rest get the full
    27-voxel search, in order, stopping at the first chunk with a point outside.
    """
    points = np.asarray(points_m, dtype=float).reshape(-1, 3)
    keys, starts, stops, tips = _sorted_cells(workspace)
    margin = workspace.margin_m
    finite = np.all(np.isfinite(points), axis=1)
    safe = np.where(finite[:, None], points, 0.0)
    wanted = _cell_keys(np.floor(safe / margin).astype(np.int64))
    at = np.minimum(np.searchsorted(keys, wanted), len(keys) - 1)
    found = (keys[at] == wanted) & finite
    index = starts[at][:, None] + np.arange(probe)[None]
    valid = found[:, None] & (index < stops[at][:, None])
    index = np.where(valid, index, 0)
    d = np.linalg.norm(tips[index] - safe[:, None, :], axis=2)
    inside = np.any(valid & (d <= margin), axis=1)
    rest = np.flatnonzero(~inside)
    for start in range(0, len(rest), _CHUNK_POINTS):
        chunk = rest[start:start + _CHUNK_POINTS]
        distance = _nearest_chunk((keys, starts, stops, tips), margin, safe[chunk])
        distance[~finite[chunk]] = np.inf
        outside = np.flatnonzero(~(distance <= margin))
        if outside.size:
            return int(chunk[outside[0]]), float(distance[outside[0]])
    return None, 0.0


def nearest_distances_m(workspace, points_m: np.ndarray) -> np.ndarray:
    """Distances (m) from points (k, 3) to the nearest reachable tip of ``workspace``, vectorised.

    Same answer as :meth:`ctr_policy.control.workspace.Workspace.nearest_distance_m` (inf when no sample
    lies in the 27 cells around a point), without a Python loop per point: the samples of the
    27 neighbour cells of every point are gathered with one index array and reduced with
    ``np.minimum.reduceat``.
    """
    points = np.asarray(points_m, dtype=float).reshape(-1, 3)
    out = np.full(len(points), np.inf)
    finite = np.all(np.isfinite(points), axis=1)
    points = np.where(finite[:, None], points, 0.0)
    cells = _sorted_cells(workspace)
    for start in range(0, len(points), _CHUNK_POINTS):  # bounds the gathered samples' memory
        out[start:start + _CHUNK_POINTS] = _nearest_chunk(cells, workspace.margin_m, points[start:start + _CHUNK_POINTS])
    out[~finite] = np.inf
    return out


_CHUNK_POINTS = 256
_OFFSETS = np.array([(dx, dy, dz) for dx in (-1, 0, 1) for dy in (-1, 0, 1) for dz in (-1, 0, 1)], dtype=np.int64)


def _nearest_chunk(cells, margin_m: float, points: np.ndarray) -> np.ndarray:
    keys, starts, stops, tips = cells
    out = np.full(len(points), np.inf)
    base = np.floor(points / margin_m).astype(np.int64)
    wanted = _cell_keys((base[:, None, :] + _OFFSETS[None]).reshape(-1, 3))  # (k * 27,)
    owner = np.repeat(np.arange(len(points)), len(_OFFSETS))
    at = np.minimum(np.searchsorted(keys, wanted), len(keys) - 1)
    found = keys[at] == wanted
    if not found.any():
        return out
    owner, at = owner[found], at[found]
    lengths = stops[at] - starts[at]
    # Sample indices of every (point, cell) pair, concatenated; one distance per gathered sample.
    sample = np.repeat(starts[at] - np.cumsum(lengths) + lengths, lengths) + np.arange(int(lengths.sum()))
    who = np.repeat(owner, lengths)  # non-decreasing: pairs are in point order
    distance = np.linalg.norm(tips[sample] - points[who], axis=1)
    group_starts = np.flatnonzero(np.r_[True, who[1:] != who[:-1]])
    out[who[group_starts]] = np.minimum.reduceat(distance, group_starts)
    return out


_KEY_OFFSET = np.int64(1 << 20)


def _cell_keys(cells: np.ndarray) -> np.ndarray:
    """One int64 per voxel (cells within +-2^20 of the origin per axis: +-5 km at a 5 mm margin)."""
    c = cells + _KEY_OFFSET
    return (c[:, 0] << 42) | (c[:, 1] << 21) | c[:, 2]


def _sorted_cells(workspace):
    """Sorted voxel keys of the workspace samples and each key's sample span (cached per margin)."""
    cache = getattr(workspace, "_vectorised_cells", None)
    if cache is not None and cache[0] == workspace.margin_m and cache[1] is workspace.tips_m:
        return cache[2]
    cells = np.floor(workspace.tips_m / workspace.margin_m).astype(np.int64)
    keys = _cell_keys(cells)
    order = np.argsort(keys, kind="stable")
    keys, tips = keys[order], workspace.tips_m[order]
    starts = np.flatnonzero(np.r_[True, keys[1:] != keys[:-1]])
    stops = np.r_[starts[1:], len(keys)]
    value = (keys[starts], starts, stops, tips)
    workspace._vectorised_cells = (workspace.margin_m, workspace.tips_m, value)
    return value
