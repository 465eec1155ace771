"""``python -m ctr_policy.robustness``: the goal sampler reaches the evaluation, names the files and the title."""

from __future__ import annotations

import json

import pytest

from ctr_policy.evaluation import robustness

NO_PERTURBATIONS = ["--curvature-scales", "--one-tube-scales", "--length-offsets-mm", "--tip-noise-mm", "--delays", "--drop-rates"]


def _run(tmp_path, sampler: str) -> dict:
    out = tmp_path / sampler
    rc = robustness.main(["--tubes", "paper2", "--controllers", "jacobian", "--goals", "40", "--seed", "5",
                          "--goal-sampler", sampler, *NO_PERTURBATIONS, "--out", str(out)])
    assert rc == 0
    suffix = "" if sampler == "joint" else "_workspace"
    data = json.loads((out / f"robustness_paper2{suffix}.json").read_text())
    assert f"40 {sampler}-uniform goals of seed 5" in (out / f"robustness_paper2{suffix}.md").read_text()
    return data


def test_workspace_goals_are_another_held_out_set_with_their_own_files(tmp_path):
    joint, workspace = _run(tmp_path, "joint"), _run(tmp_path, "workspace")
    assert [r["case"] for r in joint["rows"]] == ["nominal"] == [r["case"] for r in workspace["rows"]]
    a, b = joint["rows"][0]["results"]["jacobian"], workspace["rows"][0]["results"]["jacobian"]
    assert a["held_mean_error_mm"] != b["held_mean_error_mm"]  # other goals, so other errors
    assert "--goal-sampler workspace" in workspace["command"]


def test_an_unknown_sampler_is_refused(tmp_path, capsys):
    with pytest.raises(SystemExit) as exc:
        robustness.main(["--goal-sampler", "sphere", "--out", str(tmp_path)])
    assert exc.value.code == 2
    assert "--goal-sampler" in capsys.readouterr().err
