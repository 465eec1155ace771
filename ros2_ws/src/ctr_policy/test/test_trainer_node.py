"""trainer_node on a real ROS graph against sim_node: the bag it records, pre-fill from it, SIGTERM.

In-process tests use a fresh rclpy Context on a domain id of their own; the SIGTERM test starts
the installed executables (sim_node, trainer_node, recorder_node) as subprocesses.
"""

from __future__ import annotations

import itertools
import json
import signal
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import torch
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter

from ctr_policy.bags import reader as bag_io
from ctr_policy.deploy.policy_io import load_policy
from ctr_sim.testing import installed_executable, ros_env, stop_processes, wait_until

pytestmark = pytest.mark.timeout(90)
TOPICS = {"/joint_states", "/tip_pose", "/trainer/goal", "/joint_delta", "/training_step"}
SMALL = dict(episode_steps=15, warmup_steps=15, batch_size=32, hidden_sizes="32,32", buffer_size=3000,
             checkpoint_interval_episodes=2, tubes="paper3", randomize_start=True)


def run_in_process(context, out_dir: Path, prepare=None, sim_parameters: dict | None = None, **parameters) -> dict:
    """sim_node and trainer_node in this process, the executor in a thread, GraphTrainer.run() here.

    ``prepare(graph_trainer)``, if given, runs just before ``run()`` (to inject events)."""
    from ctr_sim.driver.sim_node import SimNode
    from ctr_policy.nodes.trainer_node import GraphTrainer, TrainerNode

    sim = SimNode(context=context, parameter_overrides=[Parameter("tubes", value="paper3"), Parameter("seed", value=3)]
                  + [Parameter(k, value=v) for k, v in (sim_parameters or {}).items()])
    values = {**SMALL, "output_dir": str(out_dir), **parameters}
    trainer = TrainerNode(context=context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(sim)
    executor.add_node(trainer)
    spinner = threading.Thread(target=executor.spin, daemon=True)
    spinner.start()
    try:
        graph_trainer = GraphTrainer(trainer)
        if prepare is not None:
            prepare(graph_trainer)
        summary = graph_trainer.run()
        summary["buffer"] = graph_trainer.trainer.buffer
    finally:
        executor.shutdown(timeout_sec=2.0)
        spinner.join(timeout=2.0)
        trainer.destroy_node()
        sim.destroy_node()
    return summary


def test_trainer_bag_has_every_topic_with_the_published_counts(ros_context, tmp_path):
    summary = run_in_process(ros_context, tmp_path / "run", episodes=3, bag_split_episodes=2)
    assert summary["error"] == "" and summary["episodes"] == 3 and summary["env_steps"] == 45
    assert summary["published"] == {"/trainer/goal": 3, "/joint_delta": 45, "/training_step": 45}
    assert summary["updates"] > 0 and summary["steps_per_s"] > 0
    assert len(summary["bags"]) == 2  # episodes 0-1, then episode 2

    counts = {topic: 0 for topic in TOPICS}
    steps = []
    for bag_dir in summary["bags"]:
        (mcap_path,) = bag_io.mcap_files(bag_dir)
        with open(mcap_path, "rb") as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            assert reader.get_header().profile == "ros2"
            file_summary = reader.get_summary()
            assert file_summary is not None  # summary section and footer written
            channels = {c.topic: c for c in file_summary.channels.values()}
            assert set(channels) == TOPICS
            for channel in channels.values():
                assert channel.message_encoding == "cdr"
                assert file_summary.schemas[channel.schema_id].encoding == "ros2msg"
                assert bag_io.yaml.safe_load(channel.metadata["offered_qos_profiles"]), channel.topic
            for _, channel, _, decoded in reader.iter_decoded_messages():
                counts[channel.topic] += 1
                if channel.topic == "/training_step":
                    steps.append((decoded.episode, decoded.step, decoded.reward, decoded.is_success))
            assert any(m.name == "rosbag2" for m in reader.iter_metadata())
        assert (Path(bag_dir) / "metadata.yaml").is_file()
    expected = {**summary["published"], **summary["received"]}
    assert counts == expected
    assert summary["received"]["/joint_states"] >= 45  # one state per command at least (plus the 100 Hz timer)
    assert [(e, s) for e, s, _, _ in steps] == [(e, s) for e in range(3) for s in range(15)]
    assert all(r == (0.0 if ok else -1.0) for _, _, r, ok in steps)
    meta = bag_io.bag_summary(summary["bags"][1])["rosbag2_metadata"]
    assert {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}["/trainer/goal"] == 1
    for name in ("checkpoint.pt", "replay.npz", "policy.pt", "config.json", "summary.json"):
        assert (tmp_path / "run" / name).is_file(), name

    # Pre-fill a new run from that bag: every recorded transition lands in the replay buffer,
    # identical to what the first run stored (actions as executed, i.e. clipped to [-1, 1]).
    prefilled = run_in_process(ros_context, tmp_path / "prefill", episodes=1, prefill_bags=[str(tmp_path / "run" / "bags")],
                               warmup_steps=10_000)
    assert prefilled["prefilled_transitions"] == 45 == len(steps)
    assert prefilled["buffer_transitions"] == 45 + 15
    buffer = prefilled["buffer"]
    with np.load(tmp_path / "run" / "replay.npz") as replay:
        np.testing.assert_array_equal(buffer.obs[:3], replay["obs"])
        np.testing.assert_array_equal(buffer.goal[:3], replay["goal"])
        np.testing.assert_allclose(buffer.action[:3], np.clip(replay["action"], -1.0, 1.0), atol=1e-6)


def test_a_signal_between_episodes_is_recorded_as_stopped_by_signal(ros_context, tmp_path):
    """SIGTERM's handler only sets stop_event; set it during the updates after episode 1 (between
    episodes, where no StopRequested is raised): the run still reports a stop by signal."""
    def prepare(graph_trainer):
        train_batch = graph_trainer.trainer.train_batch

        def train_then_signal(count):
            train_batch(count)
            graph_trainer.node.stop_event.set()

        graph_trainer.trainer.train_batch = train_then_signal

    summary = run_in_process(ros_context, tmp_path / "run", prepare=prepare, episodes=5, warmup_steps=0)
    assert summary["error"] == ""
    assert summary["episodes"] == 1 and summary["stopped_by_signal"]
    assert torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)["episodes"] == 1


