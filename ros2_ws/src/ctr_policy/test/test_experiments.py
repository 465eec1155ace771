"""Experiment grids: the grid file, cell identity, the Optuna work queue (claims, heartbeat, retry),
workers that really train and resume, and the report's one-rollout tolerance sweep."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

optuna = pytest.importorskip("optuna")

from ctr_policy.learning.config import TrainConfig, config_from_args  # noqa: E402
from ctr_policy.experiments import queue  # noqa: E402
from ctr_policy.experiments.grid import GridError, load_grid  # noqa: E402
from ctr_sim.testing import python_env, wait_until  # noqa: E402

REPO = Path(__file__).resolve().parents[4]
PAPER_STUDY = REPO / "experiments" / "paper_study.yaml"
# a training of a few seconds: 50-step episodes of 4 robots, small networks, 3 evaluations of 10 goals
TINY_OPTIONS = ("eval_goals: 10, warmup_steps: 400, num_envs: 4, episode_steps: 50, batch_size: 32, hidden_sizes: '32,32', "
                "buffer_size: 5000, checkpoint_interval: 400")
TINY_BASE = "{total_steps: 1200, eval_interval: 400, " + TINY_OPTIONS + "}"


def write_grid(tmp_path: Path, body: str, name: str = "grid.yaml") -> Path:
    path = tmp_path / name
    path.write_text(textwrap.dedent(body))
    return path


def tiny_grid(tmp_path: Path, seeds=(1, 2)) -> Path:
    return write_grid(tmp_path, f"""
        name: tiny
        runs_dir: {tmp_path / 'runs'}
        base: {TINY_BASE}
        blocks:
          a:
            vary: {{seed: {list(seeds)}}}
        """)


# ----------------------------------------------------------------------------- grid file
def test_shipped_grid_parses_with_shared_cells():
    grid = load_grid(PAPER_STUDY)
    cells = grid.cells()
    assert len(cells) == 36 + 6  # 4 types x 3 tube sets x 3 seeds, plus linear and constant x 3 seeds
    shared = [c for c in cells if set(c.blocks) == {"exploration", "curriculum"}]
    assert len(shared) == 3 and all(c.value("noise_type") == "type4" and c.value("tubes") == "paper2" for c in shared)
    assert len({c.key for c in cells}) == len(cells)
    constant = grid.block_cells("curriculum_constant")
    assert {c.value("tolerance_initial_mm") for c in constant} == {1.0}


def test_cell_key_ignores_options_left_at_their_default(tmp_path):
    explicit = write_grid(tmp_path, f"""
        name: g
        base: {TINY_BASE}
        blocks:
          a: {{set: {{tolerance_schedule: exponential, noise_type: type4}}, vary: {{seed: [3]}}}}
        """, "a.yaml")
    implicit = write_grid(tmp_path, f"""
        name: g
        base: {TINY_BASE}
        blocks:
          b: {{vary: {{seed: [3]}}}}
        """, "b.yaml")
    (a,), (b,) = load_grid(explicit).cells(), load_grid(implicit).cells()
    assert a.key == b.key and a.key.startswith("paper2-type4-exponential-seed3-")
    other = load_grid(write_grid(tmp_path, f"name: g\nbase: {TINY_BASE}\nblocks: {{c: {{vary: {{seed: [4]}}}}}}\n", "c.yaml")).cells()[0]
    assert other.key != a.key


def test_train_argv_round_trips_to_the_cell_config(tmp_path):
    grid = load_grid(PAPER_STUDY, tmp_path)
    for cell in grid.cells()[::7]:
        argv = grid.train_argv(cell)
        parsed = config_from_args(argv)
        assert parsed == TrainConfig(**{**dict(cell.overrides), "out_dir": str(grid.cell_dir(cell)), "resume": True, "progress": False, "threads": 1})


@pytest.mark.parametrize("body, field", [
    ("name: g\nblocks: {a: {vary: {seeds: [1]}}}\n", "blocks.a.vary.seeds"),
    ("name: g\nblocks: {a: {vary: {seed: 3}}}\n", "blocks.a.vary.seed"),
    ("name: g\nblocks: {a: {vary: {seed: []}}}\n", "blocks.a.vary.seed"),
    ("name: g\nbase: {total_steps: lots}\nblocks: {a: {vary: {seed: [1]}}}\n", "base.total_steps"),
    ("name: g\nbase: {out_dir: x}\nblocks: {a: {vary: {seed: [1]}}}\n", "base.out_dir"),
    ("name: g\nblocks: {a: {vary: {noise_type: [type9]}}}\n", "--noise-type"),
    ("name: g\nblocks: {}\n", "blocks"),
    ("name: g\nblocks: {a: {vary: {seed: [1]}, other: 1}}\n", "blocks.a"),
    ("name: ''\nblocks: {a: {vary: {seed: [1]}}}\n", "name"),
    ("[1, 2]\n", "mapping"),
    ("name: g\nblocks: {a: {vary: {seed: [1]}}\n", "YAML"),
    ("name: g\nextra: 1\nblocks: {a: {vary: {seed: [1]}}}\n", "unknown keys"),
])
def test_malformed_grid_files_name_the_field(tmp_path, body, field):
    with pytest.raises(GridError, match=field.replace(".", r"\.").replace("[", r"\[")):
        load_grid(write_grid(tmp_path, body))


def test_cli_reports_a_bad_grid_with_exit_code_2(tmp_path, capsys):
    from ctr_policy.experiments.__main__ import main

    assert main(["status", str(write_grid(tmp_path, "name: g\nblocks: {a: {vary: {seeds: [1]}}}\n"))]) == 2
    assert "blocks.a.vary.seeds" in capsys.readouterr().err


# ----------------------------------------------------------------------------- queue
def test_each_cell_is_claimed_once_and_enqueueing_is_idempotent(tmp_path):
    grid = load_grid(tiny_grid(tmp_path, seeds=(1, 2, 3)))
    study = queue.open_study(grid)
    assert queue.enqueue_cells(study, grid) == 3
    assert queue.enqueue_cells(study, grid) == 0
    claims = [queue.claim_next(study, f"w{i}") for i in range(4)]
    assert claims[3] is None
    assert sorted(c.cell_key for c in claims[:3]) == sorted(c.key for c in grid.cells())
    assert all(study._storage.get_trial(c.trial_id).user_attrs["worker"] == f"w{i}" for i, c in enumerate(claims[:3]))


_CLAIM_AT_ONCE = """
import json, sys, time
from ctr_policy.experiments import queue
from ctr_policy.experiments.grid import load_grid
grid_path, start_at, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
grid = load_grid(grid_path)
study = queue.open_study(grid)
while time.time() < start_at:  # every process reaches the claim at the same moment
    pass
