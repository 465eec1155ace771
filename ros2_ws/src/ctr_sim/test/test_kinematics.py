"""Dominant-stiffness kinematics: closed forms, the independent reference, and the joint constraints."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from ctr_sim.core import kinematics
from ctr_sim.core.kinematics import Tube, TubeSet, TubeSetError
from ctr_sim.core.kinematics_reference import tip_frame_one, tip_positions_loop

CONFIG = Path(__file__).resolve().parents[1] / "config"
STRAIGHT_PARTS = TubeSet(
    (
        Tube(length_m=0.20, curvature_per_m=12.0, straight_length_m=0.12),
        Tube(length_m=0.14, curvature_per_m=0.0, straight_length_m=0.14),
        Tube(length_m=0.09, curvature_per_m=5.0, straight_length_m=0.03),
    )
)


def arc_tip(alpha, kappa, length):
    """Tip of one constant-curvature arc from the origin, bent in the plane at alpha."""
    r = (1.0 - math.cos(kappa * length)) / kappa
    return np.array([r * math.cos(alpha), r * math.sin(alpha), math.sin(kappa * length) / kappa])


# --- closed forms -------------------------------------------------------------------------------
@pytest.mark.parametrize("alpha", [0.0, 0.7, -2.1, math.pi])
@pytest.mark.parametrize("kappa,length", [(16.0, 0.15), (4.0, 0.07), (30.0, 0.2)])
def test_one_fully_extended_tube_is_the_closed_form_arc(alpha, kappa, length):
    tubes = TubeSet((Tube(length_m=length, curvature_per_m=kappa),))
    tip = kinematics.tip_positions(tubes, np.array([alpha]), np.array([0.0]))
    np.testing.assert_allclose(tip, arc_tip(alpha, kappa, length), atol=1e-14)


@pytest.mark.parametrize("beta", [0.0, -0.03, -0.1])
def test_straight_tube_tip_is_on_the_insertion_axis(beta):
    tubes = TubeSet((Tube(length_m=0.1, curvature_per_m=0.0),))
    tip = kinematics.tip_positions(tubes, np.array([1.3]), np.array([beta]))
    np.testing.assert_allclose(tip, [0.0, 0.0, 0.1 + beta], atol=1e-15)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_all_tubes_retracted_puts_the_tip_at_the_origin(n):
    tubes = kinematics.paper_tubes(n)
    beta = -np.asarray(tubes.lengths_m)
    alpha = np.linspace(-3.0, 3.0, n)
    assert kinematics.extensions_feasible(tubes, beta)
    np.testing.assert_allclose(kinematics.tip_positions(tubes, alpha, beta), 0.0, atol=1e-15)


@pytest.mark.parametrize("beta", [(0.0, 0.0), (-0.02, -0.01), (-0.06, -0.03)])
def test_two_tubes_with_equal_curvature_and_rotation_form_one_arc(beta):
    tubes = TubeSet((Tube(length_m=0.15, curvature_per_m=10.0), Tube(length_m=0.10, curvature_per_m=10.0)))
    alpha = 0.4
    tip = kinematics.tip_positions(tubes, np.array([alpha, alpha]), np.array(beta))
    np.testing.assert_allclose(tip, arc_tip(alpha, 10.0, 0.15 + beta[0]), atol=1e-14)


def test_straight_part_then_arc():
    tubes = TubeSet((Tube(length_m=0.1, curvature_per_m=10.0, straight_length_m=0.04),))
    alpha = -0.8
    tip = kinematics.tip_positions(tubes, np.array([alpha]), np.array([0.0]))
    np.testing.assert_allclose(tip, arc_tip(alpha, 10.0, 0.06) + [0.0, 0.0, 0.04], atol=1e-14)
    # Retracted by 5 cm: the straight part lies behind the base plate, only 5 cm of arc shows.
    tip = kinematics.tip_positions(tubes, np.array([alpha]), np.array([-0.05]))
    np.testing.assert_allclose(tip, arc_tip(alpha, 10.0, 0.05), atol=1e-14)


# --- against the independent per-sample reference ------------------------------------------------
@pytest.mark.parametrize("tubes", [kinematics.paper_tubes(2), kinematics.paper_tubes(3), kinematics.paper_tubes(4), STRAIGHT_PARTS],
                         ids=["paper2", "paper3", "paper4", "straight_parts"])
def test_batched_tips_match_the_reference(tubes):
    rng = np.random.default_rng(1234)
    alpha, beta = kinematics.sample_joints(tubes, rng, 500)
    expected = tip_positions_loop(tubes, alpha, beta)
    got64 = kinematics.tip_positions(tubes, alpha, beta)
    assert got64.dtype == np.float64 and got64.shape == (500, 3)
    np.testing.assert_allclose(got64, expected, rtol=0, atol=1e-12)
    got32 = kinematics.tip_positions(tubes, alpha.astype(np.float32), beta.astype(np.float32))
    assert got32.dtype == np.float32
    np.testing.assert_allclose(got32, expected, rtol=0, atol=1e-6)
    assert np.ptp(expected, axis=0).min() > 1e-3, "samples should span the workspace"


@pytest.mark.parametrize("tubes", [kinematics.paper_tubes(2), kinematics.paper_tubes(3), kinematics.paper_tubes(4), STRAIGHT_PARTS],
                         ids=["paper2", "paper3", "paper4", "straight_parts"])
def test_scalar_tip_frame_matches_the_reference_frame_and_the_batched_tips(tubes):
    alpha, beta = kinematics.sample_joints(tubes, np.random.default_rng(99), 300)
    batched = kinematics.tip_positions(tubes, alpha, beta)
    for a, b, tip in zip(alpha, beta, batched):
        frame = kinematics.tip_frame(tubes, a, b)
        np.testing.assert_allclose(frame, tip_frame_one(tubes, a, b), rtol=0, atol=1e-12)
        np.testing.assert_allclose(frame[:3, 3], tip, rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"alpha, beta: expected shape \(%d,\)" % tubes.n_tubes):
        kinematics.tip_frame(tubes, alpha[0, :-1], beta[0])


def test_batch_shape_is_kept_and_chunks_agree():
    tubes = kinematics.paper_tubes(3)
    alpha, beta = kinematics.sample_joints(tubes, np.random.default_rng(5), (3, 3000))  # crosses a chunk border
    tips = kinematics.tip_positions(tubes, alpha, beta)
    assert tips.shape == (3, 3000, 3)
    np.testing.assert_allclose(tips.reshape(-1, 3), tip_positions_loop(tubes, alpha, beta), atol=1e-12)


@pytest.mark.parametrize("tubes", [kinematics.paper_tubes(3), STRAIGHT_PARTS], ids=["paper3", "straight_parts"])
def test_backbone_ends_at_the_tip_and_starts_at_the_base(tubes):
    alpha, beta = kinematics.sample_joints(tubes, np.random.default_rng(7), 50)
    points = kinematics.backbone_points(tubes, alpha, beta, points_per_section=8)
    assert points.shape == (50, 1 + tubes.n_tubes * 8, 3)
    np.testing.assert_allclose(points[:, 0], 0.0, atol=0)
    np.testing.assert_allclose(points[:, -1], kinematics.tip_positions(tubes, alpha, beta), atol=1e-12)
    # consecutive backbone points are never farther apart than the longest section piece
    steps = np.linalg.norm(np.diff(points, axis=1), axis=-1)
    assert steps.max() <= max(tubes.lengths_m) / 8 + 1e-12


def _backbone_reference(tubes, alpha, beta, points_per_section):
    """Backbone points of one configuration from kinematics_reference's 4x4 transforms, one product per point."""
    from ctr_sim.core.kinematics_reference import arc_transform, straight_transform

    n = tubes.n_tubes
    tip_s = [tubes.tubes[i].length_m + float(beta[i]) for i in range(n)]
    frame, points = np.eye(4), [np.zeros(3)]
    for k in range(n - 1, -1, -1):
        start = tip_s[k + 1] if k + 1 < n else 0.0
        length = max(tip_s[k] - start, 0.0)
        straight = min(max(float(beta[k]) + tubes.tubes[k].straight_length_m - start, 0.0), length)
        for j in range(1, points_per_section + 1):
            s = length * j / points_per_section
            s_straight = min(s, straight)
            local = straight_transform(s_straight) @ arc_transform(float(alpha[k]), tubes.tubes[k].curvature_per_m, s - s_straight)
            points.append((frame @ local)[:3, 3])
        frame = frame @ straight_transform(straight) @ arc_transform(float(alpha[k]), tubes.tubes[k].curvature_per_m, length - straight)
    return np.array(points)


