"""Malformed, truncated and booby-trapped checkpoints, policy files and replay files (hypothesis):
each is refused with one error naming the file, nothing in it runs, and nothing altered is accepted."""

from __future__ import annotations

import os
import pickle
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest
import torch
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from ctr_policy.learning import train as train_module
from ctr_policy.learning.checkpoint_io import CheckpointError
from ctr_policy.learning.export_policy import main as export_main
from ctr_policy.deploy.policy_io import PolicyFileError, load_policy
from ctr_policy.learning.train import Trainer

from ctr_policy.testing.policy_factories import small_train_config, trainer_with_saves

pytestmark = pytest.mark.timeout(180)
MARKER = Path("/tmp/ctr_policy_fuzz_pwned")


class Booby:
    """Unpickling this would create MARKER (os.system in the loader's process)."""

    def __reduce__(self):
        return (os.system, (f"touch {MARKER}",))


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("saved") / "run"
    trainer_with_saves(out, saves=2)
    return out


def copy_run(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst, symlinks=True)
    return dst


def mutate(data: bytes, draw) -> bytes:
    raw = bytearray(data)
    mode = draw(st.sampled_from(["truncate", "flip", "garbage", "splice"]))
    if mode == "truncate":
        return bytes(raw[: draw(st.integers(0, len(raw) - 1))])
    if mode == "flip":
        for _ in range(draw(st.integers(1, 6))):
            i = draw(st.integers(0, len(raw) - 1))
            raw[i] ^= draw(st.integers(1, 255))
        return bytes(raw)
    if mode == "garbage":
        return draw(st.binary(min_size=0, max_size=300))
    i = draw(st.integers(0, len(raw)))
    return bytes(raw[:i]) + draw(st.binary(min_size=1, max_size=40)) + bytes(raw[i:])


def same_json(a: bytes, b: bytes) -> bool:
    """True when both byte strings parse as JSON to the same value."""
    import json

    try:
        return json.loads(a) == json.loads(b)
    except ValueError:  # UnicodeDecodeError is a ValueError too
        return False


def no_torch_advice(message: str) -> None:
    assert "weights_only" not in message and "Traceback" not in message


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data(), which=st.sampled_from(["checkpoint.pt", "replay.npz", "manifest.json"]))
def test_fuzz_resume_from_damaged_unit_files_is_refused(saved_run, tmp_path_factory, data, which):
    run = copy_run(saved_run, tmp_path_factory.mktemp("fz") / "run")
    target = run / "checkpoints" / "current" / which
    original = target.read_bytes()
    damaged = mutate(original, data.draw)
    if damaged == original or (which == "manifest.json" and same_json(damaged, original)):
        return  # not damage: the same bytes, or a manifest that still says the same (a trailing newline cut off)
    target.write_bytes(damaged)
    trainer = Trainer(small_train_config(run))
    with pytest.raises(CheckpointError) as info:
        trainer.load_checkpoint()
    assert str(run) in str(info.value)
    no_torch_advice(str(info.value))


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_damaged_policy_files_are_refused_or_identical(saved_run, tmp_path_factory, data):
    """A policy file written by save_policy carries a sha256 of its content: altered bytes never load
    as different weights."""
    original = (saved_run / "policy.pt").read_bytes()
    good = load_policy(saved_run / "policy.pt")
    path = tmp_path_factory.mktemp("pol") / "policy.pt"
    path.write_bytes(mutate(original, data.draw))
    try:
        policy = load_policy(path)
    except PolicyFileError as exc:
        assert str(path) in str(exc)
        no_torch_advice(str(exc))
    else:  # bytes that torch ignores (zip padding, comments): the content must be the same
        for key, value in good.actor.state_dict().items():
            torch.testing.assert_close(policy.actor.state_dict()[key], value, rtol=0, atol=0)


