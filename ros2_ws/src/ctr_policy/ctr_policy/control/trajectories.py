"""The paper's trajectories (Table 3, Fig. 7): circle, square and triangle on a z-plane, in metres.

The plane is ``z = 100 mm`` for 2 tubes and ``z = 125 mm`` for 3 and 4 tubes (high extension,
where the joint-to-Cartesian sampling bias shows). The Table 1 workspaces are rotationally
symmetric about the insertion axis, so on such a plane the reachable tips form an annulus
between ``r_min`` and ``r_max`` (:meth:`ctr_policy.control.workspace.Workspace.plane_annulus`). Defaults:

* circle: centred on the axis, radius the middle of the annulus, so that following it needs only
  rotations (as the paper notes);
* square and triangle: centred at the middle radius on the 45 degree diagonal (one quadrant, as
  in the paper), circumradius 30 % of the annulus width, so they need rotation and extension.

Waypoints are spread evenly by arc length along the closed outline, starting at a vertex (angle
0 for the circle) and not repeating the start point. Every waypoint is checked against the
workspace. Run ``python -m ctr_policy.control.trajectories circle --tubes paper3`` to print a shape as a
nav_msgs/Path in the YAML form that ``ros2 topic pub /path nav_msgs/msg/Path`` accepts, or
``--publish`` to publish it on ``path`` once (policy_node follows it).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from ctr_sim.core.frames import BASE_FRAME
from ctr_sim.core.tubes import resolve_tubes

SHAPES = ("circle", "square", "triangle")
PAPER_PLANE_Z_M = {2: 0.100, 3: 0.125, 4: 0.125}
DEFAULT_POINTS = 100


def paper_plane_z_m(n_tubes: int) -> float:
    """The z-plane of Table 3 (m): 100 mm for 2 tubes, 125 mm for 3 and 4."""
    return PAPER_PLANE_Z_M.get(n_tubes, 0.125)


def resample_closed(vertices_xy: np.ndarray, n_points: int) -> np.ndarray:
    """``n_points`` points evenly spaced by arc length along the closed polygon ``vertices_xy`` (k, 2)."""
    vertices = np.asarray(vertices_xy, dtype=float)
    closed = np.vstack([vertices, vertices[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    cumulative = np.concatenate([[0.0], np.cumsum(seg)])
    s = np.linspace(0.0, cumulative[-1], n_points, endpoint=False)
    x = np.interp(s, cumulative, closed[:, 0])
    y = np.interp(s, cumulative, closed[:, 1])
    return np.stack([x, y], axis=1)


def circle(center_xy, radius_m: float, z_m: float, n_points: int = DEFAULT_POINTS) -> np.ndarray:
    """A circle of ``radius_m`` about ``center_xy`` on the plane ``z_m``: (n, 3) in metres."""
    angle = np.linspace(0.0, 2.0 * np.pi, n_points, endpoint=False)
    xy = np.asarray(center_xy, dtype=float) + radius_m * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    return np.column_stack([xy, np.full(n_points, z_m)])


def regular_polygon(sides: int, center_xy, circumradius_m: float, z_m: float, n_points: int = DEFAULT_POINTS,
                    rotation_rad: float = 0.0) -> np.ndarray:
    """A regular polygon (vertices on a circle of ``circumradius_m``) resampled to ``n_points``."""
    angle = rotation_rad + np.arange(sides) * 2.0 * np.pi / sides
    vertices = np.asarray(center_xy, dtype=float) + circumradius_m * np.stack([np.cos(angle), np.sin(angle)], axis=1)
    xy = resample_closed(vertices, n_points)
    return np.column_stack([xy, np.full(n_points, z_m)])


def square(center_xy, circumradius_m: float, z_m: float, n_points: int = DEFAULT_POINTS) -> np.ndarray:
    """An axis-aligned square whose corners lie ``circumradius_m`` from ``center_xy``."""
    return regular_polygon(4, center_xy, circumradius_m, z_m, n_points, rotation_rad=np.pi / 4)


def triangle(center_xy, circumradius_m: float, z_m: float, n_points: int = DEFAULT_POINTS) -> np.ndarray:
    """An equilateral triangle, one corner pointing along +y, corners ``circumradius_m`` from the centre."""
    return regular_polygon(3, center_xy, circumradius_m, z_m, n_points, rotation_rad=np.pi / 2)


def default_geometry(shape: str, workspace, z_m: float) -> tuple[tuple[float, float], float]:
    """Default centre (m) and size (radius or circumradius, m) of ``shape`` on plane ``z_m``."""
    annulus = workspace.plane_annulus(z_m)
    r_mid = 0.5 * (annulus.r_min_m + annulus.r_max_m)
    if shape == "circle":
        return (0.0, 0.0), r_mid
    diagonal = r_mid / math.sqrt(2.0)
    return (diagonal, diagonal), 0.3 * (annulus.r_max_m - annulus.r_min_m)


def shape_waypoints(
    shape: str,
    tubes="paper3",
    z_m: float | None = None,
    center_xy=None,
    size_m: float | None = None,
    n_points: int = DEFAULT_POINTS,
    workspace=None,
    margin_m: float | None = None,
) -> np.ndarray:
    """Waypoints (n, 3), metres, of ``shape`` for the tube set, checked against the workspace.

    ``z_m`` defaults to the paper's plane, ``center_xy`` and ``size_m`` (radius for the circle,
    circumradius otherwise) to :func:`default_geometry`. Raises ValueError naming the first
    waypoint outside the workspace.
    """
    from ctr_policy.control.workspace import workspace_for

    if shape not in SHAPES:
        raise ValueError(f"shape: must be one of {SHAPES}, got {shape!r}")
    if n_points < 3:
        raise ValueError(f"n_points: must be >= 3, got {n_points}")
    tube_set = resolve_tubes(tubes)
    workspace = workspace if workspace is not None else workspace_for(tubes)
    z_m = paper_plane_z_m(tube_set.n_tubes) if z_m is None else float(z_m)
    if center_xy is None or size_m is None:
        default_center, default_size = default_geometry(shape, workspace, z_m)
        center_xy = default_center if center_xy is None else center_xy
        size_m = default_size if size_m is None else size_m
    if not (math.isfinite(size_m) and size_m > 0):
        raise ValueError(f"size_m: must be a finite size > 0 m, got {size_m!r}")
    make = {"circle": circle, "square": square, "triangle": triangle}[shape]
    points = make(center_xy, float(size_m), z_m, n_points)
    inside = workspace.contains(points, margin_m)
    if not np.all(inside):
        i = int(np.flatnonzero(~inside)[0])
        raise ValueError(
            f"{shape}: waypoint {i} at ({points[i, 0] * 1e3:.1f}, {points[i, 1] * 1e3:.1f}, {points[i, 2] * 1e3:.1f}) mm "
            f"is outside the workspace of this tube set; choose another centre, size or z"
        )
    return points


def tracking_stats_mm(errors_m) -> dict[str, float]:
    """:func:`ctr_policy.control.controller.error_stats_m` in millimetres, with the waypoint count (NaN for none)."""
    from ctr_policy.control.controller import error_stats_m

    count = int(np.asarray(errors_m).size)
    if count == 0:
        return {"mean_mm": float("nan"), "std_mm": float("nan"), "max_mm": float("nan"), "waypoints": 0}
    stats = error_stats_m(errors_m)
    return {"mean_mm": stats["mean_m"] * 1e3, "std_mm": stats["std_m"] * 1e3, "max_mm": stats["max_m"] * 1e3, "waypoints": count}


def is_closed_path(points_m: np.ndarray) -> bool:
    """True when the last waypoint is about one spacing from the first (a loop such as the paper's
    shapes, which do not repeat the start point); an open path is drawn and measured open."""
    points = np.asarray(points_m, dtype=float).reshape(-1, 3)
    if len(points) < 3:
        return False
    spacing = np.median(np.linalg.norm(np.diff(points, axis=0), axis=1))
    return bool(np.linalg.norm(points[-1] - points[0]) <= 1.5 * spacing)


def distance_to_path_m(points_m: np.ndarray, path_m: np.ndarray, closed: bool | None = None) -> np.ndarray:
    """Distance (m) of every point (N, 3) to the polyline through ``path_m`` (k, 3), closed or open."""
    path = np.asarray(path_m, dtype=float).reshape(-1, 3)
    closed = is_closed_path(path) if closed is None else closed
    if closed:
        path = np.vstack([path, path[:1]])
    points = np.asarray(points_m, dtype=float).reshape(-1, 3)
    if len(path) == 1:
        return np.linalg.norm(points - path[0], axis=1)
    a, b = path[:-1], path[1:]
    ab = b - a
    t = np.einsum("nkd,kd->nk", points[:, None, :] - a[None], ab) / np.maximum(np.einsum("kd,kd->k", ab, ab), 1e-300)
    nearest = a[None] + np.clip(t, 0.0, 1.0)[..., None] * ab[None]
    return np.min(np.linalg.norm(points[:, None, :] - nearest, axis=2), axis=1)


def plot_tracking(target_m: np.ndarray, followed_m: np.ndarray, path_png: str | Path, title: str = "", closed: bool | None = None) -> Path:
    """Fig. 7 style PNG: desired path (green) and followed tips (red), 3-D view and top view, in mm.

    A closed path (``closed``; default: :func:`is_closed_path`) is drawn as a loop, an open one open.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    target = np.asarray(target_m, dtype=float) * 1e3
    followed = np.asarray(followed_m, dtype=float).reshape(-1, 3) * 1e3
    closed = np.vstack([target, target[:1]]) if (is_closed_path(target_m) if closed is None else closed) else target
    fig = plt.figure(figsize=(10, 4.6))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax3.plot(closed[:, 0], closed[:, 1], closed[:, 2], color="green", label="desired")
    if len(followed):
        ax3.plot(followed[:, 0], followed[:, 1], followed[:, 2], color="red", label="followed")
    ax3.set_xlabel("x (mm)")
    ax3.set_ylabel("y (mm)")
    ax3.set_zlabel("z (mm)")
    ax3.legend(loc="upper left")
    ax = fig.add_subplot(1, 2, 2)
    ax.plot(closed[:, 0], closed[:, 1], color="green", label="desired")
    if len(followed):
        ax.plot(followed[:, 0], followed[:, 1], color="red", marker=".", markersize=3, linewidth=1, label="followed")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_title("top view (z-plane)")
    ax.grid(True, alpha=0.3)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    path_png = Path(path_png)
    path_png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path_png, dpi=110)
    plt.close(fig)
    return path_png