@pytest.mark.parametrize("n", [2, 3, 4])
def test_backbone_points_match_the_per_point_reference(n):
    """The batched backbone (all points of a section in one evaluation) against one reference product per point."""
    tubes = kinematics.paper_tubes(n)
    alpha, beta = kinematics.sample_joints(tubes, np.random.default_rng(40 + n), 20)
    for points_per_section in (1, 3, 10):
        batched = kinematics.backbone_points(tubes, alpha, beta, points_per_section=points_per_section)
        for i in range(len(alpha)):
            reference = _backbone_reference(tubes, alpha[i], beta[i], points_per_section)
            np.testing.assert_allclose(batched[i], reference, rtol=0, atol=1e-12)
            # one robot without a batch axis gives the same points
            np.testing.assert_allclose(kinematics.backbone_points(tubes, alpha[i], beta[i], points_per_section), batched[i], rtol=0, atol=1e-15)


def test_wrong_joint_shape_names_the_argument():
    tubes = kinematics.paper_tubes(3)
    with pytest.raises(ValueError, match="alpha"):
        kinematics.tip_positions(tubes, np.zeros(2), np.zeros(3))
    with pytest.raises(ValueError, match="beta"):
        kinematics.tip_positions(tubes, np.zeros(3), np.zeros(4))


