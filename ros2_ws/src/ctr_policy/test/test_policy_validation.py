"""policy_validation: policy files with non-finite weights, request limits, paths, the vectorised
workspace query (ROS-free except the Path message type)."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
import torch
from hypothesis import given, settings
from hypothesis import strategies as st

from ctr_policy.deploy import policy_validation as pv
from ctr_policy.deploy.policy_io import PolicyFileError, load_policy, save_policy
from ctr_policy.control.controller import check_goal
from ctr_policy.control.workspace import Workspace, workspace_for
from ctr_policy.testing.policy_factories import small_policy_payload


def test_a_good_policy_file_loads(tmp_path):
    save_policy(small_policy_payload(), tmp_path / "ok.pt")
    policy = load_policy(tmp_path / "ok.pt")
    assert np.all(np.isfinite(policy.act(np.zeros((1, 12)), np.zeros((1, 3)))))


@pytest.mark.parametrize("where,bad,expected", [
    (("actor", "body.0.weight"), math.nan, "actor['body.0.weight']: 1 of"),
    (("actor", "body.2.bias"), math.inf, "actor['body.2.bias']"),
    (("features", "obs", "mean"), math.nan, "features['obs']['mean']"),
    (("features", "goal", "std"), 0.0, "features['goal']['std']: a normaliser standard deviation must be > 0"),
    (("features", "delta", "std"), -math.inf, "features['delta']['std']"),
])
def test_policy_files_with_non_finite_weights_or_normaliser_are_refused(tmp_path, where, bad, expected):
    payload = small_policy_payload()
    tensor = payload
    for key in where:
        tensor = tensor[key]
    tensor.view(-1)[0] = bad
    torch.save(payload, tmp_path / "bad.pt")  # written as a hostile file would be: save_policy refuses non-finite tensors
    with pytest.raises(PolicyFileError, match=expected.replace("[", r"\[").replace("]", r"\]")):
        load_policy(tmp_path / "bad.pt")


def test_request_tolerance_and_timeout_limits():
    assert pv.tolerance_problem(0.0) is None  # 0 = the node's default
    assert pv.tolerance_problem(0.001) is None and pv.tolerance_problem(pv.MAX_TOLERANCE_M) is None
    for bad in (0.5, -0.001, math.nan, math.inf, 1e-9):
        assert "tolerance_m" in pv.tolerance_problem(bad)
    assert pv.timeout_problem(0.0, 10.0) is None and pv.timeout_problem(5.0, 10.0) is None
    for bad in (-1.0, math.nan, math.inf, 11.0):
        assert "timeout_s" in pv.timeout_problem(bad, 10.0)


def test_short_repr_cuts_long_sender_strings():
    text = pv.short_repr("x" * 10_000)
    assert len(text) < 120 and "10000 characters" in text
    assert pv.short_repr("world") == "'world'"


@pytest.fixture(scope="module")
def workspace():
    return workspace_for("paper3")


def _brute_force_nearest_m(workspace, points):
    """The rule of Workspace.nearest_distance_m written out over every sample, for one point at a
    time (the per-point loop the vectorised query replaced): the nearest sample among those whose
    voxel is within one voxel of the point's on every axis, inf when there is none."""
    cells = np.floor(workspace.tips_m / workspace.margin_m)
    out = np.full(len(points), np.inf)
    for i, p in enumerate(points):
        if not np.all(np.isfinite(p)):
            continue
        near = np.all(np.abs(cells - np.floor(p / workspace.margin_m)) <= 1, axis=1)
        if near.any():
            out[i] = float(np.min(np.linalg.norm(workspace.tips_m[near] - p, axis=1)))
    return out


@settings(max_examples=25, deadline=None)
@given(st.lists(st.tuples(*[st.floats(-0.2, 0.2, allow_nan=False)] * 3), min_size=1, max_size=40),
       st.sampled_from([0.005, 0.003]))
def test_vectorised_workspace_query_equals_the_per_point_rule(workspace, points, margin_m):
    """Same distances bit for bit (so the same accept/reject decisions and refusal texts) and the
    same first point outside as the rule evaluated point by point."""
    ws = workspace if margin_m == workspace.margin_m else Workspace("paper3", margin_m=margin_m)
    points = np.asarray(points)
    points[::3] = ws.tips_m[: len(points[::3])] + 0.001  # some inside, some outside
    points[1::7] = (math.nan, 0.0, 0.0)  # not finite: no sample near
    expected = _brute_force_nearest_m(ws, points)
    np.testing.assert_array_equal(ws.nearest_distance_m(points), expected)
    np.testing.assert_array_equal(ws.contains(points), expected <= ws.margin_m)
    outside = np.flatnonzero(~(expected <= ws.margin_m))
    index, distance = ws.first_outside(points)
    assert index == (int(outside[0]) if outside.size else None)
    if index is not None:
        assert distance == expected[index]
    message = check_goal(points[0], "ctr_base", ws).message
    if expected[0] <= ws.margin_m:
        assert message == ""
    else:
        where = f"{expected[0] * 1e3:.2f} mm" if expected[0] < 1.0 else "more than one margin"
        assert f"is outside the workspace: {where} from the nearest reachable tip" in message


