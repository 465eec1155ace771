"""``ctr_policy.learning.search``: the search-space / objective / config plumbing, the CLI's errors, one tiny
search on a journal file, and workers sharing one study in a real PostgreSQL server.

The PostgreSQL test starts a throw-away server (``initdb`` + ``pg_ctl``, unix socket only, nothing
on the network) and runs two ``python -m ctr_policy.search`` worker processes on one study:

* pruning is made deterministic by enqueueing (worker A's ``--enqueue``) a known-good trial 0
  and then trial 1 with the same parameters but ``learning_rate=1e-5`` (its actor stays at its
  initial weights); with ``--objective error`` (mean final tip error, continuous) trial 1's first
  evaluation is ~4 mm worse than trial 0's (66 vs 62 mm, seeded runs), and worker B is started
  only once trial 0 is COMPLETE, so the median pruner (``--pruner-startup-trials 1``) always
  prunes trial 1 at its first report;
* once worker B has finished a trial and is inside the next one, it is stopped (SIGSTOP, so that
  it cannot finish the trial while we look); when the server has executed what B had sent
  (no query of B's connections, named by their ``application_name``, still active), B is killed
  with SIGKILL if it is still inside the trial (else resumed and tried again); worker A's
  ``fail_stale_trials`` must mark that trial FAIL after the 3 s grace period (heartbeat every 1 s);
* accounting: ``--n-trials`` counts every trial that was started, the killed one included, so
  when A is done the study holds exactly ``--n-trials`` trials, all COMPLETE, PRUNED or FAIL.
"""

from __future__ import annotations

import dataclasses
import json
import os
import shlex
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import optuna
import pytest
import sqlalchemy
from optuna.distributions import IntDistribution
from optuna.trial import TrialState

from ctr_policy.learning import search
from ctr_policy.learning.config import TrainConfig, config_from_args
from ctr_sim.testing import python_env, wait_until

# a training run of ~1-3 s: 3 evaluations of 20 goals, 50-step episodes, small networks
TINY = ["--total-steps", "1200", "--eval-interval", "400", "--warmup-steps", "400", "--eval-goals", "20", "--num-envs", "4",
        "--episode-steps", "50", "--batch-size", "32", "--hidden-sizes", "32,32", "--buffer-size", "5000"]
GOOD = {"learning_rate": 1e-3, "gamma": 0.99, "tau": 0.01, "random_eps": 0.294, "action_l2": 1.0, "future_k": 4}
HOPELESS = {**GOOD, "learning_rate": 1e-5}

optuna.logging.set_verbosity(optuna.logging.WARNING)


# what reading the study raises while worker A has not created the tables and the study yet
NOT_YET = (KeyError, optuna.exceptions.OptunaError, sqlalchemy.exc.SQLAlchemyError)


def worker_env() -> dict:
    return python_env(OMP_NUM_THREADS="1", MKL_NUM_THREADS="1", MPLBACKEND="Agg")


# --------------------------------------------------------------------------- plumbing (unit)
def test_spaces_are_train_config_fields_and_hold_the_papers_values():
    fields = {f.name: f.default for f in dataclasses.fields(TrainConfig)}
    table2 = search.search_space("table2", "type4")
    assert {"learning_rate", "gamma", "tau", "batch_size", "random_eps", "action_l2"} <= set(table2)
    assert table2["learning_rate"].log and table2["tau"].log
    paper = {"learning_rate": 1e-3, "gamma": 0.95, "tau": 0.001, "batch_size": 256, "buffer_size": 10_000,
             "random_eps": 0.294, "future_k": 4, "hidden_sizes": "128,128,128", "sigma_single": 0.35,
             "sigma_rotation_rad": 0.025, "sigma_extension_m": 0.00065, "param_sigma": 0.24, "ou_sigma_extension_m": 0.00021}
    expected_noise = {"type1": {"sigma_single"}, "type2": {"sigma_rotation_rad", "sigma_extension_m"},
                      "type3": {"param_sigma"}, "type4": {"ou_sigma_extension_m"}}
    for noise_type, names in expected_noise.items():
        assert set(search.search_space("noise", noise_type)) == names
        assert set(search.search_space("all", noise_type)) == set(table2) | names
    for space in [table2, *search.NOISE_SPACES.values()]:
        for name, dist in space.items():
            assert name in fields, name
            value = paper.get(name, fields[name])
            assert dist._contains(dist.to_internal_repr(value)), (name, value)
    # a flag fixes a searched field: it leaves the space
    assert "batch_size" not in search.search_space("table2", "type4", fixed={"batch_size", "seed"})
    with pytest.raises(ValueError, match="--space"):
        search.search_space("bogus", "type4")