# --- joint constraints (Eqs. 4 and 5) -------------------------------------------------------------
TUBE_SETS = {n: kinematics.paper_tubes(n) for n in (2, 3, 4)}
TUBE_SETS["straight_parts"] = STRAIGHT_PARTS


@st.composite
def tubes_and_betas(draw, feasible_only=False):
    key = draw(st.sampled_from(sorted(TUBE_SETS, key=str)))
    tubes = TUBE_SETS[key]
    rows = draw(st.integers(1, 6))
    beta = draw(hnp.arrays(np.float64, (rows, tubes.n_tubes), elements=st.floats(-0.4, 0.2, allow_nan=False)))
    if feasible_only:
        beta = kinematics.project_extensions(tubes, beta)
    return tubes, beta


@settings(max_examples=200, deadline=None)
@given(tubes_and_betas())
def test_projection_output_is_feasible_and_keeps_the_shape(case):
    tubes, beta = case
    projected = kinematics.project_extensions(tubes, beta)
    assert projected.shape == beta.shape
    assert kinematics.extensions_feasible(tubes, projected).all()


@settings(max_examples=200, deadline=None)
@given(tubes_and_betas())
def test_projection_is_idempotent(case):
    tubes, beta = case
    once = kinematics.project_extensions(tubes, beta)
    np.testing.assert_array_equal(kinematics.project_extensions(tubes, once), once)


@settings(max_examples=200, deadline=None)
@given(st.sampled_from(sorted(TUBE_SETS, key=str)), st.integers(0, 2**32 - 1))
def test_projection_is_the_identity_on_feasible_input(key, seed):
    tubes = TUBE_SETS[key]
    _, beta = kinematics.sample_joints(tubes, np.random.default_rng(seed), 20)
    np.testing.assert_array_equal(kinematics.project_extensions(tubes, beta), beta)


def test_projection_moves_infeasible_input_and_rejects_a_wrong_size():
    tubes = kinematics.paper_tubes(3)
    beta = np.array([0.01, -0.2, 0.05])  # every constraint violated
    projected = kinematics.project_extensions(tubes, beta)
    assert not kinematics.extensions_feasible(tubes, beta)
    assert kinematics.extensions_feasible(tubes, projected)
    with pytest.raises(ValueError, match="beta"):
        kinematics.project_extensions(tubes, np.zeros(2))


@settings(max_examples=300, deadline=None)
@given(st.floats(-1e4, 1e4, allow_nan=False))
def test_wrap_angle_lies_in_the_half_open_interval_and_keeps_the_direction(angle):
    wrapped = float(kinematics.wrap_angle_rad(np.array([angle]))[0])
    assert -math.pi < wrapped <= math.pi
    assert math.isclose(math.cos(wrapped), math.cos(angle), abs_tol=1e-9)
    assert math.isclose(math.sin(wrapped), math.sin(angle), abs_tol=1e-9)


_SPECIAL = st.sampled_from([0.0, -0.0, math.pi, -math.pi, 3 * math.pi, math.inf, -math.inf, math.nan])