def test_prefill_from_an_unusable_bag_is_refused_with_the_field_and_nothing_poisoned(ros_context, tmp_path):
    """Bags of another robot (2 tubes for a 3-tube trainer; one also with NaN joint states): a clear error
    naming the field, no traceback, and no non-finite tensor in the checkpoint or policy written at the end."""
    from test_bag_validation import write_trainer_bag

    bags = tmp_path / "bags"
    bags.mkdir()
    write_trainer_bag(bags / "a_two_tubes.mcap")
    write_trainer_bag(bags / "b_nan.mcap", poison={(0, 0): "nan_joint", (1, 0): "nan_joint", (2, 0): "nan_joint"})
    summary = run_in_process(ros_context, tmp_path / "run", episodes=1, prefill_bags=[str(bags)])
    assert "no usable episode" in summary["error"] and "joint_states.name: joint 'tube_3_rotation' missing" in summary["error"]
    assert summary["episodes"] == 0 and summary["prefilled_transitions"] == 0
    state = torch.load(tmp_path / "run" / "checkpoint.pt", weights_only=True)
    assert all(torch.isfinite(v).all() for v in state["agent"]["features"]["obs"].values() if v.is_floating_point())
    load_policy(tmp_path / "run" / "policy.pt")


def test_a_robot_of_another_tube_count_is_refused_before_anything_is_written(ros_context, tmp_path):
    """Issue #33: the refusal names both sides and leaves no run folder (before: config.json, an empty bag
    and a checkpoint of the untrained agent)."""
    summary = run_in_process(ros_context, tmp_path / "run", episodes=1, tubes="paper2")
    assert "joint_states" in summary["error"] and "configured for 2 tubes, tubes:=paper2" in summary["error"], summary["error"]
    assert summary["written"] is False and summary["episodes"] == 0
    assert not (tmp_path / "run").exists()


def test_a_warm_started_trainer_adapts_a_given_policy_on_the_robot(ros_context, tmp_path):
    """init_policy / actor_freeze_steps as node parameters (issue #31: adapting a policy on the robot, recorded to a bag):
    with the actor frozen the second run's policy is the first run's actor, its critics learned and its bag recorded."""
    run_in_process(ros_context, tmp_path / "first", episodes=2)
    source = torch.load(tmp_path / "first" / "policy.pt", weights_only=True)
    summary = run_in_process(ros_context, tmp_path / "second", episodes=2, init_policy=str(tmp_path / "first" / "policy.pt"),
                             actor_freeze_steps=10**6, warmup_steps=0)
    assert summary["episodes"] == 2 and not summary["error"], summary["error"]
    adapted = torch.load(tmp_path / "second" / "policy.pt", weights_only=True)
    for name, weight in source["actor"].items():
        assert torch.equal(adapted["actor"][name], weight), name
    state = torch.load(tmp_path / "second" / "checkpoint.pt", weights_only=True)
    assert state["agent"]["critic_updates"] > 0 and state["updates"] > 0
    assert list((tmp_path / "second" / "bags").rglob("*.mcap"))