claim = queue.claim_next(study, out)
with open(out, "w") as f:
    json.dump(None if claim is None else claim.trial_id, f)
"""


def test_workers_that_claim_at_the_same_moment_never_share_a_cell(tmp_path):
    """A grid's workers start together and all claim at once (on 2026-12-21 two of them took the
    same first cell of a SQLite queue: Optuna's SELECT ... FOR UPDATE is a no-op on SQLite)."""
    import time

    grid_file = tiny_grid(tmp_path, seeds=(1, 2, 3, 4, 5, 6))
    grid = load_grid(grid_file)
    study = queue.open_study(grid)
    assert queue.enqueue_cells(study, grid) == 6
    script = tmp_path / "claim.py"
    script.write_text(_CLAIM_AT_ONCE)
    start_at = time.time() + 6.0
    outs = [tmp_path / f"claim{i}.json" for i in range(6)]
    procs = [subprocess.Popen([sys.executable, str(script), str(grid_file), str(start_at), str(out)], env=python_env())
             for out in outs]
    assert [p.wait(timeout=120) for p in procs] == [0] * len(procs)
    taken = [json.loads(out.read_text()) for out in outs]
    claimed = [t for t in taken if t is not None]
    assert len(claimed) == len(set(claimed)), f"one trial claimed by several workers: {taken}"
    running = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.RUNNING,))
    assert len(running) == len(claimed)


