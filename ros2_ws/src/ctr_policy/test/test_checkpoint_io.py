"""Checkpoint + replay + policy as one atomic unit: a crash at any point of a save leaves a consistent
resume; SIGKILLed savers (real subprocesses) never ratchet the replay ahead; bad files are refused."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import torch

from ctr_policy.learning import checkpoint_io
from ctr_policy.learning.checkpoint_io import CheckpointError
from ctr_policy.deploy.file_checks import NonFiniteError
from ctr_policy.learning.train import Trainer
from ctr_policy.testing.policy_factories import small_train_config, trainer_with_saves
from ctr_sim.testing import python_env

pytestmark = pytest.mark.timeout(120)


def resumed(out_dir: Path) -> Trainer:
    trainer = Trainer(small_train_config(out_dir))
    assert trainer.load_checkpoint()
    return trainer


class Crash(Exception):
    pass


def test_a_crash_at_every_step_of_a_save_leaves_the_previous_or_the_new_unit(tmp_path, monkeypatch):
    """Each file operation of save_unit (write, fsync, rename, symlink) is made to fail in turn."""
    out = tmp_path / "run"
    trainer = trainer_with_saves(out)
    before = trainer.episodes
    real = {name: getattr(os, name) for name in ("rename", "replace", "symlink")}
    real_fsync, real_save, real_savez = checkpoint_io._fsync, torch.save, np.savez
    outcomes = []
    for crash_at in range(1, 100):
        calls = [0]

        def step(fn):
            def wrapped(*args, **kwargs):
                calls[0] += 1
                if calls[0] == crash_at:
                    raise Crash(f"step {crash_at}")
                return fn(*args, **kwargs)
            return wrapped

        for name, fn in real.items():
            monkeypatch.setattr(os, name, step(fn))
        monkeypatch.setattr(checkpoint_io, "_fsync", step(real_fsync))
        monkeypatch.setattr(torch, "save", step(real_save))
        monkeypatch.setattr(np, "savez", step(real_savez))
        trainer.collect_episodes()
        try:
            trainer.save_checkpoint()
            crashed = False
        except Crash:
            crashed = True
        finally:
            monkeypatch.undo()
        back = resumed(out)
        # consistent: the checkpoint and the replay buffer come from the same save
        assert back.episodes == back.buffer.episodes_added, (crash_at, back.episodes, back.buffer.episodes_added)
        assert back.episodes in (before, trainer.episodes), crash_at
        outcomes.append(back.episodes == trainer.episodes)
        if not crashed:
            break
        before = back.episodes
        trainer = back
    assert len(outcomes) > 10 and not all(outcomes[:-1]) and outcomes[-1]  # crashes were injected, some before the commit
    assert any(outcomes[:-1])  # and some after it (cleanup steps): the new unit was already current
    # the next save cleans what the crashes left behind
    trainer.collect_episodes()
    trainer.save_checkpoint()
    assert sorted(p.name for p in (out / "checkpoints").iterdir()) == sorted(["current", os.readlink(out / "checkpoints" / "current")])
    assert not [p for p in out.iterdir() if p.name.endswith(".tmp") or ".tmp." in p.name]


SAVER = textwrap.dedent("""
    import sys
    from pathlib import Path
    from ctr_policy.testing.policy_factories import small_train_config
    from ctr_policy.learning.train import Trainer
    trainer = Trainer(small_train_config(Path(sys.argv[1])))
    trainer.out_dir.mkdir(parents=True, exist_ok=True)
    if trainer.load_checkpoint():
        print("resumed", trainer.episodes, flush=True)
    while True:
        trainer.collect_episodes()
        trainer.save_checkpoint()
        print("saved", trainer.episodes, flush=True)