def test_resume_from_a_damaged_checkpoint_is_refused_naming_the_file(ros_context, tmp_path):
    from ctr_policy.learning.checkpoint_io import CheckpointError

    run_in_process(ros_context, tmp_path / "run", episodes=2)
    replay = tmp_path / "run" / "checkpoints" / "current" / "replay.npz"
    replay.write_bytes(replay.read_bytes()[:-10])
    with pytest.raises(CheckpointError, match=r"replay\.npz.*size"):
        run_in_process(ros_context, tmp_path / "run", episodes=1, resume=True)


def test_sigterm_closes_the_bag_and_writes_the_checkpoint(tmp_path, domain_id):
    env = ros_env(domain_id)
    out = tmp_path / "run"
    log = tmp_path / "trainer.log"
    params = [f"{k}:={str(v).lower() if isinstance(v, bool) else v}" for k, v in {**SMALL, "episodes": 0, "output_dir": out}.items()]
    sim = subprocess.Popen([str(installed_executable("ctr_sim", "sim_node")), "--ros-args", "-p", "tubes:=paper3"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    rec_log = tmp_path / "recorder.log"
    with open(rec_log, "w") as rec_log_file:
        recorder = subprocess.Popen([str(installed_executable("ctr_policy", "recorder_node")), "--ros-args", "-p", f"output:={tmp_path / 'rec'}",
                                     "-p", "topics:=['/training_step', '/joint_states']"], env=dict(env, RCUTILS_LOGGING_BUFFERED_STREAM="0"),
                                    stdout=rec_log_file, stderr=subprocess.STDOUT, text=True)
    with open(log, "w") as log_file:
        trainer = subprocess.Popen([str(installed_executable("ctr_policy", "trainer_node")), "--ros-args",
                                    *itertools.chain.from_iterable(("-p", p) for p in params)],
                                   env=env, stdout=log_file, stderr=subprocess.STDOUT)
    try:
        # Mid-run: after the second episode, so at least one checkpoint and some flushed data exist.
        wait_until(lambda: "episode 2:" in log.read_text(), 60, lambda: f"episode 2 of trainer_node\n{log.read_text()}",
                   [trainer], interval_s=0.1)
        # the recorder subscribes to a topic once it has discovered its type: wait for that too
        wait_until(lambda: "recording /training_step" in rec_log.read_text(), 30,
                   lambda: f"recorder_node to record /training_step\n{rec_log.read_text()}", [recorder], interval_s=0.1)
        episodes_then = log.read_text().count("episode ")
        wait_until(lambda: log.read_text().count("episode ") > episodes_then, 60,
                   lambda: f"one more episode of trainer_node\n{log.read_text()}", [trainer], interval_s=0.1)
        assert trainer.poll() is None, log.read_text()
        trainer.send_signal(signal.SIGTERM)
        trainer.wait(timeout=30)
        recorder.send_signal(signal.SIGTERM)
        recorder.wait(timeout=20)
        recorder_out = rec_log.read_text()
    finally:
        stop_processes(trainer, recorder, sim)
    text = log.read_text()
    assert trainer.returncode == 0, text
    summary = json.loads([line for line in text.splitlines() if line.startswith("{")][-1])
    assert summary["stopped_by_signal"] and summary["episodes"] >= 2

    info = bag_io.bag_summary(summary["bags"][0])
    assert info["summary_present"] and info["rosbag2_metadata"] is not None
    counts = {t["topic"]: t["count"] for t in info["topics"]}
    assert counts == {**summary["published"], **summary["received"]}  # nothing already recorded was lost
    assert counts["/training_step"] >= 2 * 15

    state = torch.load(out / "checkpoint.pt", map_location="cpu", weights_only=True)
    assert state["episodes"] == summary["episodes"] and state["env_steps"] == summary["env_steps"]
    policy = load_policy(out / "policy.pt")
    assert policy.act(np.zeros(12, np.float32), np.zeros(3, np.float32)).shape == (6,)

    assert recorder.returncode == 0, recorder_out
    recorded = bag_io.bag_summary(tmp_path / "rec")
    assert recorded["summary_present"]
    rec_counts = {t["topic"]: t["count"] for t in recorded["topics"]}
    assert set(rec_counts) == {"/training_step", "/joint_states"} and rec_counts["/training_step"] > 0
    assert {t["topic"]: t["type"] for t in recorded["topics"]}["/training_step"] == "ctr_interfaces/msg/TrainingStep"


def test_invalid_parameters_are_refused_with_the_reason(ros_context):
    from ctr_policy.nodes.trainer_node import TrainerNode

    for name, value, reason in (("noise_type", "type9", "noise_type"), ("episode_steps", -1, "episode_steps"),
                                ("random_eps", 1.5, "random_eps"), ("tubes", "paper7", "tubes"),
                                ("state_qos", "fast", "state_qos"), ("init_policy", "/nonexistent/policy.pt", "init_policy"),
                                ("actor_freeze_steps", -5, "actor_freeze_steps")):
        with pytest.raises(Exception, match=reason):
            TrainerNode(context=ros_context, parameter_overrides=[Parameter(name, value=value)])


def test_the_former_state_timeout_s_is_refused_naming_response_timeout_s(ros_context):
    """trainer_node's "give up waiting" time is response_timeout_s (policy_node's state_timeout_s means "stale"):
    the old name, which rclpy would silently ignore, stops the node naming the new one."""
    from ctr_policy.nodes.trainer_node import PARAMETERS, TrainerNode

    assert "state_timeout_s" not in PARAMETERS and PARAMETERS["response_timeout_s"].default == 5.0
    with pytest.raises(ValueError, match=r"^state_timeout_s: renamed to response_timeout_s .*; set response_timeout_s instead$"):
        TrainerNode(context=ros_context, parameter_overrides=[Parameter("state_timeout_s", value=2.0)])
    trainer = TrainerNode(context=ros_context, parameter_overrides=[Parameter("response_timeout_s", value=2.0)])
    try:
        assert trainer.param("response_timeout_s") == 2.0
    finally:
        trainer.destroy_node()


def test_the_tolerance_decay_follows_the_episode_budget(ros_context):
    """A short run on the graph reaches the final tolerance: the decay is a fraction of episodes x steps."""
    from ctr_policy.nodes.trainer_node import UNBOUNDED_DECAY_STEPS, TrainerNode

    for values, expected in (({"episodes": 10, "episode_steps": 15}, round(0.6 * 150)),
                             ({"episodes": 0, "episode_steps": 15}, UNBOUNDED_DECAY_STEPS),
                             ({"episodes": 10, "tolerance_decay_steps": 5000}, 5000)):
        trainer = TrainerNode(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in values.items()])
        try:
            assert trainer.train_config().tolerance_decay_steps == expected, values
        finally:
            trainer.destroy_node()


def test_the_trainer_reports_on_diagnostics(ros_context):
    """trainer_node's /diagnostics status: OK idle; WARN when commands go out and no state comes back."""
    from ctr_policy.nodes.trainer_node import TrainerNode

    trainer = TrainerNode(context=ros_context, parameter_overrides=[Parameter("tubes", value="paper3")])
    try:
        status = trainer._diagnostics.status()
        values = {kv.key: kv.value for kv in status.values}
        assert status.name == "/trainer_node" and status.level == b"\x00" and values["tubes"] == "paper3"
        trainer.published["/joint_delta"] += 10  # ten commands in this period, no joint_states
        time.sleep(0.05)
        status = trainer._diagnostics.status()
        assert status.level == b"\x01" and "no joint_states received" in status.message
        trainer._diagnostics.publish()
        assert trainer._diagnostics.published == 1
    finally:
        trainer.destroy_node()


def test_the_trainer_trains_a_robot_with_a_frame_prefix(ros_context, tmp_path):
    """One robot of several (sim_node frame_prefix robot2/): its goals are in robot2/ctr_base, and training runs."""
    summary = run_in_process(ros_context, tmp_path / "run", episodes=1, sim_parameters={"frame_prefix": "robot2/"})
    assert summary["error"] == "" and summary["episodes"] == 1
    from ctr_policy.bags import read_messages

    (bag,) = summary["bags"]
    frames = {msg.header.frame_id for _t, _ns, msg in read_messages(bag, ["/trainer/goal"], allow_truncated=True)}
    assert frames == {"robot2/ctr_base"}
