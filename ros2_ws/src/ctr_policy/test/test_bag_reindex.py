"""``ctr bag reindex``: a real recorder_node killed with SIGKILL, then reindexed, reads completely with
mcap's default reader and its metadata.yaml counts match; cut-off files of BagWriter likewise."""

from __future__ import annotations

import signal
import subprocess
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from sensor_msgs.msg import JointState

from ctr_policy import bags as bag_io
from ctr_policy.bags.reindex import reindex_bag
from ctr_policy.cli.ctr import main as ctr_main
from ctr_sim.testing import installed_executable, ros_env, stop_processes, wait_until

pytestmark = pytest.mark.timeout(120)


def default_reader_count(path: Path) -> int:
    """Messages that mcap's default reader (make_reader on a seekable file, log-time order) yields; None
    if it fails."""
    with open(path, "rb") as stream:
        try:
            return sum(1 for _ in make_reader(stream).iter_messages(log_time_order=True))
        except Exception:  # noqa: BLE001 - on a cut-off file it reads the tail as a footer and fails
            return None


def test_recorder_killed_with_sigkill_then_reindexed_reads_every_message(tmp_path, domain_id):
    env = ros_env(domain_id, RCUTILS_LOGGING_BUFFERED_STREAM="0")
    bag = tmp_path / "rec"
    mcap_path = bag / "rec_0.mcap"
    log = tmp_path / "recorder.log"
    sim = subprocess.Popen([str(installed_executable("ctr_sim", "sim_node")), "--ros-args", "-p", "tubes:=paper3", "-p", "rate_hz:=200.0"],
                           env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    with open(log, "w") as log_file:
        recorder = subprocess.Popen([str(installed_executable("ctr_policy", "recorder_node")), "--ros-args", "-p", f"output:={bag}",
                                     "-p", "topics:=['/joint_states', '/tip_pose']", "-p", "flush_interval_s:=0.1"],
                                    env=env, stdout=log_file, stderr=subprocess.STDOUT)
    try:
        wait_until(lambda: log.read_text().count("recording /") >= 2, 60, lambda: f"the recorder to subscribe\n{log.read_text()}", [recorder])
        # wait for flushed data on both topics (the event: chunks in the file), then kill mid-recording
        wait_until(lambda: mcap_path.exists() and min([t["count"] for t in bag_io.bag_summary(mcap_path)["topics"]] or [0]) >= 50, 60,
                   lambda: f"50 flushed messages a topic\n{log.read_text()}", [recorder], interval_s=0.2)
        assert recorder.poll() is None, log.read_text()
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=10)
    finally:
        stop_processes(recorder, sim)
    assert recorder.returncode == -signal.SIGKILL
    assert not (bag / "metadata.yaml").exists()
    scanned = bag_io.bag_summary(bag)  # the non-seeking scan: every complete record written
    assert not scanned["summary_present"] and scanned["message_count"] >= 100
    assert default_reader_count(mcap_path) in (0, None)  # the defect: the default reader gets no message

    assert ctr_main(["bag", "reindex", str(bag)]) == 0

    assert default_reader_count(mcap_path) == scanned["message_count"]  # every message written is read
    info = bag_io.bag_summary(bag)
    assert info["summary_present"] and info["rosbag2_metadata"] is not None
    counts = {t["topic"]: t["count"] for t in info["topics"]}
    assert counts == {t["topic"]: t["count"] for t in scanned["topics"]}
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == scanned["message_count"] and meta["relative_file_paths"] == ["rec_0.mcap"]
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]} == counts
    assert {t["topic_metadata"]["name"]: t["topic_metadata"]["type"] for t in meta["topics_with_message_count"]} == {
        "/joint_states": "sensor_msgs/msg/JointState", "/tip_pose": "geometry_msgs/msg/PoseStamped"}
    assert (bag / "rec_0.mcap.orig").is_file()  # the original is kept
    decoded = list(bag_io.read_messages(bag, ["/joint_states"]))
    assert len(decoded) == counts["/joint_states"] and decoded[0].message.name[0] == "tube_1_rotation"
    stamps = [m.stamp_ns for m in decoded]
    assert stamps == sorted(stamps)


def test_reindex_of_a_cut_off_writer_file_keeps_every_flushed_message(tmp_path):
    bag = tmp_path / "b"
    writer = bag_io.BagWriter(bag / "b_0.mcap", metadata_yaml=True)
    for i in range(300):
        writer.write_message("/joint_states", JointState(position=[float(i)]), log_time_ns=1_000 + i)
        if i % 50 == 49:
            writer.flush()
    writer.write_message("/joint_states", JointState(position=[-1.0]), log_time_ns=5_000)  # never flushed
    raw = (bag / "b_0.mcap").read_bytes()
    writer._file.close()  # the process "dies": no summary, no footer, no metadata.yaml
    (bag / "b_0.mcap").write_bytes(raw[:-3])  # and the last chunk is cut
    report = reindex_bag(bag, keep_original=False)
    assert report["files"][0]["recovered"] and report["message_count"] in (250, 300)
    positions = [m.message.position[0] for m in bag_io.read_messages(bag)]
    assert positions == [float(i) for i in range(report["message_count"])]
    assert not (bag / "b_0.mcap.orig").exists() and not list(bag.glob("*.tmp"))
    # a second reindex leaves the now complete file alone
    again = reindex_bag(bag)
    assert not again["files"][0]["recovered"] and again["message_count"] == report["message_count"]


def test_reindex_refuses_what_is_not_a_bag(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file")
    assert ctr_main(["bag", "reindex", str(junk)]) == 1
    assert ctr_main(["bag", "reindex", str(tmp_path / "missing")]) == 1
