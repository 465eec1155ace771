"""The learner really learns: a short 2-tube run with a loose tolerance must beat a success threshold.

Budget: about 85 s of CPU (one torch thread) on the 2-core machine. Measured 2026-12-14: an
untrained actor reaches 5.5-8 % of these 200 held-out goals at 10 mm (three seeds), holding
still reaches 4 % (python benchmarks/must_learn_baseline.py). Measured 2026-12-25 with the trainer's
defaults (twin critics) and an evaluation every 6000 steps: 88.5 / 73.0 / 78.0 % at 24k steps on seeds
1 / 2 / 3 (53.5-83.0 % at 12k, 90.0-92.0 % at 36k, the test's budget before that day); this run is
seed 3 at 24k, against the threshold of 50 % (python benchmarks/must_learn_baseline.py --train runs
this exact configuration and prints it).
"""

import json

import pytest

from ctr_policy.learning.config import TrainConfig
from ctr_policy.evaluation.evaluate import main as evaluate_main
from ctr_policy.learning.train import Trainer

MUST_LEARN_SUCCESS = 0.5


def must_learn_config(out_dir) -> TrainConfig:
    """The run of this test: 24k steps on 2 tubes at 10 mm, seed 3, otherwise the trainer's defaults."""
    return TrainConfig(
        tubes="paper2", noise_type="type4", total_steps=24_000, num_envs=8, seed=3,
        tolerance_initial_mm=10.0, tolerance_final_mm=10.0, eval_tolerance_mm=10.0,
        eval_interval=12_000, eval_goals=200, checkpoint_interval=100_000, out_dir=str(out_dir), progress=False, threads=1,
    )


@pytest.mark.timeout(600)  # about 90 s on a quiet machine; test.sh's 300 s default was hit on a loaded one
def test_short_run_reaches_loose_goals(tmp_path, capsys):
    config = must_learn_config(tmp_path)
    summary = Trainer(config).run()
    assert summary["success_rate"] >= MUST_LEARN_SUCCESS, summary
    assert (tmp_path / "progress.csv").exists() and (tmp_path / "learning_curve.png").exists()
    assert (tmp_path / "policy_best.pt").exists()
    # the saved policy evaluates to the same figure through the evaluation command (the policy alone, as training
    # evaluates it; the command's default controller is policy+fine since issue #32)
    code = evaluate_main(["--policy", str(tmp_path / "policy.pt"), "--controller", "policy", "--goals", "200", "--seed", str(config.eval_seed),
                          "--tolerance-mm", "10"])
    assert code == 0
    result = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert abs(result["success_rate"] - summary["success_rate"]) < 1e-9
