"""The sim-to-real ladder and the plant options of ``python -m ctr_policy.evaluate``: the plant is
the robot (goals and scores on its true tip), the controllers keep their own model."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ctr_policy.control.jacobian_controller import JacobianController
from ctr_policy.evaluation import evaluate, ladder
from ctr_policy.evaluation.rollout import Disturbance, evaluate_actions
from ctr_sim.core.limits import StepLimits
from ctr_sim.core.tubes import paper_tubes


def _evaluate(capsys, *args) -> dict:
    assert evaluate.main(list(args)) == 0
    return json.loads(capsys.readouterr().out.strip().splitlines()[-1])


def test_evaluate_on_the_cosserat_plant_scores_its_true_tip(capsys):
    common = ["--tubes", "paper2", "--controller", "jacobian", "--goals", "30", "--seed", "3"]
    dominant = _evaluate(capsys, *common)
    cosserat = _evaluate(capsys, *common, "--plant", "cosserat")
    built = _evaluate(capsys, *common, "--plant", "cosserat", "--manufacturing-error", "0.05", "--plant-seed", "2")
    assert "plant" not in dominant and cosserat["plant"] == "cosserat" and built["manufacturing_error"] == 0.05
    # the Jacobian on its own (dominant-stiffness) model settles exactly there; on the Cosserat robot it is a mismatched model
    assert dominant["held_median_error_mm"] < 1e-3
    assert cosserat["held_mean_error_mm"] != dominant["held_mean_error_mm"] != built["held_mean_error_mm"]


def test_manufacturing_error_needs_the_cosserat_plant(capsys):
    assert evaluate.main(["--tubes", "paper2", "--controller", "jacobian", "--goals", "5", "--manufacturing-error", "0.05"]) == 2
    assert "--plant cosserat" in capsys.readouterr().err


def test_the_cosserat_jacobian_settles_on_its_own_model():
    tubes = paper_tubes(2)
    result = evaluate_actions(JacobianController(tubes, StepLimits(), model="cosserat"), tubes, goals=20, seed=4, plant="cosserat")
    assert result["held_success_rate"] >= 0.9 and result["held_median_error_mm"] < 0.01


def test_encoder_noise_and_dead_band_hurt_and_are_validated():
    tubes = paper_tubes(2)
    clean = evaluate_actions(JacobianController(tubes, StepLimits()), tubes, goals=30, seed=5)
    noisy = evaluate_actions(JacobianController(tubes, StepLimits()), tubes, goals=30, seed=5,
                             disturbance=Disturbance(joint_noise_rad=np.radians(3.0), deadband=0.3))
    assert noisy["held_median_error_mm"] > clean["held_median_error_mm"] and noisy["joint_noise_deg"] == pytest.approx(3.0)
    with pytest.raises(ValueError, match="joint_noise_rad"):
        Disturbance(joint_noise_rad=float("nan"))
    with pytest.raises(ValueError, match="deadband"):
        Disturbance(deadband=1.0)


def test_ladder_writes_rows_gaps_and_commands(tmp_path):
    out = tmp_path / "ladder"
    assert ladder.main(["--tubes", "paper2", "--rungs", "0", "2", "3", "--controllers", "jacobian", "jacobian-cosserat",
                        "--goals", "8", "--cosserat-jacobian-goals", "4", "--gap-samples", "50", "--out", str(out)]) == 0
    data = json.loads((out / "ladder_paper2_joint.json").read_text())
    assert [(r["rung"], r["controller"]) for r in data["rows"]] == [("0", "jacobian"), ("2", "jacobian"), ("2", "jacobian-cosserat"),
                                                                   ("3", "jacobian"), ("3", "jacobian-cosserat")]
    assert data["gaps"]["0"]["max_mm"] == 0.0 and data["gaps"]["2"]["mean_mm"] > 1.0  # the model gap of the torsion
    assert data["gaps"]["3"]["mean_mm"] != data["gaps"]["2"]["mean_mm"]
    text = (out / "ladder_paper2_joint.md").read_text()
    assert "--plant cosserat --manufacturing-error 0.05 --plant-seed 1" in text and (out / "ladder_paper2_joint.png").stat().st_size > 0
