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

from ctr_sim.core.frames import ACCEPTED_FRAMES

MIN_TOLERANCE_M = 1e-6
MAX_TOLERANCE_M = 0.02
MAX_PATH_POSES = 10_000
ECHO_CHARS = 64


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
    ``accepted_frames`` (``ctr_base`` or empty; policy_node transforms other frames first). Coordinates must be finite and every waypoint inside the workspace (one batched
    query, :meth:`ctr_policy.control.workspace.Workspace.first_outside`).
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
        if (own or frame) not in accepted_frames:  # ACCEPTED_FRAMES, or the caller's list
            where = f"{field_prefix}.poses[{i}].header.frame_id" if own else f"{field_prefix}.header.frame_id"
            return None, f"{where}: must be '{accepted_frames[0] or accepted_frames[-1]}' (or empty), got {short_repr(own or frame)}"
    points = np.array([(p.pose.position.x, p.pose.position.y, p.pose.position.z) for p in poses], dtype=float)
    bad = np.argwhere(~np.isfinite(points))
    if bad.size:
        i, axis = int(bad[0][0]), "xyz"[int(bad[0][1])]
        return None, f"{field_prefix}.poses[{i}].pose.position.{axis}: must be finite, got {float(points[i, int(bad[0][1])])!r}"
    if workspace is not None:
        i, distance_m = workspace.first_outside(points)
        if i is not None:
            where = "more than one margin" if not distance_m < 1.0 else f"{distance_m * 1e3:.2f} mm"
            return None, (f"{field_prefix}.poses[{i}].pose.position: {format_xyz_m(points[i])} m is outside the "
                          f"workspace: {where} from the nearest reachable tip (workspace_margin_m = "
                          f"{workspace.margin_m * 1e3:.2f} mm)")
    return points, ""