def path_yaml(points_m: np.ndarray, frame_id: str = BASE_FRAME) -> str:
    """A nav_msgs/Path in the YAML flow form of ``ros2 topic pub`` (positions only, metres)."""
    poses = ", ".join(
        f"{{header: {{frame_id: {frame_id}}}, pose: {{position: {{x: {p[0]:.6f}, y: {p[1]:.6f}, z: {p[2]:.6f}}}, orientation: {{w: 1.0}}}}}}"
        for p in np.asarray(points_m, dtype=float)
    )
    return f"{{header: {{frame_id: {frame_id}}}, poses: [{poses}]}}"


def add_shape_arguments(parser: argparse.ArgumentParser) -> None:
    """The shape options shared by this command and ``ctr follow``."""
    parser.add_argument("shape", choices=SHAPES)
    parser.add_argument("--tubes", default="paper3", help="tube set (preset or YAML) of the robot (default paper3)")
    parser.add_argument("--z-mm", type=float, default=None, help="z-plane in mm (default: 100 for 2 tubes, 125 for 3 and 4)")
    parser.add_argument("--center-mm", type=float, nargs=2, default=None, metavar=("X", "Y"), help="centre in mm (default: see module doc)")
    parser.add_argument("--size-mm", type=float, default=None, help="radius (circle) or circumradius in mm")
    parser.add_argument("--points", type=int, default=DEFAULT_POINTS, help="number of waypoints")


