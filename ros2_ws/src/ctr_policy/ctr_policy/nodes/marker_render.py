"""Draw what RViz and Foxglove show of a bag (tube / goal / path markers, the tip frame) with matplotlib.

No RViz or Foxglove runs on the development machines, so the pictures of docs/ros_graph.md are
drawn from the same messages they would display, read back from an MCAP bag:

* ``--view rviz``: the 3D scene of ``share/ctr_bringup/rviz/ctr.rviz``: the last ``robot_markers``
  (each tube a line in its own colour, width from its diameter), ``goal_markers`` (goal sphere,
  path line) and the ``ctr_base -> ctr_tip`` frame of ``/tf`` (x red, y green, z blue);
* ``--view foxglove``: the panels of ``share/ctr_bringup/foxglove/ctr_layout.json``: the same 3D
  scene beside the plot of ``tip_pose`` and ``current_goal`` over time.

    python -m ctr_policy.nodes.marker_render --bag walk_output/bag --view rviz --out walk_output/rviz.png
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

TOPICS = ["/robot_markers", "/goal_markers", "/tf", "/tip_pose", "/current_goal"]


def read_scene(bag: str | Path, namespace: str = "") -> dict:
    """The last markers and tip transform of ``bag`` and the time series of tip and goal (m, s).

    ``namespace``: the robot's (``robot1``: its topics ``/robot1/robot_markers``, ...; the tip frame
    is the one whose name ends in ``ctr_tip`` under that robot's base), for one robot of several."""
    from ctr_policy.bags import read_messages

    ns = "/" + namespace.strip("/") if namespace.strip("/") else ""
    names = {f"{ns}{t}" if t != "/tf" else t: t for t in TOPICS}
    scene = {"robot_markers": None, "goal_markers": None, "tip_tf": None, "tip": [], "goal": []}
    base, tips = None, {}
    for recorded, log_ns, msg in read_messages(bag, list(names), allow_truncated=True):
        topic = names[recorded]
        t = log_ns * 1e-9
        if topic == "/robot_markers" and msg.markers:
            base = msg.markers[0].header.frame_id
        if topic == "/robot_markers":
            scene["robot_markers"] = msg
        elif topic == "/goal_markers":
            scene["goal_markers"] = msg
        elif topic == "/tf":
            for tr in msg.transforms:
                if tr.child_frame_id.endswith("ctr_tip"):
                    tips[tr.header.frame_id] = tr
        elif topic == "/tip_pose":
            p = msg.pose.position
            scene["tip"].append((t, p.x, p.y, p.z))
        elif topic == "/current_goal":
            scene["goal"].append((t, msg.point.x, msg.point.y, msg.point.z))
    scene["tip_tf"] = tips.get(base)
    if scene["robot_markers"] is None:
        raise ValueError(f"{bag}: no /robot_markers message (record it with the other topics)")
    return scene


def _quat_matrix(q) -> np.ndarray:
    x, y, z, w = q.x, q.y, q.z, q.w
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def draw_scene(ax, scene: dict) -> None:
    """The 3D markers and tip frame on a matplotlib 3D axis (millimetres)."""
    from visualization_msgs.msg import Marker

    for array in (scene["robot_markers"], scene["goal_markers"]):
        for m in (array.markers if array is not None else []):
            colour = (m.color.r, m.color.g, m.color.b, m.color.a)
            if m.action != Marker.ADD:
                continue
            if m.type == Marker.LINE_STRIP:
                pts = np.array([[p.x, p.y, p.z] for p in m.points]) * 1e3
                width = max(1.0, m.scale.x * 1e3 * 2.5)  # points per mm at this figure size, roughly
                ax.plot(pts[:, 0], pts[:, 1], pts[:, 2], "-", color=colour, linewidth=width,
                        label=m.text or m.ns, solid_capstyle="round")
            elif m.type == Marker.SPHERE:
                p = m.pose.position
                ax.scatter([p.x * 1e3], [p.y * 1e3], [p.z * 1e3], s=max(20.0, m.scale.x * 1e3 * 30), color=colour,
                           label="goal" if m.ns == "goal" else m.ns, depthshade=False)
    tr = scene["tip_tf"]
    if tr is not None:
        origin = np.array([tr.transform.translation.x, tr.transform.translation.y, tr.transform.translation.z]) * 1e3
        rot = _quat_matrix(tr.transform.rotation)
        for axis, colour in zip(range(3), ("red", "green", "blue")):
            end = origin + rot[:, axis] * 10.0
            ax.plot(*zip(origin, end), color=colour, linewidth=2)
    # Equal scale on the three axes (RViz's view is metric): a cube around everything drawn.
    lines = [l.get_data_3d() for l in ax.get_lines()]
    pts = np.concatenate([np.array(d).T for d in lines] + [np.array(c._offsets3d).T for c in ax.collections])
    centre, half = (pts.max(0) + pts.min(0)) / 2, max(float((pts.max(0) - pts.min(0)).max()) / 2, 5.0)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("y (mm)")
    ax.set_zlabel("z (mm)")
    ax.legend(loc="upper left", fontsize=7)


def render(bag: str | Path, out: str | Path, view: str = "rviz", namespace: str = "") -> Path:
    """Write the picture of ``view`` (``rviz`` or ``foxglove``) of ``bag`` to ``out`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = read_scene(bag, namespace)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    if view == "rviz":
        fig = plt.figure(figsize=(6, 6), dpi=110)
        ax = fig.add_subplot(projection="3d")
        draw_scene(ax, scene)
        ax.set_title("RViz view (ctr.rviz): tubes, goal, tip frame")
    elif view == "foxglove":
        fig = plt.figure(figsize=(11, 5), dpi=110)
        ax = fig.add_subplot(1, 2, 1, projection="3d")
        draw_scene(ax, scene)
        ax.set_title("3D panel")
        plot = fig.add_subplot(1, 2, 2)
        tip = np.array(scene["tip"]).reshape(-1, 4)
        goal = np.array(scene["goal"]).reshape(-1, 4)
        t0 = tip[0, 0] if len(tip) else 0.0
        for i, (axis, colour) in enumerate(zip("xyz", ("tab:red", "tab:green", "tab:blue"))):
            if len(tip):
                plot.plot(tip[:, 0] - t0, tip[:, i + 1] * 1e3, "-", color=colour, label=f"tip_pose {axis}")
            if len(goal):
                plot.step(np.r_[goal[:, 0] - t0, tip[-1, 0] - t0 if len(tip) else goal[-1, 0] - t0],
                          np.r_[goal[:, i + 1], goal[-1, i + 1]] * 1e3, "--", where="post", color=colour, label=f"current_goal {axis}")
        plot.set_xlabel("time since the first tip_pose (s)")
        plot.set_ylabel("position (mm)")
        plot.grid(alpha=0.3)
        plot.legend(fontsize=7)
        plot.set_title("Plot panel: tip vs goal")
    else:
        raise ValueError(f"view: 'rviz' or 'foxglove', got {view!r}")
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--bag", required=True, help="bag folder or .mcap file with robot_markers (and goal_markers, tf, tip_pose, current_goal)")
    parser.add_argument("--view", default="rviz", choices=("rviz", "foxglove"), help="which tool's picture")
    parser.add_argument("--out", required=True, help="PNG to write")
    parser.add_argument("--namespace", default="", help="the robot's namespace where the bag holds several (robot1)")
    args = parser.parse_args(argv)
    try:
        print(f"wrote {render(args.bag, args.out, args.view, args.namespace)}")
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
