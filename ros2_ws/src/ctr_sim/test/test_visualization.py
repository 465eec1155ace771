"""TF and marker geometry of ctr_sim.ros_common.visualization: the tip frame is the kinematics' (Eqs. 10, 11)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ctr_sim.core import kinematics
from ctr_sim.core.tubes import paper_tubes
from ctr_sim.ros_common import visualization as vis


@pytest.mark.parametrize("n", [2, 3, 4])
def test_tip_transform_is_a_rigid_transform_at_the_tip_of_eq_11(n):
    tubes = paper_tubes(n)
    rng = np.random.default_rng(n)
    for _ in range(5):
        rotation, extension = kinematics.sample_joints(tubes, rng)
        t = vis.tip_transform(tubes, rotation, extension)
        np.testing.assert_allclose(t[:3, 3], kinematics.tip_positions(tubes, rotation[None], extension[None])[0], atol=1e-12)
        np.testing.assert_allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-12)
        assert np.linalg.det(t[:3, :3]) == pytest.approx(1.0)
        # z of the tip frame is the backbone tangent at the tip.
        points = kinematics.backbone_points(tubes, rotation, extension, points_per_section=300)
        tangent = points[-1] - points[-2]
        assert np.dot(t[:3, 2], tangent / np.linalg.norm(tangent)) == pytest.approx(1.0, abs=1e-4)


def test_straight_robot_has_the_identity_orientation_and_a_bent_one_does_not():
    tubes = paper_tubes(2)
    straight = vis.tip_transform(tubes, np.zeros(2), np.array([-0.15, -0.10]))  # fully retracted: no arc
    assert vis.quaternion_xyzw(straight) == pytest.approx((0.0, 0.0, 0.0, 1.0))
    bent = vis.tip_transform(tubes, np.zeros(2), np.array([-0.05, -0.05]))
    assert abs(vis.quaternion_xyzw(bent)[3]) < 0.99


def test_quaternion_round_trip_against_a_known_rotation():
    for rpy in [(0.3, -0.2, 1.0), (math.pi, 0.0, 0.0), (0.0, math.pi / 2, 0.0), (0.1, 2.9, -2.5)]:
        m = vis.rpy_matrix((0, 0, 0), rpy)
        x, y, z, w = vis.quaternion_xyzw(m)
        r = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                      [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                      [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])
        np.testing.assert_allclose(r, m[:3, :3], atol=1e-12)


def test_each_tube_polyline_ends_at_that_tube_tip():
    tubes = paper_tubes(3)
    rotation, extension = np.array([0.2, -1.0, 2.0]), np.array([-0.05, -0.03, -0.02])
    lines = vis.tube_polylines_m(tubes, rotation, extension)
    assert [len(l) for l in lines] == [31, 21, 11]  # innermost longest
    np.testing.assert_allclose(lines[0][-1], kinematics.tip_positions(tubes, rotation[None], extension[None])[0], atol=1e-12)
    # The outermost tube ends where its section ends: a point of every inner tube.
    np.testing.assert_allclose(lines[1][: len(lines[2])], lines[2])


def test_markers_updated_in_place_equal_a_fresh_array():
    from builtin_interfaces.msg import Time

    tubes = paper_tubes(3)
    rng = np.random.default_rng(3)
    (rotation_a, extension_a), (rotation_b, extension_b) = kinematics.sample_joints(tubes, rng), kinematics.sample_joints(tubes, rng)
    array = vis.tube_markers(Time(sec=1), tubes, rotation_a, extension_a)
    kept = [id(m) for m in array.markers]
    vis.set_tube_marker_points(array, Time(sec=2, nanosec=5), vis.tube_polylines_m(tubes, rotation_b, extension_b))
    fresh = vis.tube_markers(Time(sec=2, nanosec=5), tubes, rotation_b, extension_b)
    assert [id(m) for m in array.markers] == kept  # the same messages, updated
    assert array == fresh  # every field: points, tip sphere, stamps, colours, widths


def test_path_updated_in_place_equals_a_fresh_path():
    from builtin_interfaces.msg import Time

    from ctr_sim.ros_common.ros_conversions import path_msg, set_path_points

    tubes = paper_tubes(2)
    rng = np.random.default_rng(4)
    points_a = kinematics.backbone_points(tubes, *kinematics.sample_joints(tubes, rng))
    points_b = kinematics.backbone_points(tubes, *kinematics.sample_joints(tubes, rng))
    msg = path_msg(Time(sec=1), points_a)
    poses = [id(p) for p in msg.poses]
    assert set_path_points(msg, Time(sec=3), points_b) is msg
    assert [id(p) for p in msg.poses] == poses and msg == path_msg(Time(sec=3), points_b)
    assert all(p.header.stamp == Time(sec=3) for p in msg.poses)
    longer = np.vstack([points_b, points_b[-1:]])  # another length: rebuilt
    assert set_path_points(msg, Time(sec=4), longer) == path_msg(Time(sec=4), longer)


def test_display_diameters_grow_outwards():
    d = vis.tube_diameters_m(paper_tubes(4))
    assert all(b > a for a, b in zip(d, d[1:]))


def test_base_parameters_are_checked_with_the_field_named():
    assert vis.vis_parameter_problem("base_xyz_m", [0.0, 0.0]).startswith("base_xyz_m:")
    assert vis.vis_parameter_problem("base_rpy_rad", [0.0, float("nan"), 0.0]).startswith("base_rpy_rad:")
    assert vis.vis_parameter_problem("base_xyz_m", [0.1, 0.0, 0.2]) is None


def test_tube_file_diameters_are_drawn_and_do_not_change_the_kinematics(tmp_path):
    from ctr_sim.core.tubes import load_tubes_yaml

    path = tmp_path / "with_diameters.yaml"
    path.write_text(
        "tubes:\n"
        "  - {length_m: 0.15, curvature_per_m: 16.0, outer_diameter_m: 0.0012}\n"
        "  - {length_m: 0.10, curvature_per_m: 9.0, outer_diameter_m: 0.0018}\n"
    )
    tubes = load_tubes_yaml(path)
    assert vis.tube_diameters_m(tubes) == [0.0012, 0.0018]
    markers = vis.tube_markers(None, tubes, np.zeros(2), np.array([-0.05, -0.03]))
    assert [m.scale.x for m in markers.markers if m.ns == "tubes"] == [0.0012, 0.0018]
    # display-only: the same robot as Table 1's, so a paper2 policy may drive it
    assert tubes.kinematic_dict() == paper_tubes(2).kinematic_dict()
    assert tubes.to_dict() != paper_tubes(2).to_dict()
    assert "outer_diameter_m" not in tubes.without_mechanics().to_dict()["tubes"][0]  # geometry-only files stay byte-identical


@pytest.mark.parametrize("diameters, field", [
    ((-0.001, 0.002), "tubes[0].outer_diameter_m"),
    ((0.002, 0.0015), "tubes[1].outer_diameter_m"),
    ((float("nan"), 0.002), "tubes[0].outer_diameter_m"),
])
def test_bad_diameters_are_refused_naming_the_field(diameters, field):
    from ctr_sim.core.tubes import TubeSetError, tubes_from_dict

    data = {"tubes": [{"length_m": 0.15, "curvature_per_m": 16.0, "outer_diameter_m": diameters[0]},
                      {"length_m": 0.10, "curvature_per_m": 9.0, "outer_diameter_m": diameters[1]}]}
    with pytest.raises(TubeSetError, match=field.replace("[", r"\[").replace("]", r"\]")):
        tubes_from_dict(data)
