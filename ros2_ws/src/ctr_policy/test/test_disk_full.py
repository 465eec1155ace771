"""Issue #34, class 1: a full disk while recording or checkpointing.

Before: trainer_node and the recorder crashed with chained tracebacks (the checkpoint's top error
``RuntimeError: basic_ios::clear: iostream error``), ``finish()`` failed inside ``close_bag()`` so
the last checkpoint was never tried and ``summary.json`` never written, and a half-written
``checkpoints/step_*.tmp`` kept the disk full. Now: one clear error naming the file, the bag
closed, the previous checkpoint kept current and intact, the summary written, no temporary files,
and a run resumes once space is freed. The trainer and recorder tests need a small tmpfs (root);
the write-wrapper tests (:class:`ctr_policy.testing.small_fs.FullAfter`) run everywhere.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from ctr_policy.learning.checkpoint_io import current_unit, save_unit
from ctr_policy.storage import StorageError
from ctr_policy.testing.small_fs import FullAfter, SmallFsUnavailable, fill, mount_small_fs

pytestmark = pytest.mark.timeout(180)


# --------------------------------------------------------------------------- write wrappers (everywhere)
def _writer(payload: bytes, budget: int | None = None):
    def write(path: Path) -> None:
        with open(path, "wb") as fh:
            (fh if budget is None else FullAfter(fh, budget)).write(payload)
    return write


def test_a_checkpoint_that_does_not_fit_leaves_no_tmp_and_the_previous_unit_current(tmp_path):
    first = save_unit(tmp_path, "step_1", {"checkpoint.pt": _writer(b"a" * 1000), "replay.npz": _writer(b"b" * 1000)})
    with pytest.raises(StorageError) as caught:
        save_unit(tmp_path, "step_2", {"checkpoint.pt": _writer(b"c" * 1000), "replay.npz": _writer(b"d" * 5000, budget=100)})
    message = str(caught.value)
    assert "step_2.tmp/replay.npz" in message and "no space left" in message, message
    assert "Traceback" not in message and caught.value.__cause__ is None
    assert sorted(p.name for p in (tmp_path / "checkpoints").iterdir()) == ["current", "step_1"]
    assert current_unit(tmp_path) == first  # verified against its manifest: intact


def test_torch_s_nameless_write_error_is_named(tmp_path):
    def torch_like(path: Path) -> None:
        path.write_bytes(b"x")
        raise RuntimeError("[enforce fail at inline_container.cc:672] . unexpected pos 64 vs 0")

    with pytest.raises(StorageError) as caught:
        save_unit(tmp_path, "step_1", {"checkpoint.pt": torch_like})
    assert "step_1.tmp/checkpoint.pt" in str(caught.value)
    assert not any((tmp_path / "checkpoints").glob("*.tmp"))


def test_a_bag_that_fills_the_disk_is_closed_with_one_error_naming_it(tmp_path):
    from ctr_policy.bags import BagError, BagWriter

    writer = BagWriter(tmp_path / "bag" / "bag_0.mcap", chunk_size=256, metadata_yaml=True)
    # the disk fills after 4 kB: the mcap writer's stream (and the file the BagWriter closes) take no more
    writer._file = writer._writer._Writer__stream = FullAfter(writer._writer._Writer__stream, 4096)
    writer.add_topic("/t", "std_msgs/msg/String")
    with pytest.raises(BagError) as caught:
        for i in range(10_000):
            writer.write("/t", b"\0\1\0\0" + bytes(f"{i:08d}" * 8, "ascii"))
    assert "bag_0.mcap" in str(caught.value) and "no space left" in str(caught.value) and "ctr bag reindex" in str(caught.value)
    with pytest.raises(BagError):  # the bag takes no more messages
        writer.write("/t", b"\0\1\0\0")
    with pytest.raises(BagError) as at_close:
        writer.close()
    assert at_close.value is caught.value and writer.closed
    writer.close()  # idempotent, quiet


# --------------------------------------------------------------------------- a real full disk (tmpfs, root)
@pytest.fixture
def small_fs(tmp_path):
    try:
        with mount_small_fs(tmp_path / "fs", 4 << 20) as where:
            yield where
    except SmallFsUnavailable as exc:
        pytest.skip(f"no small filesystem: {exc} (the write-wrapper tests above still ran)")


def test_trainer_node_on_a_full_disk_ends_cleanly_and_resumes_once_space_is_freed(ros_context, small_fs):
    sys.path.insert(0, str(Path(__file__).parent))
    from test_trainer_node import run_in_process

    from ctr_policy.learning.checkpoint_io import load_checkpoint_state

    run = small_fs / "run"
    first = run_in_process(ros_context, run, episodes=2, tolerance_decay_steps=300)  # room: one checkpoint, at episode 2
    # (a fixed tolerance decay: the default follows the episode budget, which differs between these resumes)
    assert first["error"] == "" and first["episodes"] == 2
    filler = fill(small_fs, leave_bytes=96 * 1024)  # the reserve (64 kB) and a bag fit, a checkpoint does not

    second = run_in_process(ros_context, run, episodes=6, resume=True, tolerance_decay_steps=300)
    error = second["error"]
    assert error.startswith("checkpoint not written: writing ") and "no space left" in error, error
    assert str(run / "checkpoints") in error  # the file is named
    summary = json.loads((run / "summary.json").read_text())  # written, with the one error
    assert summary["error"] == error and summary["episodes"] >= 4
    assert not [p for p in (run / "checkpoints").iterdir() if p.name.endswith(".tmp")]
    unit, state = load_checkpoint_state(run)  # the old checkpoint: current and verified
    assert state["episodes"] == 2
    bag = Path(second["bags"][0])
    assert bag.is_dir() and list(bag.glob("*.mcap"))

    filler.unlink()  # space freed: the run resumes from the kept checkpoint
    third = run_in_process(ros_context, run, episodes=2, resume=True, tolerance_decay_steps=300)
    assert third["error"] == "" and third["episodes"] == 4, third["error"]
    assert load_checkpoint_state(run)[1]["episodes"] == 4


def test_recorder_node_on_a_full_disk_exits_with_one_line_naming_the_bag(domain_id, small_fs):
    from ctr_sim.testing import python_env, ros_env, stop_processes, wait_until

    env = ros_env(domain_id)
    env["PYTHONPATH"] = python_env()["PYTHONPATH"]
    sim = subprocess.Popen([sys.executable, "-c", "from ctr_sim.driver.sim_node import main; main()", "--ros-args", "-p", "rate_hz:=1000.0"],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    fill(small_fs, leave_bytes=48 * 1024)
    bag = small_fs / "rec"
    recorder = subprocess.Popen([sys.executable, "-c", "from ctr_policy.nodes.bag_recorder import main; main()", "--ros-args",
                                 "-p", f"output:={bag}", "-p", "flush_interval_s:=0.05"],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        wait_until(lambda: recorder.poll() is not None, 90.0, "recorder_node to stop on the full disk", procs=[sim])
        out, err = recorder.communicate(timeout=10)
    finally:
        stop_processes(recorder, sim)
    assert recorder.returncode == 1, (out, err)
    assert "Traceback" not in err, err
    line = [x for x in err.splitlines() if x.startswith("recorder_node: ")]
    assert len(line) == 1 and "no space left" in line[0] and str(bag) in line[0], err
    # what was flushed reads back after `ctr bag reindex` (on a copy: the small disk is full)
    import shutil

    from ctr_policy.bags.reindex import reindex_bag

    copy = small_fs.parent / "rec_copy"
    shutil.copytree(bag, copy)
    assert reindex_bag(copy)["message_count"] > 0