def test_a_stale_claim_is_failed_and_queued_again(tmp_path):
    grid = load_grid(tiny_grid(tmp_path, seeds=(1,)))
    study = queue.open_study(grid, heartbeat_interval_s=1, grace_period_s=1)
    queue.enqueue_cells(study, grid)
    first = queue.claim_next(study, "dead")
    assert first is not None and queue.claim_next(study, "alive") is None  # the only cell is held (and fresh)
    # the holder never beats again: after the grace period the next claimant fails it and takes its copy
    retry = []
    wait_until(lambda: retry.append(queue.claim_next(study, "alive")) or retry[-1] is not None, 30,
               "the stale claim to be failed and its cell claimed again", interval_s=0.5)
    assert retry[-1].cell_key == first.cell_key and retry[-1].trial_id != first.trial_id
    assert study._storage.get_trial(first.trial_id).state == optuna.trial.TrialState.FAIL


# ----------------------------------------------------------------------------- workers
@pytest.mark.timeout(300)
def test_a_worker_trains_cells_that_a_grown_grid_file_added_after_it_started(tmp_path):
    """A second `run` of a grown grid file enqueues new cells; a worker that read the file before
    re-reads it instead of failing them. A cell of no version of the file is still failed."""
    from ctr_policy.experiments.runner import work

    path = tiny_grid(tmp_path, seeds=(1,))
    old = load_grid(path)
    study = queue.open_study(old)
    queue.enqueue_cells(study, old)
    tiny_grid(tmp_path, seeds=(1, 2))  # the file grows ...
    grown = load_grid(path)
    assert queue.enqueue_cells(study, grown) == 1  # ... and its new cell is queued
    study.enqueue_trial({}, user_attrs={"cell": "no-such-cell-00000000", "blocks": ["a"]})
    assert work(old, worker="old-reader") == 2  # the worker still holds the old grid
    states = {t.user_attrs["cell"]: t.state for t in queue.open_study(grown).get_trials()}
    assert all(states[cell.key] == optuna.trial.TrialState.COMPLETE for cell in grown.cells()), states
    assert states["no-such-cell-00000000"] == optuna.trial.TrialState.FAIL


@pytest.mark.timeout(600)
def test_local_workers_train_every_cell_and_a_rerun_skips_them(tmp_path):
    path = tiny_grid(tmp_path)
    run = [sys.executable, "-m", "ctr_policy.experiments", "run", str(path), "--workers", "2", "--no-progress"]
    done = subprocess.run(run, env=python_env(), capture_output=True, text=True, timeout=500)
    assert done.returncode == 0, done.stderr[-2000:]
    grid = load_grid(path)
    for cell in grid.cells():
        folder = grid.cell_dir(cell)
        assert grid.is_done(cell)
        assert json.loads((folder / "summary.json").read_text())["env_steps"] >= 1200
        assert (folder / "policy.pt").exists() and (folder / "progress.csv").exists()
        assert json.loads((folder / "cell.json").read_text())["key"] == cell.key
    complete = [t for t in queue.open_study(grid).get_trials() if t.state == optuna.trial.TrialState.COMPLETE]
    # every cell trained exactly once, each by a worker that put its name on the claim
    assert sorted(t.user_attrs["cell"] for t in complete) == sorted(cell.key for cell in grid.cells())
    assert all(t.user_attrs.get("worker") for t in complete)
    again = subprocess.run(run, env=python_env(), capture_output=True, text=True, timeout=120)
    assert again.returncode == 0 and "0 newly queued" in again.stderr