def test_the_workspace_keeps_its_index_per_margin(workspace):
    ws = Workspace("paper2", samples=2_000)
    index = ws.index
    assert ws.index is index  # built once, kept
    ws.set_margin(0.003)
    assert ws.index is not index and ws.index.margin_m == 0.003
    far = np.array([[1e300, 0.0, 0.0], [0.0, -1e7, 0.0]])  # voxels without a key: no sample near
    assert np.isinf(ws.nearest_distance_m(far)).all() and ws.first_outside(far) == (0, math.inf)


def test_goals_and_paths_accept_the_same_frames():
    from ctr_sim.core import frames

    assert frames.ACCEPTED_FRAMES == ("ctr_base", "")
    assert frames.is_base_frame("ctr_base") and frames.is_base_frame("") and not frames.is_base_frame("robot1/ctr_base")
    assert frames.is_base_frame("robot1/ctr_base", prefixed=True) and not frames.is_base_frame("map", prefixed=True)
    assert check_goal((0.0, 0.0, 0.1), "map").message == "goal.header.frame_id: must be 'ctr_base' (or empty), got 'map'"


def _path(points, frame="ctr_base"):
    from ctr_sim.ros_common.ros_conversions import path_msg

    return path_msg(None, points, frame_id=frame) if len(points) else _empty_path(frame)


def _empty_path(frame):
    from nav_msgs.msg import Path

    msg = Path()
    msg.header.frame_id = frame
    return msg


def test_path_checks_name_the_pose_and_field(workspace):
    good = workspace.tips_m[:5]
    points, message = pv.path_points(_path(good), workspace)
    assert message == "" and points.shape == (5, 3)
    bad = good.copy()
    bad[3, 1] = math.nan
    assert pv.path_points(_path(bad), workspace)[1] == "path.poses[3].pose.position.y: must be finite, got nan"  # a float, not np.float64(nan)
    far = good.copy()
    far[2] = (0.0, 0.0, 0.4)
    assert pv.path_points(_path(far), workspace)[1].startswith("path.poses[2].pose.position: (0.0000, 0.0000, 0.4000) m is outside")
    assert "header.frame_id: must be" in pv.path_points(_path(good, frame="w" * 5000), workspace)[1]
    assert len(pv.path_points(_path(good, frame="w" * 5000), workspace)[1]) < 200  # not echoed in full
    assert pv.path_points(_empty_path("ctr_base"), workspace)[1] == "path.poses: the path has no waypoints"
    from std_msgs.msg import Header

    msg = _path(good)
    msg.poses[1].header = Header(frame_id="map")
    assert pv.path_points(msg, workspace)[1].startswith("path.poses[1].header.frame_id")


def test_a_path_over_the_pose_limit_is_refused_and_one_at_the_limit_is_checked_fast(workspace):
    rng = np.random.default_rng(1)
    points = workspace.tips_m[rng.integers(0, len(workspace.tips_m), pv.MAX_PATH_POSES)]
    msg = _path(points)
    started = time.perf_counter()
    checked, message = pv.path_points(msg, workspace)
    elapsed = time.perf_counter() - started
    assert message == "" and checked.shape == (pv.MAX_PATH_POSES, 3)
    assert elapsed < 5.0  # one batched pass (the per-pose loop took about 1 ms a pose: 10 s here)
    msg.poses.append(msg.poses[0])
    assert "more than the limit of 10000" in pv.path_points(msg, workspace)[1]


@pytest.mark.parametrize("rotation,extension,tip,field", [
    ([0.0, 0.0], [0.0, 0.0, 0.0], (0.0, 0.0, 0.1), "robot_state.rotation_rad: 2 values, expected 3"),
    ([0.0, 0.0, 0.0], [], (0.0, 0.0, 0.1), "robot_state.extension_m: 0 values, expected 3"),
    ([0.0, math.nan, 0.0], [0.0, 0.0, 0.0], (0.0, 0.0, 0.1), "robot_state.rotation_rad[1]: must be finite"),
    ([0.0, 0.0, 0.0], [0.0, 0.0, -math.inf], (0.0, 0.0, 0.1), "robot_state.extension_m[2]: must be finite"),
    ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], (0.0, math.nan, 0.1), "robot_state.tip.position[1]: must be finite"),
])
def test_robot_state_problems_name_the_field(rotation, extension, tip, field):
    assert field in pv.robot_state_problem(rotation, extension, tip, 3)
    assert pv.robot_state_problem([0.1, -0.2, 3.0], [-0.01, -0.02, -0.03], (0.01, 0.0, 0.1), 3) is None
