"""The peer benchmark's knobs (benchmarks/sample_efficiency.py ``--sb3``) reach the SB3 learner, bad ones are refused
by name, and benchmarks/peer_report.py summarises seeds as it says."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
ROOT = Path(__file__).resolve().parents[1]


def _script(name: str):
    from ctr_sim.testing import import_script

    return import_script(ROOT / "benchmarks" / f"{name}.py")


def _args(**overrides) -> argparse.Namespace:
    values = dict(tubes="paper2", eval_goals=10, eval_seed=7, sb3_setup="zoo", sb3_normalize=False, sb3_buffer_size=10_000,
                  sb3_overrides={})
    values.update(overrides)
    return argparse.Namespace(**values)


def test_sb3_overrides_reach_the_model_and_the_buffer_is_capped_at_the_largest_budget():
    bench = _script("sample_efficiency")
    overrides = bench.parse_sb3_overrides(["net_arch=32,16", "tau=0.02", "noise_std=0.05", "batch_size=64", "learning_starts=100"])
    model, act, tubes = bench.build_sb3("sb3-td3", 3, [300, 600], _args(sb3_overrides=overrides))
    assert model.tau == 0.02 and model.batch_size == 64 and model.learning_starts == 100
    assert model.buffer_size == 600  # RL-Zoo's 1e6, capped at the run's 600 steps: never full, nothing dropped
    np.testing.assert_allclose(model.action_noise._sigma, np.full(2 * tubes.n_tubes, 0.05))
    widths = [layer.out_features for layer in model.actor.mu if hasattr(layer, "out_features")]
    assert widths[:2] == [32, 16]
    # Zoo normalises observations; the evaluation's action function accepts a batch and answers in [-1, 1].
    obs = np.zeros((4, model.observation_space["observation"].shape[0]), dtype=np.float32)
    action = act(obs, np.zeros((4, 3), dtype=np.float32))
    assert action.shape == (4, 2 * tubes.n_tubes) and np.all(np.abs(action) <= 1.0)


def test_table2_without_noise_override_keeps_the_papers_type_2_noise():
    bench = _script("sample_efficiency")
    model, _, tubes = bench.build_sb3("sb3-ddpg", 1, [500], _args(sb3_setup="table2"))
    assert model.buffer_size == 500 and model.tau == 0.001
    sigma = model.action_noise._sigma
    assert sigma.shape == (2 * tubes.n_tubes,) and len(set(np.round(sigma, 9))) == 2  # rotation and extension sigmas differ


@pytest.mark.parametrize("pair, words", [("foo=1", "not one of"), ("tau=abc", "'abc' is not a valid tau"),
                                         ("net_arch=64,x", "not a valid net_arch"), ("gamma", "not a valid gamma")])
def test_bad_sb3_overrides_are_refused_naming_the_key(pair, words):
    bench = _script("sample_efficiency")
    with pytest.raises(SystemExit, match=words):
        bench.parse_sb3_overrides([pair])


def _report(path: Path, learner: str, seed: int, rates: dict, **fields) -> Path:
    rows = [{"learner": learner, "seed": seed, "budget": b, "env_steps": b, "cpu_s": 1.0, "success_rate": r, "mean_error_mm": 1.0,
             "median_error_mm": 1.0, "held_success_rate": r} for b, r in rates.items()]
    path.write_text(json.dumps({"tubes": "paper2", "rows": rows, **fields}))
    return path


def test_peer_report_gives_mean_and_seed_range_per_setup_and_draws_the_figure(tmp_path):
    report = _script("peer_report")
    files = [_report(tmp_path / "a.json", "sb3-td3", 1, {50_000: 0.10, 100_000: 0.30}, sb3_setup="zoo", sb3_normalize=True,
                     sb3_overrides={"net_arch": [128, 128]}),
             _report(tmp_path / "b.json", "sb3-td3", 2, {50_000: 0.20, 100_000: 0.50}, sb3_setup="zoo", sb3_normalize=True,
                     sb3_overrides={"net_arch": [128, 128]}),
             _report(tmp_path / "c.json", "ours", 1, {50_000: 0.70, 100_000: 0.99}, ours_recipe="auto", budgets=[50_000, 100_000]),
             _report(tmp_path / "d.json", "ours", 1, {50_000: 0.98}, ours_recipe="auto", budgets=[50_000])]
    out, png = tmp_path / "table.md", tmp_path / "peers.png"
    assert report.main([*map(str, files), "--out", str(out), "--plot", str(png)]) == 0
    lines = out.read_text().splitlines()
    # ours first; a 50k-step run is its own row, not the 50k point of the 100k-step run
    assert lines[2] == "| ours (auto, 100k-step run) | 1 | 70.0 % | 99.0 % |"
    assert lines[3] == "| ours (auto, 50k-step run) | 1 | 98.0 % | - |"
    assert lines[4] == "| sb3-td3 zoo+norm net_arch=128,128 | 1,2 | 15.0 % (10.0-20.0) | 40.0 % (30.0-50.0) |"
    assert png.stat().st_size > 10_000


def test_peer_report_refuses_files_of_different_tube_sets(tmp_path):
    report = _script("peer_report")
    a = _report(tmp_path / "a.json", "ours", 1, {50_000: 0.5})
    b = tmp_path / "b.json"
    b.write_text(json.dumps({**json.loads(a.read_text()), "tubes": "paper3"}))
    with pytest.raises(SystemExit, match="mix tube sets"):
        report.main([str(a), str(b)])


def test_ours_overrides_are_typed_trainconfig_fields_and_unknown_fields_are_refused():
    bench = _script("sample_efficiency")
    assert bench.parse_overrides(["tolerance_decay_steps=90000", "twin-critics=false", "action_l2=0.2"]) == {
        "tolerance_decay_steps": 90_000, "twin_critics": False, "action_l2": 0.2}
    with pytest.raises(SystemExit, match="--ours 'hidden_units=3': not one of"):
        bench.parse_overrides(["hidden_units=3"])
    with pytest.raises(SystemExit, match="'x' is not a valid total_steps"):
        bench.parse_overrides(["total_steps=x"])


def test_the_benchmark_writes_its_json_after_every_budget(tmp_path, monkeypatch):
    bench = _script("sample_efficiency")
    out = tmp_path / "run.json"
    monkeypatch.setattr("sys.argv", ["sample_efficiency.py", "--learners", "sb3-td3", "--sb3-setup", "zoo", "--budgets", "200,400",
                                     "--sb3", "net_arch=16,16", "--sb3", "learning_starts=160", "--sb3", "batch_size=32",
                                     "--eval-goals", "4", "--json", str(out)])
    written = []
    real = bench.write_json
    monkeypatch.setattr(bench, "write_json", lambda *a: (real(*a), written.append(json.loads(out.read_text()))))
    assert bench.main() == 0
    assert [len(r["rows"]) for r in written] == [1, 2, 2]  # after each budget, then the final write
    assert [r["complete"] for r in written] == [False, True, True]
    assert written[-1]["sb3_overrides"] == {"net_arch": [16, 16], "learning_starts": 160, "batch_size": 32}
    assert [row["budget"] for row in written[-1]["rows"]] == [200, 400]
