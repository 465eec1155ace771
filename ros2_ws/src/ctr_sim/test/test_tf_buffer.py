"""ctr_sim.ros_common.tf_buffer: lookups through a frame tree at a stamp, with tf2's refusals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ctr_sim.ros_common.tf_buffer import TransformBuffer, TransformError, quaternion_matrix
from ctr_sim.ros_common.visualization import quaternion_xyzw, rpy_matrix


def _two_robots() -> TransformBuffer:
    buf = TransformBuffer()
    for name, xyz, yaw in (("robot1", (0.1, 0.0, 0.0), 0.0), ("robot2", (-0.1, 0.0, 0.0), math.pi / 2)):
        m = rpy_matrix(xyz, (0.0, 0.0, yaw))
        buf.set_transform("world", f"{name}/ctr_base", 0.0, m[:3, 3], quaternion_xyzw(m), static=True)
    return buf


def test_static_chain_maps_world_points_into_each_base():
    buf = _two_robots()
    np.testing.assert_allclose(buf.transform_points("robot1/ctr_base", "world", [0.12, 0.0, 0.1], 123.0), [0.02, 0.0, 0.1], atol=1e-12)
    # robot2 is turned by 90 deg about z: world +y is its -x ... world (-0.1, 0.02) is its (0.02, 0) rotated
    np.testing.assert_allclose(buf.transform_points("robot2/ctr_base", "world", [-0.1, 0.02, 0.1]), [0.02, 0.0, 0.1], atol=1e-12)
    # between the two robots through world, and back
    m = buf.lookup("robot1/ctr_base", "robot2/ctr_base")
    np.testing.assert_allclose(m @ np.linalg.inv(m), np.eye(4), atol=1e-12)
    np.testing.assert_allclose(buf.transform_points("robot1/ctr_base", "robot2/ctr_base", [0, 0, 0]), [-0.2, 0, 0], atol=1e-12)


def test_dynamic_edge_is_interpolated_at_the_stamp_and_refused_outside():
    buf = _two_robots()
    buf.set_transform("robot1/ctr_base", "robot1/ctr_tip", 10.0, (0.0, 0.0, 0.1), (0, 0, 0, 1))
    buf.set_transform("robot1/ctr_base", "robot1/ctr_tip", 11.0, (0.0, 0.0, 0.2), (0, 0, math.sin(math.pi / 4), math.cos(math.pi / 4)))
    mid = buf.lookup("robot1/ctr_base", "robot1/ctr_tip", 10.5)
    np.testing.assert_allclose(mid[:3, 3], [0, 0, 0.15], atol=1e-12)
    np.testing.assert_allclose(mid[:3, :3], quaternion_matrix((0, 0, math.sin(math.pi / 8), math.cos(math.pi / 8))), atol=1e-12)
    np.testing.assert_allclose(buf.lookup("world", "robot1/ctr_tip", 0.0)[:3, 3], [0.1, 0.0, 0.2], atol=1e-12)  # 0: latest
    with pytest.raises(TransformError, match="extrapolation into the future.*robot1/ctr_base -> robot1/ctr_tip"):
        buf.lookup("world", "robot1/ctr_tip", 12.0)
    with pytest.raises(TransformError, match="extrapolation into the past"):
        buf.lookup("world", "robot1/ctr_tip", 9.0)


def test_unknown_and_unconnected_frames_are_named():
    buf = _two_robots()
    with pytest.raises(TransformError, match=r"frame 'map' is unknown \(frames heard: robot1/ctr_base, robot2/ctr_base, world\)"):
        buf.lookup("robot1/ctr_base", "map")
    buf.set_transform("odom", "base_link", 0.0, (0, 0, 0), (0, 0, 0, 1), static=True)
    with pytest.raises(TransformError, match="not connected"):
        buf.lookup("robot1/ctr_base", "base_link")


def test_cache_drops_old_samples_and_bad_input_is_refused():
    buf = TransformBuffer(cache_s=1.0)
    for t in np.arange(0.0, 5.0, 0.1):
        buf.set_transform("a", "b", float(t), (t, 0, 0), (0, 0, 0, 1))
    with pytest.raises(TransformError, match="past"):
        buf.lookup("a", "b", 2.0)
    np.testing.assert_allclose(buf.lookup("a", "b", 4.25)[0, 3], 4.25, atol=1e-9)
    with pytest.raises(ValueError, match="non-finite"):
        buf.set_transform("a", "b", 6.0, (math.nan, 0, 0), (0, 0, 0, 1))
    with pytest.raises(ValueError, match="zero quaternion"):
        buf.set_transform("a", "b", 6.0, (0, 0, 0), (0, 0, 0, 0))


def test_huge_or_many_frame_names_are_not_echoed_in_full():
    buf = _two_robots()
    for i in range(40):
        buf.set_transform("world", f"camera_{i}", 0.0, (0, 0, 0), (0, 0, 0, 1), static=True)
    with pytest.raises(TransformError) as info:
        buf.lookup("robot1/ctr_base", "x" * 10_000)
    text = str(info.value)
    assert len(text) < 600 and "(10000 characters)" in text and "more)" in text