""")


def test_sigkill_during_saves_never_leaves_replay_ahead_of_the_checkpoint(tmp_path):
    """A real process saving in a loop, killed with SIGKILL mid-run twice; each restart resumes
    a consistent unit (no ratchet) and the resumed count never goes back."""
    out = tmp_path / "run"
    script = tmp_path / "saver.py"
    script.write_text(SAVER)
    last = 0
    rng = np.random.default_rng(0)
    for _ in range(2):
        proc = subprocess.Popen([sys.executable, str(script), str(out)], env=python_env(), stdout=subprocess.PIPE, text=True)
        try:
            saves = 0
            wanted = 2 + int(rng.integers(0, 4))
            for line in proc.stdout:  # wait for events: the saves the process reports
                if line.startswith("resumed"):
                    assert int(line.split()[1]) >= last
                if line.startswith("saved"):
                    saves += 1
                    if saves == wanted:
                        break
            # kill while the next save is probably in progress (the file operations take most of the loop)
            proc.send_signal(signal.SIGKILL)
            proc.wait(timeout=30)
        finally:
            if proc.poll() is None:
                proc.kill()
        back = resumed(out)
        assert back.episodes == back.buffer.episodes_added
        assert back.episodes >= last
        last = back.episodes
    assert last >= 2 * 2 * 2


def test_resume_refuses_a_manifest_mismatch_naming_the_file(tmp_path):
    out = tmp_path / "run"
    trainer_with_saves(out)
    replay = out / "checkpoints" / "current" / "replay.npz"
    data = bytearray(replay.read_bytes())
    data[len(data) // 2] ^= 0xFF
    replay.write_bytes(bytes(data))
    with pytest.raises(CheckpointError, match="replay.npz.*sha256"):
        resumed(out)
    replay.write_bytes(bytes(data[:100]))
    with pytest.raises(CheckpointError, match="replay.npz.*size"):
        resumed(out)
    (out / "checkpoints" / "current" / "checkpoint.pt").unlink()
    with pytest.raises(CheckpointError, match="checkpoint.pt.*not found"):
        resumed(out)


def test_resume_refuses_an_edited_manifest_naming_it(tmp_path):
    """Found by test_file_fuzz: a manifest whose 'format' or 'info' was changed but stayed valid JSON was accepted."""
    import json

    out = tmp_path / "run"
    trainer_with_saves(out)
    manifest_path = out / "checkpoints" / "current" / "manifest.json"
    original = json.loads(manifest_path.read_text())
    for edit in ({"format": "ctr_policy.checkpoint/9"}, {"info": {**original["info"], "env_steps": 1}}):
        manifest_path.write_text(json.dumps({**original, **edit}))
        with pytest.raises(CheckpointError, match="manifest.json.*(format|manifest_sha256)"):
            resumed(out)
    manifest_path.write_text(json.dumps(original))
    assert resumed(out).env_steps > 0


def test_resume_with_other_training_options_is_refused_naming_them(tmp_path):
    """A resume continues the saved run: another learning option (here the goal stream and the learning rate)
    would silently change what the rest of the run learns, so it is refused with the fields named and nothing
    loaded; where and how it runs (out_dir, threads, progress) may change."""
    import dataclasses
    import shutil

    out = tmp_path / "run"
    steps = trainer_with_saves(out).env_steps
    for change, pattern in (({"workspace_goal_fraction": 0.5}, "workspace_goal_fraction 0.0 -> 0.5"),
                            ({"learning_rate": 5e-4, "seed": 2}, "learning_rate 0.001 -> 0.0005, seed 1 -> 2")):
        trainer = Trainer(dataclasses.replace(small_train_config(out), **change))
        with pytest.raises(CheckpointError, match=f"checkpoint.pt.*other training options.*{pattern}"):
            trainer.load_checkpoint()
        assert trainer.env_steps == 0
    moved = tmp_path / "moved"
    shutil.copytree(out, moved, symlinks=True)
    trainer = Trainer(dataclasses.replace(small_train_config(moved), threads=2, progress=True, resume=True))
    assert trainer.load_checkpoint() and trainer.env_steps == steps


def test_legacy_layout_with_replay_ahead_is_refused(tmp_path):
    """The files of two different saves in the earlier flat layout: refused, not silently resumed."""
    out = tmp_path / "run"
    trainer = trainer_with_saves(out)
    unit = out / "checkpoints" / "current"
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    (legacy / "checkpoint.pt").write_bytes((unit / "checkpoint.pt").read_bytes())
    trainer.collect_episodes()
    trainer.save_checkpoint()
    (legacy / "replay.npz").write_bytes((out / "checkpoints" / "current" / "replay.npz").read_bytes())
    with pytest.raises(CheckpointError, match="episodes added"):
        resumed(legacy)


def test_non_finite_tensors_are_never_saved(tmp_path):
    out = tmp_path / "run"
    trainer = trainer_with_saves(out)
    good = (out / "checkpoint.pt").resolve()
    trainer.agent.features.obs_norm.mean[0] = float("nan")
    with pytest.raises(NonFiniteError, match=r"features\.obs\.mean"):
        trainer.save_checkpoint()
    assert (out / "checkpoint.pt").resolve() == good  # the previous unit stays current
    trainer = trainer_with_saves(tmp_path / "run2")
    trainer.buffer.obs[0, 0, 0] = float("inf")
    with pytest.raises(NonFiniteError, match=r"replay\.obs"):
        trainer.save_checkpoint()
