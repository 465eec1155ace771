"""``python -m ctr_policy.fit`` end to end on a tiny budget: every output exists and is valid; Ctrl-C resumes; bad tubes are named.

The budget (1200-2400 steps of a 32 x 32 network, 12 held-out goals) makes no useful policy: what is
checked is the pipeline (tube check, training, TensorBoard log, held-out evaluation of three
controllers on both samplers, policy, report and figures, run command), not the success rate.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from ctr_policy.fitting.pipeline import CONTROLLERS, SAMPLERS, TEMPLATE, main
from ctr_policy.fitting.report import FIGURES
from ctr_policy.learning.tb_log import read_scalars

TINY = ["--hidden-sizes", "32,32", "--num-envs", "4", "--episode-steps", "40", "--warmup-steps", "160", "--eval-goals", "10",
        "--goals", "12", "--no-progress"]


def _tubes(tmp_path: Path) -> Path:
    path = tmp_path / "my_tubes.yaml"
    path.write_text(TEMPLATE.read_text())
    return path


def _check_outputs(out: Path, tubes: Path, steps: int) -> dict:
    from ctr_policy.deploy.policy_io import load_policy
    from ctr_sim.core.tubes import load_tubes_yaml

    summary = json.loads((out / "summary.json").read_text())
    assert summary["training"]["env_steps"] == steps
    policy = load_policy(str(out / "policy.pt"))
    assert policy.tubes == load_tubes_yaml(tubes).to_dict()
    evaluation = json.loads((out / "evaluation.json").read_text())
    assert set(evaluation) == set(SAMPLERS) and all(set(per) == set(CONTROLLERS) for per in evaluation.values())
    for per in evaluation.values():
        for result in per.values():
            assert result["goals"] == 12 and len(result["per_goal"]["held_error_mm"]) == 12 and 0.0 <= result["success_rate"] <= 1.0
    report = (out / "report.md").read_text()
    for name in FIGURES:
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 5000, name
        assert f"]({name})" in report
    assert "| workspace | jacobian |" in report and str(out / "policy.pt") in report
    # TensorBoard events beside progress.csv, with its columns and values
    with open(out / "train" / "progress.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    scalars = read_scalars(out / "train")
    numeric = {k for k, v in rows[-1].items() if k != "env_steps" and v != ""}
    assert set(scalars) == numeric
    assert [s for s, _ in scalars["eval_success_rate"]] == [int(r["env_steps"]) for r in rows]
    assert [v for _, v in scalars["eval_mean_error_mm"]] == pytest.approx([float(r["eval_mean_error_mm"]) for r in rows], rel=1e-6)
    return summary


def test_fit_runs_end_to_end_and_prints_the_run_command(tmp_path, capsys):
    tubes = _tubes(tmp_path)
    out = tmp_path / "fit"
    assert main([str(tubes), "--out", str(out), "--total-steps", "1280", "--eval-interval", "640", *TINY]) == 0
    captured = capsys.readouterr()
    summary = _check_outputs(out, tubes, 1280)
    assert "recipe td3-3x256-ws05-d30-b128 (auto: measured best for 3 tubes)" in captured.err
    assert f"ros2 run ctr_sim sim_node --ros-args -p tubes:={tubes}" in captured.out
    assert f"-p policy_path:={out / 'policy.pt'} -p controller:=policy+fine" in captured.out
    assert summary["recipe"] == "td3-3x256-ws05-d30-b128"


def test_fit_resumes_after_ctrl_c(tmp_path, capsys):
    tubes = _tubes(tmp_path)
    out = tmp_path / "fit"
    argv = [str(tubes), "--out", str(out), "--total-steps", "1920", "--eval-interval", "320", *TINY]
    env = {**os.environ, "PYTHONUNBUFFERED": "1", "OMP_NUM_THREADS": "1"}
    # SIGINT at its default in the child: Python installs KeyboardInterrupt only where SIGINT is not ignored at
    # start-up, and an earlier test of the same pytest process may leave it ignored (inherited across exec)
    proc = subprocess.Popen([sys.executable, "-m", "ctr_policy.fit", *argv], stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120.0
        # the first evaluation's row is written: training is under way
        while not (out / "train" / "progress.csv").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        assert proc.poll() is None, proc.stderr.read()
        proc.send_signal(signal.SIGINT)
        _, rest = proc.communicate(timeout=120)
        assert proc.returncode == 130, rest
    finally:
        if proc.poll() is None:
            proc.kill()
    assert "Resume: the same command again" in rest
    assert (out / "train" / "checkpoint.pt").exists() and not (out / "summary.json").exists()
    assert main(argv) == 0
    assert "resumed from" in capsys.readouterr().err
    _check_outputs(out, tubes, 1920)


@pytest.mark.parametrize("body, message", [
    ({"tubes": [{"length_m": 0.1, "curvature_per_m": 5.0}, {"length_m": 0.12, "curvature_per_m": 4.0}]}, "tubes[1].length_m"),
    ({"tubes": [{"length_m": 0.1, "curvature_per_m": -5.0}]}, "tubes[0].curvature_per_m"),
    ({"tubes": [{"length_m": 0.1}]}, "tubes[0].curvature_per_m is missing"),
])
def test_a_bad_tube_file_is_refused_naming_the_field(tmp_path, capsys, body, message):
    path = tmp_path / "bad.yaml"
    path.write_text(yaml.safe_dump(body))
    assert main([str(path), "--out", str(tmp_path / "out")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


def test_a_missing_tube_file_says_how_to_make_one(tmp_path, capsys):
    assert main([str(tmp_path / "none.yaml")]) == 2
    assert "--template" in capsys.readouterr().err


def test_the_template_is_a_valid_commented_tube_file(capsys):
    from ctr_sim.core.tubes import load_tubes_yaml

    assert main(["--template"]) == 0
    text = capsys.readouterr().out
    assert text.startswith("#") and load_tubes_yaml(TEMPLATE).n_tubes == 3