@pytest.mark.timeout(600)
def test_a_killed_worker_s_cell_resumes_from_its_checkpoint(tmp_path):
    path = write_grid(tmp_path, f"""
        name: kill
        runs_dir: {tmp_path / 'runs'}
        base: {{total_steps: 3200, eval_interval: 400, {TINY_OPTIONS}}}
        blocks: {{a: {{vary: {{seed: [1]}}}}}}
        """)
    grid = load_grid(path)
    (cell,) = grid.cells()
    study = queue.open_study(grid)
    queue.enqueue_cells(study, grid)
    worker = subprocess.Popen([sys.executable, "-m", "ctr_policy.experiments", "worker", str(path), "--name", "doomed"], env=python_env(),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    current = grid.cell_dir(cell) / "checkpoints" / "current"  # the commit point of a finished checkpoint unit
    try:
        # a finished checkpoint, not just a unit being written (killed then, there was nothing to resume)
        wait_until(current.is_symlink, 300, "a finished checkpoint of the worker's cell", [worker], interval_s=0.2)
    finally:
        worker.send_signal(signal.SIGKILL)
        worker.wait()
    # the trainer got SIGINT from the kernel when its worker died, and stops after a checkpoint
    log = grid.cell_dir(cell) / "train.log"
    wait_until(lambda: "interrupted: writing checkpoint" in log.read_text(), 60, lambda: f"the trainer to stop at a checkpoint\n{log.read_text()}",
               interval_s=0.2)
    assert not grid.is_done(cell)
    # a new worker fails the stale claim (short grace period), retries the cell and resumes it
    from ctr_policy.experiments.runner import work

    trained = work(grid, heartbeat_interval_s=1, grace_period_s=2, poll_s=0.5)
    assert trained == 1 and grid.is_done(cell)
    assert "resumed from" in log.read_text()
    states = sorted(t.state.name for t in queue.open_study(grid).get_trials())
    assert states == ["COMPLETE", "FAIL"]


# ----------------------------------------------------------------------------- report
def test_one_rollout_tolerance_sweep_equals_stopping_rollouts():
    from ctr_policy.evaluation.rollout import evaluate_actions
    from ctr_policy.experiments.cell_eval import _load, tolerance_sweep

    policy, tubes = _load(REPO / "ros2_ws" / "src" / "ctr_policy" / "policies" / "paper2.pt")
    sweep = tolerance_sweep(policy, tubes, [0.3, 1.0, 2.0], goals=60, seed=5, step_preset="release")
    for row in sweep["per_tolerance"]:
        direct = evaluate_actions(policy, tubes, goals=60, seed=5, tolerance_m=row["tolerance_mm"] * 1e-3)
        assert row["success_rate"] == direct["success_rate"]
        assert row["mean_error_mm"] == pytest.approx(direct["mean_error_mm"], abs=1e-9)
        assert sweep["settled_mean_error_mm"] == pytest.approx(direct["held_mean_error_mm"], abs=1e-9)
    rates = [r["success_rate"] for r in sweep["per_tolerance"]]
    assert rates == sorted(rates)


def test_stop_errors_take_the_first_error_within_tolerance():
    from ctr_policy.experiments.cell_eval import stop_errors_mm

    errors = np.array([[5.0, 5.0, 0.5], [0.9, 3.0, 0.1], [0.2, 2.5, 0.05]])
    assert stop_errors_mm(errors, 1.0).tolist() == [0.9, 2.5, 0.5]
    assert stop_errors_mm(errors, 0.1).tolist() == [0.2, 2.5, 0.1]


# ----------------------------------------------------------------------------- config checks shared with the grid
@pytest.mark.parametrize("field, value, flag", [("noise_type", "type9", "--noise-type"), ("tolerance_schedule", "cosine", "--tolerance-schedule"),
                                                ("policy_delay", 0, "--policy-delay"), ("total_steps", 0, "--total-steps")])
def test_a_config_built_in_code_is_checked_like_the_command_line(field, value, flag):
    from ctr_policy.learning.train import Trainer

    with pytest.raises(ValueError, match=flag):
        Trainer(TrainConfig(**{field: value}))
    with pytest.raises(SystemExit):
        config_from_args([flag, str(value)])


def test_train_reads_a_config_file_and_flags_override_it(tmp_path):
    path = tmp_path / "best.json"
    path.write_text(json.dumps({"learning_rate": 0.0005, "seed": 4, "noise_type": "type2"}))
    config = config_from_args(["--config", str(path), "--seed", "9"])
    assert (config.learning_rate, config.seed, config.noise_type) == (0.0005, 9, "type2")
    path.write_text(json.dumps({"learning_rat": 0.1}))
    with pytest.raises(SystemExit):
        config_from_args(["--config", str(path)])


# ----------------------------------------------------------------------------- several machines
@pytest.mark.timeout(600)
def test_two_workers_share_one_grid_through_postgresql(postgres_url, tmp_path):
    """Two worker processes on one PostgreSQL queue (as two machines would be): every cell is
    trained exactly once, and the queue ends with one COMPLETE trial per cell."""
    path = tiny_grid(tmp_path, seeds=(1, 2))
    grid = load_grid(path)
    study = queue.open_study(grid, postgres_url)
    assert queue.enqueue_cells(study, grid) == 2
    workers = [subprocess.Popen([sys.executable, "-m", "ctr_policy.experiments", "worker", str(path), "--storage", postgres_url,
                                 "--name", f"machine{i}"], env=python_env(), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
               for i in range(2)]
    for w in workers:
        _, err = w.communicate(timeout=500)
        assert w.returncode == 0, err[-2000:]
    assert all(grid.is_done(c) for c in grid.cells())
    trials = queue.open_study(grid, postgres_url).get_trials()
    assert sorted(t.user_attrs["cell"] for t in trials) == sorted(c.key for c in grid.cells())
    assert all(t.state == optuna.trial.TrialState.COMPLETE for t in trials)
    assert {t.user_attrs["worker"] for t in trials} <= {"machine0", "machine1"}
    # each cell's log shows a single training from step 0 (nobody trained a cell twice)
    assert all((grid.cell_dir(c) / "train.log").read_text().count("resumed from") == 0 for c in grid.cells())


def test_a_cells_report_evaluation_is_reused_by_policy_content_not_file_time(tmp_path):
    """A fresh clone gives every policy.pt a new modification time: the committed report_eval.json
    still counts (the key is the file's sha256); a different policy is evaluated anew."""
    import os
    import shutil

    from ctr_policy.experiments.cell_eval import evaluate_cell
    from ctr_policy.learning.checkpoint_io import sha256_of

    policies = REPO / "ros2_ws" / "src" / "ctr_policy" / "policies"
    cell = tmp_path / "cell"
    cell.mkdir()
    shutil.copy(policies / "paper2.pt", cell / "policy.pt")
    settings = {"version": 1, "tolerances_mm": [1.0], "goals": 4, "seed": 3, "policy_sha256": sha256_of(cell / "policy.pt")}
    (cell / "report_eval.json").write_text(json.dumps({"settings": settings, "joint": "committed"}))
    os.utime(cell / "policy.pt", (1.0, 1.0))  # as after a clone: another time, the same bytes
    assert evaluate_cell(cell, [1.0], goals=4, seed=3)["joint"] == "committed"
    shutil.copy(policies / "paper3.pt", cell / "policy.pt")  # another policy in the same cell
    fresh = evaluate_cell(cell, [1.0], goals=4, seed=3)
    assert fresh["joint"] != "committed" and fresh["joint"]["per_tolerance"][0]["tolerance_mm"] == 1.0
    assert json.loads((cell / "report_eval.json").read_text())["settings"]["policy_sha256"] == sha256_of(cell / "policy.pt")


def test_the_summary_of_a_screening_grid_has_one_row_per_block_with_its_seeds():
    """A grid whose blocks each change one option (no exploration_block) is summarised by block."""
    from ctr_policy.experiments.report import summary_table

    def row(block, seed, success):
        return {"cell": f"{block}-{seed}", "blocks": block, "tubes": "paper2", "noise_type": "type4", "seed": seed,
                "heldout_success_rate_1mm": success, "heldout_mean_error_mm": 0.8, "settled_success_rate_1mm": 0.9,
                "settled_mean_error_mm": 0.5, "settled_median_error_mm": 0.3, "workspace_success_rate_1mm": 0.85,
                "workspace_settled_mean_error_mm": 1.0, "wall_s": 400}

    rows = [row("recipe", 1, 0.96), row("recipe", 2, 0.98), row("h256", 1, 0.99), row("h256", 2, ""), row("tol08", 1, 0.94)]
    table = summary_table(rows, "blocks", rows)
    body = {line.split("|")[2].strip(): line for line in table[2:]}
    assert set(body) == {"recipe", "h256", "tol08"}
    assert "| 2 | 97.0 % (96.0-98.0)" in body["recipe"]
    assert "| 1 | 99.0 % (99.0-99.0)" in body["h256"]  # an unfinished cell (no held-out figure) is not counted