def test_objective_values_and_directions():
    evaluation = {"success_rate": 0.75, "mean_error_mm": 1.5, "mean_return": -50.6}
    assert search.objective_value("reward", evaluation) == pytest.approx(50.6)  # the paper's cost
    assert search.objective_value("success", evaluation) == 0.75
    assert search.objective_value("error", evaluation) == 1.5
    assert {k: v[0] for k, v in search.OBJECTIVES.items()} == {"reward": "minimize", "success": "maximize", "error": "minimize"}


def test_trial_config_sets_params_and_run_folder():
    base = TrainConfig(tubes="paper2", total_steps=6000, progress=True, resume=True)
    config = search.trial_config(base, {"learning_rate": 3e-4, "gamma": 0.98}, Path("runs/search/s/trial_3"))
    assert (config.learning_rate, config.gamma, config.total_steps) == (3e-4, 0.98, 6000)
    assert config.out_dir == "runs/search/s/trial_3" and not config.progress and not config.resume


def test_random_draws_depend_on_trial_number_not_worker():
    space = search.search_space("table2", "type2")

    def params(seed, n):
        study = optuna.create_study(sampler=search.TrialSeededRandomSampler(seed))
        study.optimize(lambda t: (search.suggest(t, space), 0.0)[1], n_trials=n)
        return [t.params for t in study.trials]

    first, second = params(11, 3), params(11, 3)
    assert first == second  # two "workers" with the same seed draw the same trial n
    assert first[0] != first[1] and params(12, 1)[0] != first[0]


def test_invalid_config_ends_the_trial_fail_not_the_search(tmp_path):
    study = optuna.create_study()
    objective = search.SearchObjective(TrainConfig(), {"batch_size": IntDistribution(0, 0)}, "reward", tmp_path)
    ran = search.run_worker(study, objective, 2, search.TrialSlot("memory", None, "s"))
    assert ran == 2 and [t.state for t in study.trials] == [TrialState.FAIL] * 2
    assert "--batch-size: must be an integer in [1, " in study.trials[0].user_attrs["fail_reason"]


def test_train_command_round_trips_through_train_cli():
    config = dataclasses.asdict(TrainConfig(learning_rate=3.1622776601683795e-4, twin_critics=False, hidden_sizes="64,64",
                                            noise_type="type2", tubes="paper3"))
    command = search.train_command(config)
    args = shlex.split(command)
    assert args[:3] == ["python", "-m", "ctr_policy.learning.train"] and "--no-twin-critics" in args
    assert dataclasses.asdict(config_from_args(args[3:])) == config


@pytest.mark.parametrize("argv, flag", [
    (["--space", "bogus"], "--space"),
    (["--n-trials", "0"], "--n-trials"),
    (["--storage", "postgresql://me@host:notaport/db"], "--storage"),
    (["--storage", "postgresql//me@host/db"], "--storage"),
    (["--storage", "nosuchdb://me@host/db"], "--storage"),
    (["--storage", "study.sqlite"], "--storage"),
    (["--objective", "speed"], "--objective"),
    (["--heartbeat-interval", "5", "--grace-period", "5"], "--grace-period"),
    (["--batch-size", "0"], "--batch-size"),
    (["--noise-type", "type9", "--space", "noise"], "--noise-type"),
    (["--enqueue", "{not json"], "--enqueue"),
    (["--enqueue", '{"no_such_param": 1}'], "--enqueue"),
    (["--study-name", "a/b"], "--study-name"),
])
def test_bad_flags_exit_2_naming_the_flag(argv, flag, capsys, tmp_path):
    with pytest.raises(SystemExit) as exc:
        search.main([*argv, "--out-dir", str(tmp_path / "out")])
    assert exc.value.code == 2
    assert flag in capsys.readouterr().err


def test_a_study_keeps_its_objective(tmp_path, capsys):
    journal = str(tmp_path / "s.journal")
    search.main(["--storage", journal, "--study-name", "s", "--n-trials", "1", "--timeout", "1e-9", "--no-progress",
                 "--out-dir", str(tmp_path / "out")])  # creates the study (objective reward), starts no trial
    with pytest.raises(SystemExit) as exc:
        search.main(["--storage", journal, "--study-name", "s", "--objective", "success", "--no-progress", "--out-dir", str(tmp_path / "out")])
    assert exc.value.code == 2 and "--objective" in capsys.readouterr().err