def test_booby_trapped_files_run_nothing_and_are_refused_by_name(saved_run, tmp_path):
    MARKER.unlink(missing_ok=True)
    evil_policy = tmp_path / "evil_policy.pt"
    torch.save({"format": "ctr_policy.policy/1", "actor": Booby()}, evil_policy)
    with pytest.raises(PolicyFileError, match=r"evil_policy\.pt.*posix\.system.*nothing in it was executed") as info:
        load_policy(evil_policy)
    no_torch_advice(str(info.value))
    raw_pickle = tmp_path / "raw.pt"
    raw_pickle.write_bytes(pickle.dumps(Booby()))
    with pytest.raises(PolicyFileError, match="no zip archive"):
        load_policy(raw_pickle)

    run = copy_run(saved_run, tmp_path / "run")
    unit = run / "checkpoints" / "current"
    torch.save({"agent": Booby()}, unit / "checkpoint.pt")
    with pytest.raises(CheckpointError, match="sha256|size"):  # the manifest catches a replaced file first
        Trainer(small_train_config(run)).load_checkpoint()
    # a run folder of the earlier layout has no manifest: the safe loader refuses the pickle itself
    legacy = tmp_path / "legacy"
    legacy.mkdir()
    shutil.copy(unit / "checkpoint.pt", legacy / "checkpoint.pt")
    shutil.copy(unit / "replay.npz", legacy / "replay.npz")
    with pytest.raises(CheckpointError, match=r"legacy/checkpoint\.pt.*not plain data") as info:
        Trainer(small_train_config(legacy)).load_checkpoint()
    no_torch_advice(str(info.value))
    # a replay.npz holding an object array (pickled) is refused without unpickling
    shutil.copy(saved_run / "checkpoints" / "current" / "checkpoint.pt", legacy / "checkpoint.pt")
    np.savez(legacy / "replay.npz", obs=np.array([Booby()], dtype=object), achieved=np.zeros(1), goal=np.zeros(1),
             action=np.zeros(1), meta=np.zeros(3, np.int64))
    with pytest.raises(CheckpointError, match=r"replay .*replay\.npz"):
        Trainer(small_train_config(legacy)).load_checkpoint()
    assert not MARKER.exists()


def test_entry_points_print_one_line_errors(saved_run, tmp_path, capsys):
    run = copy_run(saved_run, tmp_path / "run")
    (run / "checkpoints" / "current" / "checkpoint.pt").write_bytes(b"PK\x03\x04 truncated")
    assert train_module.main(["--tubes", "paper2", "--out-dir", str(run), "--resume", "--total-steps", "10",
                              "--episode-steps", "5", "--no-progress"]) == 2
    err = capsys.readouterr().err
    # the first line names the recipe the options started from (issue #32), the error is the one line after it
    first, *rest = err.strip().splitlines()
    assert first.startswith("train: recipe ") and len(rest) == 1
    assert rest[0].startswith("error: checkpoint") and "checkpoint.pt" in err and "Traceback" not in err
    assert export_main([str(run)]) == 2
    assert "checkpoint.pt" in capsys.readouterr().err
    assert export_main([str(tmp_path / "nothing")]) == 2
    assert "file not found" in capsys.readouterr().err


def test_replay_with_wrong_shapes_or_nan_is_refused_naming_the_field(saved_run, tmp_path):
    for change, field in ((lambda a: a.update(obs=a["obs"][:, :, :3]), "'obs' has shape"),
                          (lambda a: a["goal"].__setitem__((0, 0, 0), np.nan), "'goal' holds 1 non-finite"),
                          (lambda a: a.pop("meta"), "'meta' is missing"),
                          (lambda a: a.update(meta=np.array([99, 0, 99])), "'meta' inconsistent")):
        legacy = tmp_path / f"legacy{len(list(tmp_path.iterdir()))}"
        legacy.mkdir()
        unit = saved_run / "checkpoints" / "current"
        shutil.copy(unit / "checkpoint.pt", legacy / "checkpoint.pt")
        with np.load(unit / "replay.npz") as npz:
            arrays = {k: npz[k].copy() for k in npz.files}
        change(arrays)
        np.savez(legacy / "replay.npz", **arrays)
        with pytest.raises(CheckpointError, match=field):
            Trainer(small_train_config(legacy)).load_checkpoint()


def test_zip_container_without_data_is_refused(tmp_path):
    path = tmp_path / "empty_zip.pt"
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("x/data.pkl", b"")
    with pytest.raises(PolicyFileError, match="empty_zip.pt"):
        load_policy(path)