def waypoints_from_args(args) -> np.ndarray:
    return shape_waypoints(
        args.shape,
        args.tubes,
        z_m=None if args.z_mm is None else args.z_mm * 1e-3,
        center_xy=None if args.center_mm is None else (args.center_mm[0] * 1e-3, args.center_mm[1] * 1e-3),
        size_m=None if args.size_mm is None else args.size_mm * 1e-3,
        n_points=args.points,
    )


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="Print (or publish) one of the paper's trajectories as a nav_msgs/Path.")
    add_shape_arguments(parser)
    parser.add_argument("--format", choices=("yaml", "csv"), default="yaml", help="yaml: nav_msgs/Path for ros2 topic pub; csv: x,y,z in m")
    parser.add_argument("--publish", action="store_true", help="publish the Path once on the 'path' topic (policy_node follows it)")
    args = parser.parse_args(argv)
    try:
        points = waypoints_from_args(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if args.publish:
        from ctr_policy.nodes.graph_client import publish_path

        return publish_path(points)
    if args.format == "csv":
        print("x_m,y_m,z_m")
        for p in points:
            print(f"{p[0]:.6f},{p[1]:.6f},{p[2]:.6f}")
    else:
        print(path_yaml(points))
    return 0


if __name__ == "__main__":
    sys.exit(main())