@settings(max_examples=300, deadline=None)
@given(st.sampled_from(sorted(TUBE_SETS, key=str)), st.data())
def test_one_robots_joints_take_the_python_float_path_with_the_same_bits_as_the_batched_numpy_path(key, data):
    """project_extensions and wrap_angle_rad on shape (n,) (the nodes' per-command path) against
    the same values as one row of a batch, bit for bit: signed zeros, infinities and NaN included."""
    tubes = TUBE_SETS[key]
    values = st.one_of(st.floats(-0.4, 0.2, allow_nan=False), _SPECIAL, st.sampled_from([-v for v in tubes.lengths_m]))
    beta = np.array(data.draw(st.lists(values, min_size=tubes.n_tubes, max_size=tubes.n_tubes)))
    angles = np.array(data.draw(st.lists(st.one_of(st.floats(-1e4, 1e4, allow_nan=False), _SPECIAL),
                                         min_size=tubes.n_tubes, max_size=tubes.n_tubes)))
    with np.errstate(invalid="ignore"):
        assert kinematics.project_extensions(tubes, beta).tobytes() == kinematics.project_extensions(tubes, beta[None])[0].tobytes()
        assert kinematics.wrap_angle_rad(angles).tobytes() == kinematics.wrap_angle_rad(angles[None])[0].tobytes()


def test_wrap_angle_edges():
    np.testing.assert_array_equal(kinematics.wrap_angle_rad(np.array([math.pi, -math.pi, 0.0, 3 * math.pi])),
                                  [math.pi, math.pi, 0.0, math.pi])


# --- tube sets and YAML files ---------------------------------------------------------------------
@pytest.mark.parametrize("n", [2, 3, 4])
def test_config_files_are_the_table1_presets(n):
    assert kinematics.load_tubes_yaml(CONFIG / f"paper{n}.yaml").to_dict() == kinematics.paper_tubes(n).to_dict()
    assert kinematics.resolve_tubes(f"paper{n}") == kinematics.paper_tubes(n)


def test_table1_values():
    tubes = kinematics.paper_tubes(4)
    assert tubes.curvatures_per_m == (16.0, 9.0, 4.0, 2.0)
    assert tubes.lengths_m == (0.150, 0.100, 0.070, 0.020)
    with pytest.raises(TubeSetError, match="n_tubes"):
        kinematics.paper_tubes(5)


@pytest.mark.parametrize(
    "text,field",
    [
        ("tubes:\n  - {curvature_per_m: 4.0}\n", r"tubes\[0\]\.length_m is missing"),
        ("tubes:\n  - {length_m: 0.1}\n", r"tubes\[0\]\.curvature_per_m is missing"),
        ("tubes:\n  - {length_m: -0.1, curvature_per_m: 4.0}\n", r"tubes\[0\]\.length_m: must be > 0"),
        ("tubes:\n  - {length_m: 0.1, curvature_per_m: 4.0}\n  - {length_m: 0.2, curvature_per_m: 2.0}\n",
         r"tubes\[1\]\.length_m: .*longer"),
        ("tubes:\n  - {length_m: 0.1, curvature_per_m: 4.0, straight_length_m: 0.3}\n", r"tubes\[0\]\.straight_length_m"),
        ("tubes:\n  - {length_m: 0.1, curvature_per_m: 4.0, colour: red}\n", r"unknown field"),
        ("tubes: [\n", r"not valid YAML"),
        ("just a string\n", r"'tubes' list"),
    ],
)
def test_bad_tube_files_name_the_field(tmp_path, text, field):
    path = tmp_path / "tubes.yaml"
    path.write_text(text)
    with pytest.raises(TubeSetError, match=field):
        kinematics.load_tubes_yaml(path)
    with pytest.raises(TubeSetError, match=field):
        kinematics.resolve_tubes(str(path))


def test_unreadable_tube_file_names_the_path(tmp_path):
    missing = tmp_path / "nope.yaml"
    with pytest.raises(TubeSetError, match="nope.yaml.*cannot be read"):
        kinematics.load_tubes_yaml(missing)


def test_a_subnormal_curvature_is_a_straight_tube_not_nan():
    """Found by test_fuzz_files: curvature 5e-324 per m made 1 / kappa overflow and the tip NaN."""
    from ctr_sim.core.kinematics import Tube, TubeSet, tip_positions

    for kappa in (5e-324, 1e-310, 1e-12):
        tubes = TubeSet(tubes=(Tube(length_m=0.25, curvature_per_m=kappa, straight_length_m=0.0, name="tube_1"),))
        tip = tip_positions(tubes, np.array([[0.7]]), np.array([[-0.05]]))
        np.testing.assert_allclose(tip, [[0.0, 0.0, 0.20]], rtol=0, atol=1e-12)
