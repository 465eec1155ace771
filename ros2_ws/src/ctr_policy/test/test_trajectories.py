"""The paper's trajectories, the workspace they are checked against, the plot and the offline tracker."""

import numpy as np
import pytest
import yaml

from ctr_policy.control.trajectories import (
    SHAPES,
    circle,
    main,
    paper_plane_z_m,
    path_yaml,
    plot_tracking,
    shape_waypoints,
    square,
    tracking_stats_mm,
    triangle,
)
from ctr_policy.control.workspace import Workspace


@pytest.fixture(scope="module")
def workspaces():
    return {n: Workspace(f"paper{n}", samples=100_000, margin_m=0.006) for n in (2, 3, 4)}


@pytest.mark.parametrize("n", [2, 3, 4])
@pytest.mark.parametrize("shape", SHAPES)
def test_default_shapes_lie_on_the_paper_plane_inside_the_workspace(workspaces, n, shape):
    points = shape_waypoints(shape, f"paper{n}", n_points=60, workspace=workspaces[n])
    assert points.shape == (60, 3)
    np.testing.assert_allclose(points[:, 2], paper_plane_z_m(n))
    assert paper_plane_z_m(n) == (0.100 if n == 2 else 0.125)
    assert workspaces[n].contains(points).all()
    spacing = np.linalg.norm(np.diff(np.vstack([points, points[:1]]), axis=0), axis=1)
    assert spacing.max() < 1.6 * spacing.mean()  # evenly spread along the outline


def test_shapes_have_the_requested_geometry():
    c = circle((0.01, 0.02), 0.03, 0.1, 40)
    np.testing.assert_allclose(np.hypot(c[:, 0] - 0.01, c[:, 1] - 0.02), 0.03)
    s = square((0.0, 0.0), 0.02, 0.1, 40)
    assert np.abs(s[:, :2]).max() == pytest.approx(0.02 / np.sqrt(2))  # corners on the circumradius
    t = triangle((0.0, 0.0), 0.02, 0.1, 30)
    np.testing.assert_allclose(t[0, :2], [0.0, 0.02], atol=1e-12)  # starts at the top vertex


def test_a_shape_outside_the_workspace_is_refused(workspaces):
    with pytest.raises(ValueError, match="outside the workspace"):
        shape_waypoints("circle", "paper2", z_m=0.1, size_m=0.12, workspace=workspaces[2])
    with pytest.raises(ValueError, match="shape"):
        shape_waypoints("hexagon", "paper2", workspace=workspaces[2])


def test_path_yaml_is_a_nav_msgs_path_for_ros2_topic_pub():
    data = yaml.safe_load(path_yaml(circle((0, 0), 0.02, 0.1, 5)))
    assert data["header"]["frame_id"] == "ctr_base" and len(data["poses"]) == 5
    assert data["poses"][0]["pose"]["position"] == {"x": 0.02, "y": 0.0, "z": 0.1}


def test_cli_prints_csv(capsys):
    assert main(["square", "--tubes", "paper2", "--points", "8", "--format", "csv"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert lines[0] == "x_m,y_m,z_m" and len(lines) == 9


def test_stats_and_plot(tmp_path):
    stats = tracking_stats_mm([0.001, 0.002, 0.003])
    assert stats["mean_mm"] == pytest.approx(2.0) and stats["max_mm"] == pytest.approx(3.0) and stats["waypoints"] == 3
    target = circle((0, 0), 0.02, 0.1, 30)
    png = plot_tracking(target, target + 0.0005, tmp_path / "fig.png", "test")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_offline_tracker_follows_with_a_jacobian_policy():
    """A stand-in policy stepping along the numerical Jacobian drives the schedule end to end."""
    from ctr_policy.testing.policy_factories import JacobianPolicy

    from ctr_policy.evaluation.track_shapes import track_offline
    from ctr_sim.core.kinematics import paper_tubes

    waypoints = circle((0.0, 0.0), 0.05, 0.1, 12)
    follower, tips = track_offline(JacobianPolicy(paper_tubes(2)), paper_tubes(2), waypoints, tolerance_m=1e-3, steps_per_waypoint=20)
    assert follower.done and len(follower.errors_m) == 12 and len(tips) > 12
    assert max(follower.errors_m) < 1e-3, follower.errors_m
    from ctr_policy.evaluation.track_shapes import path_metrics_mm

    strict = path_metrics_mm(follower, tips, waypoints, tolerance_m=1e-5, settle_steps=0)
    errors = np.asarray(follower.errors_m)
    assert strict["within_1mm"] == 12 and strict["reached"] == int(np.sum(errors <= 1e-5)) < 12