@pytest.mark.timeout(180)
def test_journal_search_writes_a_best_config_that_train_reads(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the default storage and out dir: runs/search/<study>[.journal]
    argv = ["--study-name", "tiny", "--n-trials", "2", "--space", "noise", "--noise-type", "type2", "--objective", "reward",
            "--sampler-seed", "1", "--no-prune", "--no-progress", *TINY]
    assert search.main(argv) == 0
    out = tmp_path / "runs/search/tiny"
    assert (tmp_path / "runs/search/tiny.journal").is_file()
    study = optuna.load_study(study_name="tiny", storage=optuna.storages.JournalStorage(
        optuna.storages.journal.JournalFileBackend(str(tmp_path / "runs/search/tiny.journal"))))
    assert [t.state for t in study.trials] == [TrialState.COMPLETE] * 2
    best = study.best_trial
    assert set(best.params) == {"sigma_rotation_rad", "sigma_extension_m"}
    assert best.value == pytest.approx(-best.user_attrs["evaluation"]["mean_return"])
    assert len(best.intermediate_values) == 3 and max(best.intermediate_values) == 1200
    # best_config.json is a training config of the best trial, read by ctr_policy.learning.train --config
    config = config_from_args(["--config", str(out / "best_config.json")])
    assert config.sigma_rotation_rad == best.params["sigma_rotation_rad"] and config.total_steps == 1200
    assert config.noise_type == "type2" and config.out_dir == "" and config.progress
    command = (out / "best_command.txt").read_text().strip()
    assert config_from_args(shlex.split(command)[3:]) == config
    assert "best trial" in capsys.readouterr().out
    # trial runs: kept policies and logs, checkpoints (replay buffers) deleted
    run = out / f"trial_{best.number}"
    assert (run / "progress.csv").is_file() and (run / "policy.pt").is_file() and not (run / "policy.pt").is_symlink()
    assert not (run / "checkpoints").exists() and not (run / "replay.npz").exists()
    # --n-trials is the study's total: a second worker finds it full and runs nothing
    assert search.main(argv) == 0
    assert len(study.get_trials()) == 2
    assert "2 trials: 2 complete" in capsys.readouterr().out


# ----------------------------------------------------------------------- PostgreSQL workers
@pytest.mark.timeout(300)
def test_workers_share_a_postgres_study_prune_and_survive_a_killed_worker(postgres_url, tmp_path):
    n_trials, name = 14, "shared"
    common = [sys.executable, "-m", "ctr_policy.learning.search", "--storage", postgres_url, "--study-name", name,
              "--n-trials", str(n_trials), "--space", "table2", "--objective", "error", "--sampler-seed", "7",
              "--pruner-startup-trials", "1", "--heartbeat-interval", "1", "--grace-period", "3",
              "--out-dir", str(tmp_path / "out"), *TINY]
    url = search.storage_target(postgres_url, name)[1].render_as_string(hide_password=False)
    storage = {}

    def study():
        if "s" not in storage:  # only once worker A has created the tables and the study
            storage["s"] = optuna.storages.RDBStorage(url, skip_table_creation=True)
        return optuna.load_study(study_name=name, storage=storage["s"])

    def trials(states=None, worker=None):
        found = study().get_trials(deepcopy=False, states=states)
        return [t for t in found if worker is None or t.user_attrs.get("worker") == worker]

    logs, procs = {}, []

    def b_connections(state=None) -> int:
        """Worker B's connections to the server (in ``state``: 'active' = a query of B's still being executed)."""
        with storage["s"].engine.connect() as conn:
            return conn.execute(sqlalchemy.text("SELECT count(*) FROM pg_stat_activity WHERE application_name = 'worker_b'"
                                                + (" AND state = :state" if state else "")), {"state": state}).scalar()

    def b_queries_landed():
        return b_connections("active") == 0

    def start(tag, extra=(), storage_url=postgres_url):
        logs[tag] = open(tmp_path / f"worker_{tag}.log", "w")
        argv = [*common, *extra]
        argv[argv.index("--storage") + 1] = storage_url
        proc = subprocess.Popen(argv, env=worker_env(), cwd=tmp_path, stdout=logs[tag], stderr=subprocess.STDOUT)
        procs.append(proc)
        return proc, f"{socket.gethostname()}:{proc.pid}"

    try:
        a, a_id = start("a", ["--enqueue", json.dumps(GOOD), "--enqueue", json.dumps(HOPELESS)])
        wait_until(lambda: [t for t in trials() if t.number == 0 and t.state == TrialState.COMPLETE], 120, "trial 0 to complete", [a],
                   interval_s=0.1, retry_on=NOT_YET)
        b, b_id = start("b", storage_url=f"{postgres_url}&application_name=worker_b")  # B's connections, by name
        wait_until(lambda: trials((TrialState.COMPLETE, TrialState.PRUNED), b_id), 120, "worker B to finish a trial", [a, b],
                   interval_s=0.1)
        assert b_connections() > 0, "worker B's connections do not carry application_name=worker_b"
        # catch B inside a trial: wait until it is in one, freeze it, wait for the server to execute what
        # it had sent (events, not time windows), look, kill
        killed, deadline = None, time.monotonic() + 120
        while killed is None:
            assert time.monotonic() < deadline, "worker B was never caught inside a trial"
            wait_until(lambda: trials((TrialState.RUNNING,), b_id), max(1.0, deadline - time.monotonic()),
                       "worker B to be inside a trial", [b], interval_s=0.02)
            os.kill(b.pid, signal.SIGSTOP)
            try:
                wait_until(b_queries_landed, 10, "the server to execute what worker B sent", interval_s=0.02)
            except AssertionError:  # a query of B waits on a lock that B itself (frozen) holds: another moment
                os.kill(b.pid, signal.SIGCONT)
                continue
            running = trials((TrialState.RUNNING,), b_id)
            if running:
                os.kill(b.pid, signal.SIGKILL)
                b.wait(timeout=30)
                killed = running[0].number
            else:
                os.kill(b.pid, signal.SIGCONT)  # it had just finished the trial: wait for its next one
        # However much of the study is left (B may be caught late, with 0 or 1 trials to go), the survivor
        # marks the dead worker's trial FAIL once its heartbeat is older than the grace period: at its next
        # trial start, or, with the study full, while it waits one grace period (search.close_stale_trials).
        assert len(trials()) <= n_trials
        wait_until(lambda: [t for t in trials((TrialState.FAIL,)) if t.number == killed], 120, f"killed trial {killed} to be FAIL", [a],
                   interval_s=0.1)
        assert a.wait(timeout=150) == 0
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait(timeout=30)
        for fh in logs.values():
            fh.close()
    log_a = (tmp_path / "worker_a.log").read_text()
    done = trials()
    states = {t.number: t.state for t in done}
    # exactly --n-trials trials in the study, all finished (the killed one among the FAIL)
    assert len(done) == n_trials and sorted(states) == list(range(n_trials)), log_a[-3000:]
    assert set(states.values()) <= {TrialState.COMPLETE, TrialState.PRUNED, TrialState.FAIL}
    # deterministic pruning: the enqueued hopeless trial 1 stopped at its first evaluation
    assert states[0] == TrialState.COMPLETE and states[1] == TrialState.PRUNED
    assert done[1].params["learning_rate"] == 1e-5 and list(done[1].intermediate_values) == [400]
    assert done[1].intermediate_values[400] > done[0].intermediate_values[400]
    # both workers ran trials; the killed trial is B's, failed by the heartbeat (not by the objective)
    by_worker = {w: [t.number for t in done if t.user_attrs.get("worker") == w] for w in (a_id, b_id)}
    assert by_worker[a_id] and len(by_worker[b_id]) >= 2 and killed in by_worker[b_id]
    assert {t.user_attrs.get("worker") for t in done} == {a_id, b_id}
    assert states[killed] == TrialState.FAIL and "fail_reason" not in done[killed].user_attrs
    assert not [t for t in done if t.state == TrialState.FAIL and t.number != killed], "no other trial may fail"
    # every trial ran in its own folder; the survivor wrote the best trial as a training config
    assert all((tmp_path / "out" / f"trial_{t.number}" / "config.json").is_file() for t in done if t.state != TrialState.FAIL)
    config = config_from_args(["--config", str(tmp_path / "out" / "best_config.json")])
    best = min((t for t in done if t.state == TrialState.COMPLETE), key=lambda t: t.value)
    assert config.learning_rate == best.params["learning_rate"] and config.total_steps == 1200
    assert f"{n_trials} trials: " in log_a and f"best trial {best.number}" in log_a
