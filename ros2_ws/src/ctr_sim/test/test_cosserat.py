"""The Cosserat (torsionally compliant) model: closed-form limits, an independent integration of the
boundary value problem, warm starts, multiple solutions, errors, tube mechanics and ``ctr_sim.core.fk``."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from ctr_sim.core import cosserat
from ctr_sim.core import kinematics
from ctr_sim.core.cosserat import CosseratConvergenceError, CosseratModel, CosseratTracker, solution_branches
from ctr_sim.core.plants import make_plant, manufactured_tubes, with_preset_mechanics
from ctr_sim.core.tubes import Tube, TubeSet, TubeSetError, paper_tubes, perturbed_mechanics, tubes_from_dict

UM = 1e-6


def _rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _arc(direction_rad, curvature, length):
    """4x4 of a constant-curvature arc bending towards (cos d, sin d) (an independent closed form)."""
    t = np.eye(4)
    if curvature * length < 1e-12:
        t[2, 3] = length
        return t
    th = curvature * length
    ry = np.array([[math.cos(th), 0.0, math.sin(th)], [0.0, 1.0, 0.0], [-math.sin(th), 0.0, math.cos(th)]])
    t[:3, :3] = _rz(direction_rad) @ ry @ _rz(-direction_rad)
    t[:3, 3] = _rz(direction_rad) @ np.array([(1.0 - math.cos(th)) / curvature, 0.0, math.sin(th) / curvature])
    return t


def _rigid_tip(tubes: TubeSet, alpha, beta):
    """Torsionally rigid closed form: between breakpoints the backbone is an arc with the
    stiffness-weighted curvature vector sum_j K_j kappa_j (cos a_j, sin a_j) / sum_j K_j."""
    n = tubes.n_tubes
    tips = [beta[i] + tubes.lengths_m[i] for i in range(n)]
    starts = [beta[i] + tubes.straight_lengths_m[i] for i in range(n)]
    points = sorted({0.0, *[t for t in tips if t > 0.0], *[c for c in starts if 0.0 < c < tips[0]]})
    frame = np.eye(4)
    for lo, hi in zip(points[:-1], points[1:]):
        present = [i for i in range(n) if tips[i] > lo + 1e-15]
        k_total = sum(tubes.tubes[i].bending_stiffness_nm2 for i in present)
        u = np.zeros(2)
        for i in present:
            if starts[i] <= lo + 1e-15:
                u += tubes.tubes[i].bending_stiffness_nm2 * tubes.curvatures_per_m[i] * np.array([math.cos(alpha[i]), math.sin(alpha[i])])
        u /= k_total
        frame = frame @ _arc(math.atan2(u[1], u[0]), float(np.hypot(*u)), hi - lo)
    return frame[:3, 3]


def _with(tubes: TubeSet, **fields) -> TubeSet:
    return TubeSet(tuple(replace(t, **{k: v[i] for k, v in fields.items()}) for i, t in enumerate(tubes.tubes)))


def _joints(tubes, count, seed):
    return kinematics.sample_joints(tubes, np.random.default_rng(seed), count)


def test_one_tube_is_the_arc_of_eq_10():
    one = TubeSet((paper_tubes(2).tubes[0],))
    alpha, beta = _joints(one, 200, 1)
    assert np.max(np.linalg.norm(CosseratModel(one).tip_positions(alpha, beta) - kinematics.tip_positions(one, alpha, beta), axis=1)) < UM


@pytest.mark.parametrize("n", [2, 3, 4])
def test_torsionally_rigid_tubes_bend_with_the_stiffness_weighted_curvature(n):
    # G / E = 1e8: the twist of every tube is 1e-8 of the compliant robot's
    rigid = _with(paper_tubes(n), youngs_modulus_pa=[1.0e4] * n, shear_modulus_pa=[1.0e12] * n, poisson_ratio=[None] * n)
    model = CosseratModel(rigid)
    alpha, beta = _joints(rigid, 50, 2)
    tips = model.tip_positions(alpha, beta)
    expected = np.array([_rigid_tip(rigid, a, b) for a, b in zip(alpha, beta)])
    assert np.max(np.linalg.norm(tips - expected, axis=1)) < UM


def test_rigid_closed_form_with_straight_parts():
    tubes = _with(TubeSet((Tube(0.2, 10.0, 0.12), Tube(0.12, 5.0, 0.05))), outer_diameter_m=[1e-3, 2e-3],
                  inner_diameter_m=[0.5e-3, 1.5e-3], youngs_modulus_pa=[1e4, 1e4], shear_modulus_pa=[1e12, 1e12])
    alpha, beta = _joints(tubes, 50, 3)
    expected = np.array([_rigid_tip(tubes, a, b) for a, b in zip(alpha, beta)])
    assert np.max(np.linalg.norm(CosseratModel(tubes).tip_positions(alpha, beta) - expected, axis=1)) < UM


@pytest.mark.parametrize("n", [2, 3])
def test_very_stiff_outer_tubes_give_dominant_stiffness(n):
    # each tube 1e6 times stiffer in bending than the one inside it, and torsionally rigid
    stiff = _with(paper_tubes(n), youngs_modulus_pa=[10.0 ** (6 * i) for i in range(n)], shear_modulus_pa=[1.0e12] * n,
                  poisson_ratio=[None] * n)
    alpha, beta = _joints(stiff, 100, 4)
    gap = np.linalg.norm(CosseratModel(stiff).tip_positions(alpha, beta) - kinematics.tip_positions(stiff, alpha, beta), axis=1)
    assert np.max(gap) < UM


def _independent_check(tubes: TubeSet, alpha, beta, v, steps_per_mm=20):
    """Integrate the BVP with the solved base torsions by a separate fixed-step midpoint scheme with
    exact rotation steps (Rodrigues) at 0.05 mm: returns (tip, tip torsions at each tube's tip)."""
    n = tubes.n_tubes
    k = np.array([t.bending_stiffness_nm2 for t in tubes.tubes])
    gj = np.array([t.torsional_stiffness_nm2 for t in tubes.tubes])
    kappa = np.array(tubes.curvatures_per_m)
    tips = beta + np.array(tubes.lengths_m)
    curve_start = beta + np.array(tubes.straight_lengths_m)
    psi = alpha - beta * v
    dpsi = np.array(v, dtype=float)
    r, p = np.eye(3), np.zeros(3)
    total = tips[0]
    count = max(1, int(round(total * 1e3 * steps_per_mm)))
    h = total / count
    residual = {i: dpsi[i] for i in range(n) if tips[i] <= 0.0}

    def accel(s, ps):
        present = tips > s
        b = np.where(present & (curve_start <= s), k * kappa, 0.0)
        ktot = k[present].sum()
        out = np.zeros(n)
        for i in range(n):
            if present[i] and b[i]:
                out[i] = b[i] / (gj[i] * ktot) * np.sum(b * np.sin(ps[i] - ps))
        u = np.array([-np.sum(b * np.sin(ps)), np.sum(b * np.cos(ps))]) / ktot
        return out, u, present

    for step in range(count):
        s = step * h
        a0, _, present = accel(s + 1e-12, psi)
        psi_mid = psi + 0.5 * h * np.where(present, dpsi, 0.0)
        dpsi_mid = dpsi + 0.5 * h * a0
        a1, u_mid, present = accel(s + 0.5 * h, psi_mid)
        psi = psi + h * np.where(present, dpsi_mid, 0.0)
        dpsi = dpsi + h * a1
        # exact rotation about the midpoint curvature (u_x, u_y, 0) and the chord of the arc
        w = np.array([u_mid[0], u_mid[1], 0.0]) * h
        theta = np.linalg.norm(w)
        wx = np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
        if theta > 0:
            step_r = np.eye(3) + math.sin(theta) / theta * wx + (1 - math.cos(theta)) / theta**2 * wx @ wx
            chord = (np.eye(3) * h + (1 - math.cos(theta)) / theta**2 * h * wx + (theta - math.sin(theta)) / theta**3 * h * wx @ wx) @ [0, 0, 1.0]
        else:
            step_r, chord = np.eye(3), np.array([0.0, 0.0, h])
        p = p + r @ chord
        r = r @ step_r
        for i in range(n):
            if i not in residual and tips[i] <= s + h + 1e-12:
                residual[i] = dpsi[i]
    return p, np.array([residual[i] for i in range(n)])


@pytest.mark.parametrize("n", [2, 3, 4])
def test_tips_agree_with_an_independent_fine_integration(n):
    tubes = paper_tubes(n)
    model = CosseratModel(tubes)
    alpha, beta = _joints(tubes, 3, 10 + n)
    solution = model.solve(alpha, beta)
    for a, b, v, tip in zip(alpha, beta, solution.base_torsion_per_m, solution.tips_m):
        check_tip, check_residual = _independent_check(tubes, a, b, v)
        assert np.linalg.norm(check_tip - tip) < 1e-5  # 0.01 mm
        # rad/m (torsions are ~10 rad/m): the free-tip condition holds under the other, first-order-at-breakpoints integrator
        assert np.max(np.abs(check_residual)) < 1e-2


@pytest.mark.parametrize("n", [2, 3, 4])
def test_default_step_agrees_with_a_fine_step(n):
    tubes = paper_tubes(n)
    alpha, beta = _joints(tubes, 100, 20 + n)
    coarse = CosseratModel(tubes).solve(alpha, beta)
    fine = CosseratModel(tubes, step_m=1e-4, tolerance_per_m=1e-12).solve(alpha, beta, coarse.base_torsion_per_m)
    assert np.all(fine.status == 0)  # the same branch
    assert np.max(np.linalg.norm(coarse.tips_m - fine.tips_m, axis=1)) < 1e-7  # 1e-4 mm


def test_batched_equals_one_at_a_time_and_frame_is_a_rotation():
    tubes = paper_tubes(3)
    model = CosseratModel(tubes)
    alpha, beta = _joints(tubes, 20, 5)
    batch = model.tip_positions(alpha.reshape(4, 5, 3), beta.reshape(4, 5, 3)).reshape(20, 3)
    for i in range(20):
        frame = model.tip_frame(alpha[i], beta[i])
        assert np.allclose(frame[:3, 3], batch[i], atol=1e-12)
        assert np.allclose(frame[:3, :3] @ frame[:3, :3].T, np.eye(3), atol=1e-9)
    points = model.backbone_points(alpha[:3], beta[:3], points_per_section=5)
    assert points.shape == (3, 1 + 3 * 5, 3)
    assert np.allclose(points[:, 0], 0.0) and np.allclose(points[:, -1], batch[:3], atol=1e-9)


def test_the_torsion_makes_the_gap_of_the_issue():
    """The Table 1 tubes with their mechanics: the compliant tip lies millimetres from the dominant-stiffness one."""
    for n, low_mm in ((2, 5.0), (3, 3.0), (4, 2.5)):
        tubes = paper_tubes(n)
        alpha, beta = _joints(tubes, 300, 30 + n)
        gap_mm = np.linalg.norm(CosseratModel(tubes).tip_positions(alpha, beta) - kinematics.tip_positions(tubes, alpha, beta), axis=1) * 1e3
        assert low_mm < gap_mm.mean() < 15.0


def test_warm_start_follows_the_branch_and_counts_snaps():
    tubes = paper_tubes(2)
    tracker = CosseratTracker(CosseratModel(tubes))
    beta = np.array([-0.05, 0.0])
    # rotate tube 2 through pi relative to tube 1: the twisted branch is followed past pi, then snaps
    angles = np.linspace(0.8 * np.pi, 1.3 * np.pi, 101)
    tips = np.array([tracker.tips(np.array([0.0, a]), beta) for a in angles])
    assert np.all(tracker.last.status <= 1)
    cold = CosseratModel(tubes).tip_positions(np.array([0.0, np.pi]), beta)
    at_pi = tips[np.argmin(np.abs(angles - np.pi))]
    assert np.linalg.norm(at_pi - cold) > 1e-3  # not the (unstable) symmetric solution the cold solve finds
    jumps = np.linalg.norm(np.diff(tips, axis=0), axis=1)
    assert tracker.snaps >= 1 and jumps.max() > 5 * np.median(jumps)  # a snap is a jump of the tip


def test_multiple_solutions_are_found_where_they_exist():
    model = CosseratModel(paper_tubes(2))
    branches = solution_branches(model, np.array([0.0, np.pi]), np.array([-0.05, 0.0]))
    assert len(branches) == 3  # the symmetric solution and the two twisted ones (a pitchfork)
    assert len(solution_branches(model, np.array([0.0, 0.5]), np.array([-0.05, 0.0]))) == 1


def test_no_convergence_is_an_error_naming_the_joints(monkeypatch):
    monkeypatch.setattr(cosserat, "MAX_NEWTON_ITERATIONS", 0)
    with pytest.raises(CosseratConvergenceError, match=r"alpha_rad=\[0\.3, -1\.0\], beta_m=\[-0\.05, -0\.02\]"):
        CosseratModel(paper_tubes(2)).tip_positions(np.array([0.3, -1.0]), np.array([-0.05, -0.02]))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_joints_are_refused(bad):
    with pytest.raises(ValueError, match="finite"):
        CosseratModel(paper_tubes(2)).tip_positions(np.array([0.0, bad]), np.array([-0.05, 0.0]))


def test_tubes_without_mechanics_name_the_field():
    with pytest.raises(TubeSetError, match=r"tubes\[0\].*cosserat model needs"):
        make_plant(paper_tubes(2).without_mechanics(), "cosserat")
    assert with_preset_mechanics(paper_tubes(3).without_mechanics()) == paper_tubes(3)


@pytest.mark.parametrize("entry, field", [
    ({"inner_diameter_m": 3e-3}, "tubes[0].inner_diameter_m"),  # not below the outer diameter
    ({"inner_diameter_m": -1e-3}, "tubes[0].inner_diameter_m"),
    ({"outer_diameter_m": 2.4}, "tubes[0].outer_diameter_m"),  # millimetres written as metres
    ({"youngs_modulus_pa": -5.0}, "tubes[0].youngs_modulus_pa"),
    ({"youngs_modulus_pa": float("nan")}, "tubes[0].youngs_modulus_pa"),
    ({"poisson_ratio": 0.7}, "tubes[0].poisson_ratio"),
    ({"shear_modulus_pa": 2e10}, "tubes[0]: give shear_modulus_pa or poisson_ratio"),
])
def test_tube_mechanics_are_validated_by_field(entry, field):
    data = paper_tubes(2).to_dict()
    data["tubes"][0].update(entry)
    with pytest.raises(TubeSetError, match=re.escape(field)):
        tubes_from_dict(data)


def test_tubes_that_do_not_nest_are_refused():
    data = paper_tubes(2).to_dict()
    data["tubes"][1]["inner_diameter_m"] = 2.0e-3  # inside tube 1's 2.4 mm
    with pytest.raises(TubeSetError, match=r"tubes\[1\].inner_diameter_m.*does not clear"):
        tubes_from_dict(data)


def test_mechanics_round_trip_and_geometry_only_files_stay_valid():
    tubes = paper_tubes(4)
    assert tubes_from_dict(tubes.to_dict()) == tubes
    geometry = tubes.without_mechanics()
    assert "inner_diameter_m" not in geometry.to_dict()["tubes"][0] and geometry.kinematic_dict() == tubes.kinematic_dict()
    g = tubes.tubes[0]
    assert g.shear_modulus_effective_pa == pytest.approx(58e9 / 2.66)
    assert g.torsional_stiffness_nm2 == pytest.approx(2 * g.second_moment_m4 * g.shear_modulus_effective_pa)


def test_manufactured_tubes_are_reproducible_and_bounded():
    tubes = paper_tubes(4)
    a, b = manufactured_tubes(tubes, 0.05, 3), manufactured_tubes(tubes, 0.05, 3)
    assert a == b and a != manufactured_tubes(tubes, 0.05, 4)
    for built, nominal in zip(a.tubes, tubes.tubes):
        assert 0.95 <= built.outer_diameter_m / nominal.outer_diameter_m <= 1.05
        assert 0.95 <= built.curvature_per_m / nominal.curvature_per_m <= 1.05
    with pytest.raises(TubeSetError, match="needs inner_diameter_m"):
        perturbed_mechanics(tubes.without_mechanics(), 1.01)


def _fk(lines: str, *args) -> tuple[int, list[dict]]:
    done = subprocess.run([sys.executable, "-m", "ctr_sim.core.fk", *args], input=lines, capture_output=True, text=True, timeout=120)
    return done.returncode, [json.loads(line) for line in done.stdout.splitlines()]


def test_fk_command_prints_tips_and_names_bad_lines():
    rc, out = _fk("[0.3, -1.0, -0.05, -0.02]\n", "--tubes", "paper2", "--model", "cosserat")
    assert rc == 0
    expected = CosseratModel(paper_tubes(2)).tip_positions(np.array([0.3, -1.0]), np.array([-0.05, -0.02]))
    assert np.allclose(out[0]["tip_m"], expected, atol=1e-12) and len(out[0]["base_torsion_per_m"]) == 2
    rc, out = _fk("[0.3, -1.0, -0.05, -0.02]\n[1, 2]\n[0, NaN, 0, 0]\n{}\n[0, 0, 0.1, 0]\n", "--tubes", "paper2")
    assert rc == 1
    assert np.allclose(out[0]["tip_m"], kinematics.tip_positions(paper_tubes(2), np.array([0.3, -1.0]), np.array([-0.05, -0.02])))
    assert "joints: expected a list of 4" in out[1]["error"]
    assert "alpha_2" in out[2]["error"] and "joints" in out[3]["error"] and "Eqs. 4-5" in out[4]["error"]


def test_fk_command_refuses_a_tube_file_without_mechanics(tmp_path):
    path = tmp_path / "tubes.yaml"
    path.write_text("tubes:\n  - {length_m: 0.15, curvature_per_m: 16.0}\n")
    done = subprocess.run([sys.executable, "-m", "ctr_sim.core.fk", "--tubes", str(path), "--model", "cosserat"], input="",
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2 and "tubes[0]" in done.stderr and "cosserat model needs" in done.stderr



