"""bag_io without a ROS graph: rosbag2's MCAP layout, round trips of every recorded type, bad files."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml
from ctr_interfaces.msg import JointDelta, TrainingStep
from geometry_msgs.msg import PointStamped, PoseStamped
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

from ctr_policy import bags as bag_io

pytestmark = pytest.mark.timeout(60)


def _messages():
    js = JointState(name=["tube_1_rotation", "tube_1_extension"], position=[0.25, -0.01])
    js.header.frame_id = "ctr_base"
    js.header.stamp.sec, js.header.stamp.nanosec = 12, 345
    tip = PoseStamped()
    tip.pose.position.x, tip.pose.position.y, tip.pose.position.z = 0.01, -0.02, 0.15
    tip.pose.orientation.w = 1.0
    goal = PointStamped()
    goal.header.frame_id = "ctr_base"
    goal.point.x, goal.point.z = 0.005, 0.12
    delta = JointDelta(rotation_delta_rad=[0.01, -0.02, 0.03], extension_delta_m=[1e-4, 0.0, -2e-4])
    step = TrainingStep(episode=3, step=7, reward=-1.0, error_m=0.0042, tolerance_m=0.001, is_success=False)
    return {"/joint_states": js, "/tip_pose": tip, "/goal": goal, "/joint_delta": delta, "/training_step": step}


def test_round_trip_of_every_message_type_in_rosbag2_layout(tmp_path):
    messages = _messages()
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    path = tmp_path / "bag" / "bag_0.mcap"
    with bag_io.BagWriter(path, metadata_yaml=True) as writer:
        for i, (topic, msg) in enumerate(messages.items()):
            writer.write_message(topic, msg, log_time_ns=1_000 + i, qos_profiles=[qos])
        writer.write_message("/joint_states", messages["/joint_states"], log_time_ns=2_000)
    writer.close()  # idempotent
    writer.flush()  # no-op once closed

    read = list(bag_io.read_messages(path))
    assert [m.topic for m in read] == list(messages) + ["/joint_states"]
    assert read[0].stamp_ns == 1_000
    for topic, _, decoded in read[:5]:
        original = messages[topic]
        for field in original.get_fields_and_field_types():
            if field == "header":
                assert decoded.header.frame_id == original.header.frame_id
                assert decoded.header.stamp.sec == original.header.stamp.sec
                assert decoded.header.stamp.nanosec == original.header.stamp.nanosec
            elif field in ("pose", "point"):
                continue
            else:
                assert list(np.atleast_1d(getattr(decoded, field))) == pytest.approx(list(np.atleast_1d(getattr(original, field))))
    assert read[1].message.pose.position.z == pytest.approx(0.15)
    assert read[2].message.point.x == pytest.approx(0.005)

    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {bag_io.type_name_of(m) for m in messages.values()}
        assert all(s.encoding == "ros2msg" for s in schemas.values())
        assert len(summary.schemas) == 5  # one per type, not per message
        header_sep = "\n" + "=" * 80 + "\nMSG: std_msgs/Header\n"
        assert header_sep in schemas["sensor_msgs/msg/JointState"].data.decode()
        assert "MSG: builtin_interfaces/Time" in schemas["ctr_interfaces/msg/TrainingStep"].data.decode()
        for channel in summary.channels.values():
            assert channel.message_encoding == "cdr"
            profiles = yaml.safe_load(channel.metadata["offered_qos_profiles"])
            assert profiles[0]["reliability"] == "reliable" and profiles[0]["depth"] == 10
            assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
        records = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        assert len(records) == 1
        meta = yaml.safe_load(records[0].metadata["serialized_metadata"])
        assert meta["version"] == 9 and meta["storage_identifier"] == "mcap" and meta["message_count"] == 6
        counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
        assert counts["/joint_states"] == 2 and counts["/goal"] == 1

    folder = yaml.safe_load((tmp_path / "bag" / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert folder["relative_file_paths"] == ["bag_0.mcap"] and folder["message_count"] == 6

    info = bag_io.bag_summary(tmp_path / "bag")
    assert info["message_count"] == 6 and info["summary_present"] and info["rosbag2_metadata"]["version"] == 9
    assert {t["topic"]: t["count"] for t in info["topics"]}["/joint_states"] == 2
    assert info["start_ns"] == 1_000 and info["end_ns"] == 2_000 and info["duration_s"] == pytest.approx(1e-6)
    assert "Count: 2" in bag_io.format_summary(info)


def test_message_definition_matches_rosbag2_concatenation():
    text = bag_io.message_definition("geometry_msgs/PoseStamped")
    blocks = text.split("\n" + "=" * 80 + "\n")
    assert [b.splitlines()[0] for b in blocks[1:]] == [
        "MSG: geometry_msgs/Pose", "MSG: geometry_msgs/Point", "MSG: geometry_msgs/Quaternion",
        "MSG: std_msgs/Header", "MSG: builtin_interfaces/Time",
    ]
    assert blocks[0] == bag_io.interface_file("geometry_msgs/msg/PoseStamped").read_text()


def test_malformed_and_missing_files_give_clear_errors(tmp_path):
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"this is not a bag at all")
    with pytest.raises(bag_io.BagError, match="not an MCAP file"):
        bag_io.bag_summary(junk)
    with pytest.raises(bag_io.BagError, match="not an MCAP file"):
        list(bag_io.read_messages(junk))
    with pytest.raises(bag_io.BagError, match="no such file"):
        bag_io.bag_summary(tmp_path / "missing.mcap")
    (tmp_path / "empty_dir").mkdir()
    with pytest.raises(bag_io.BagError, match="no .mcap file"):
        bag_io.bag_summary(tmp_path / "empty_dir")
    assert bag_io.main(["info", str(junk)]) == 2
    with pytest.raises(bag_io.BagError, match="pkg/msg/Type"):
        bag_io.normalize_type_name("not a type")


def test_unclosed_bag_keeps_what_was_flushed(tmp_path):
    path = tmp_path / "crash.mcap"
    writer = bag_io.BagWriter(path)
    for i in range(30):
        writer.write_message("/joint_states", JointState(position=[float(i)]), log_time_ns=10 + i)
        if i % 10 == 9:
            writer.flush()
    # Simulate a killed writer: the file never gets its summary, and its tail is cut.
    truncated = tmp_path / "truncated.mcap"
    truncated.write_bytes(path.read_bytes()[:-5])
    info = bag_io.bag_summary(truncated)
    assert not info["summary_present"] and info["message_count"] >= 20
    with pytest.raises(bag_io.BagError, match="no summary section"):
        list(bag_io.read_messages(truncated))
    positions = [m.message.position[0] for m in bag_io.read_messages(truncated, allow_truncated=True)]
    assert positions == [float(i) for i in range(len(positions))] and len(positions) >= 20
    writer.close()


def test_writer_refuses_misuse(tmp_path):
    writer = bag_io.BagWriter(tmp_path / "b.mcap")
    with pytest.raises(bag_io.BagError, match="not registered"):
        writer.write("/nope", b"\x00\x01\x00\x00")
    writer.add_topic("/a", "sensor_msgs/JointState")
    assert writer.add_topic("/a", "sensor_msgs/msg/JointState") == writer.add_topic("/a", "sensor_msgs/JointState")
    with pytest.raises(bag_io.BagError, match="registered as"):
        writer.add_topic("/a", "geometry_msgs/msg/PoseStamped")
    writer.close()
    with pytest.raises(bag_io.BagError, match="closed"):
        writer.write("/a", b"")
    assert bag_io.bag_summary(tmp_path / "b.mcap")["topics"][0]["count"] == 0


def test_episodes_from_a_synthetic_trainer_bag(tmp_path):
    """Events in the trainer's order give back the observations, goals and normalised actions."""
    from ctr_sim.core.mdp import joint_observation

    n, steps = 2, 3
    rot_step, ext_step = math.radians(5.0), 1e-3
    names = ["tube_1_rotation", "tube_2_rotation", "tube_1_extension", "tube_2_extension"]
    writer = bag_io.BagWriter(tmp_path / "t.mcap")
    clock = iter(range(1, 10_000))
    alpha, beta, tip = np.array([0.1, -0.2]), np.array([-0.05, -0.02]), np.array([0.0, 0.01, 0.1])

    def state():
        writer.write_message("/joint_states", JointState(name=names, position=[*alpha, *beta]), next(clock))
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = tip
        writer.write_message("/tip_pose", pose, next(clock))

    expected_obs, actions = [], []
    state()
    goal = PointStamped()
    goal.point.x, goal.point.y, goal.point.z = 0.01, 0.02, 0.11
    writer.write_message("/goal", goal, next(clock))
    for t in range(steps):
        expected_obs.append(joint_observation(alpha, beta, tip))
        action = np.array([0.5, -1.0, 0.25, 1.0]) * (t + 1) / steps
        actions.append(action)
        writer.write_message("/joint_delta", JointDelta(rotation_delta_rad=list(action[0::2] * rot_step),
                                                        extension_delta_m=list(action[1::2] * ext_step)), next(clock))
        alpha, beta, tip = alpha + action[0::2] * rot_step, beta + action[1::2] * ext_step, tip + 1e-3
        state()
        writer.write_message("/training_step", TrainingStep(episode=0, step=t), next(clock))
    expected_obs.append(joint_observation(alpha, beta, tip))
    writer.write_message("/goal", goal, next(clock))  # a second episode, cut short
    writer.write_message("/joint_delta", JointDelta(rotation_delta_rad=[0.0, 0.0], extension_delta_m=[0.0, 0.0]), next(clock))
    writer.close()

    obs, achieved, goals, act = bag_io.episodes_from_bags([tmp_path / "t.mcap"], n, rot_step, ext_step, steps)
    assert obs.shape == (1, steps + 1, 3 * n + 3) and act.shape == (1, steps, 2 * n)
    np.testing.assert_allclose(obs[0], np.stack(expected_obs), atol=1e-7)
    np.testing.assert_allclose(act[0], np.stack(actions), atol=1e-6)
    np.testing.assert_allclose(goals[0], np.tile([0.01, 0.02, 0.11], (steps, 1)), atol=1e-7)
    np.testing.assert_allclose(achieved[0], obs[0][:, -3:])
    with pytest.raises(bag_io.BagError, match="tube_3_rotation"):
        bag_io.episodes_from_bags([tmp_path / "t.mcap"], 3, rot_step, ext_step, steps)


def test_python_m_ctr_policy_bags_info_json(tmp_path):
    """``python -m ctr_policy.bags`` is the command line; its JSON is bag_summary's, type hashes included."""
    import json
    import subprocess
    import sys

    with bag_io.BagWriter(tmp_path / "b.mcap") as writer:
        writer.write_message("/joint_states", JointState(position=[1.0]), log_time_ns=5)
    out = subprocess.run([sys.executable, "-m", "ctr_policy.bags", "info", "--json", str(tmp_path / "b.mcap")],
                         capture_output=True, text=True, timeout=60, check=True).stdout
    (topic,) = json.loads(out)["topics"]
    assert topic["count"] == 1 and topic["type_hash"] == bag_io.type_hash("sensor_msgs/msg/JointState") != ""
