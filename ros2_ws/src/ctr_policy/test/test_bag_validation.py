"""Pre-fill from bags validates every message: poisoned, malformed and hostile bags give counted,
named skips or one clear BagError; never non-finite data, never another exception (hypothesis fuzz)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from ctr_interfaces.msg import JointDelta, TrainingStep
from geometry_msgs.msg import PointStamped, PoseStamped
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from ctr_policy import bags as bag_io

pytestmark = pytest.mark.timeout(120)
N, STEPS = 2, 3
ROT, EXT = math.radians(5.0), 1e-3
LENGTHS = (0.2, 0.15)
NAMES = ["tube_1_rotation", "tube_2_rotation", "tube_1_extension", "tube_2_extension"]


def write_trainer_bag(path: Path, episodes: int = 3, poison: dict | None = None, compression: str = "zstd") -> Path:
    """A bag in trainer_node's order of events; ``poison`` {(episode, step): kind} corrupts one message."""
    poison = poison or {}
    writer = bag_io.BagWriter(path, compression=compression)
    clock = iter(range(1, 1_000_000))
    alpha, beta, tip = np.array([0.1, -0.2]), np.array([-0.05, -0.02]), np.array([0.0, 0.01, 0.1])

    def state(kind=None):
        position = [*alpha, *beta]
        if kind == "nan_joint":
            position[2] = float("nan")
        if kind == "rotation_range":
            position[0] = 7.0
        if kind == "extension_range":
            position[3] = 0.5
        names = NAMES[:-1] if kind == "short_joint" else NAMES
        writer.write_message("/joint_states", JointState(name=names, position=position if kind != "short_joint" else position[:3]),
                             next(clock))
        pose = PoseStamped()
        pose.pose.position.x, pose.pose.position.y, pose.pose.position.z = tip
        if kind == "huge_tip":
            pose.pose.position.z = 1e308
        if kind == "inf_tip":
            pose.pose.position.x = float("inf")
        writer.write_message("/tip_pose", pose, next(clock))

    state()
    for e in range(episodes):
        goal = PointStamped()
        goal.point.x, goal.point.y, goal.point.z = 0.01, 0.02, 0.11
        if poison.get((e, -1)) == "nan_goal":
            goal.point.y = float("nan")
        writer.write_message("/goal", goal, next(clock))
        for t in range(STEPS):
            kind = poison.get((e, t))
            action = np.array([0.5, -1.0, 0.25, 1.0]) * (t + 1) / STEPS
            rot, ext = list(action[0::2] * ROT), list(action[1::2] * EXT)
            if kind == "nan_delta":
                rot[1] = float("nan")
            if kind == "big_delta":
                ext[0] = 0.5
            if kind == "delta_size":
                rot = rot + [0.0]
            writer.write_message("/joint_delta", JointDelta(rotation_delta_rad=rot, extension_delta_m=ext), next(clock))
            alpha, beta = alpha + action[0::2] * ROT * 0.1, beta + action[1::2] * EXT * 0.1
            state(kind)
            step = TrainingStep(episode=e, step=t, reward=-1.0, error_m=0.01, tolerance_m=0.001)
            if kind == "nan_reward":
                step.reward = float("nan")
            writer.write_message("/training_step", step, next(clock))
    writer.close()
    return path


def read(paths, report=None):
    return bag_io.episodes_from_bags(paths, N, ROT, EXT, STEPS, lengths_m=LENGTHS, report=report)


def test_clean_bag_gives_every_episode_and_no_skips(tmp_path):
    report = {}
    obs, achieved, goal, action = read([write_trainer_bag(tmp_path / "ok.mcap")], report)
    assert obs.shape == (3, STEPS + 1, 3 * N + 3) and action.shape == (3, STEPS, 2 * N)
    assert report["episodes"] == 3 and report["skipped"] == {}


@pytest.mark.parametrize("kind, field", [
    ("nan_joint", "joint_states.position"), ("huge_tip", "tip_pose.pose.position"), ("inf_tip", "tip_pose.pose.position"),
    ("rotation_range", "rotation"), ("extension_range", "extension"), ("nan_delta", "joint_delta.rotation_delta_rad"),
    ("big_delta", "joint_delta.extension_delta_m"), ("delta_size", "joint_delta"), ("nan_reward", "training_step"),
    ("short_joint", "joint_states.name"),
])
def test_a_poisoned_episode_is_skipped_counted_and_named(tmp_path, kind, field):
    report = {}
    obs, achieved, goal, action = read([write_trainer_bag(tmp_path / "p.mcap", poison={(1, 1): kind})], report)
    assert len(obs) == 2  # episodes 0 and 2 survive
    for array in (obs, achieved, goal, action):
        assert np.isfinite(array).all()
    assert sum(report["skipped"].values()) == 1, report
    assert field in bag_io.format_skipped(report)


def test_poisoned_goal_and_all_bad_bag_is_refused_with_the_field(tmp_path):
    bag = write_trainer_bag(tmp_path / "bad.mcap", episodes=2, poison={(0, -1): "nan_goal", (1, 0): "huge_tip"})
    with pytest.raises(bag_io.BagError, match=r"no usable episode.*goal\.point.*tip_pose\.pose\.position"):
        read([bag])


def test_wrong_schema_garbage_and_empty_bags_are_refused_clearly(tmp_path):
    wrong = tmp_path / "wrong.mcap"
    with bag_io.BagWriter(wrong) as writer:
        writer.write_message("/joint_states", String(data="not joints"), 1)
    with pytest.raises(bag_io.BagError, match="topic /joint_states has type std_msgs/msg/String"):
        read([wrong])
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"\x89MCAP0\r\n" + bytes(range(256)) * 4)
    empty = tmp_path / "empty.mcap"
    bag_io.BagWriter(empty).close()
    report = {}
    with pytest.raises(bag_io.BagError, match="no usable episode"):
        read([junk, empty], report)
    assert report["files"] == 2
    # one good file among bad ones still pre-fills, with the bad ones counted
    good = write_trainer_bag(tmp_path / "good.mcap")
    assert len(read([junk, wrong, good], report)[0]) == 3 and report["skipped"]


def test_an_episode_longer_than_configured_is_skipped(tmp_path):
    bag = write_trainer_bag(tmp_path / "long.mcap")
    with pytest.raises(bag_io.BagError, match=f"3 x an episode longer than {STEPS - 1} steps"):
        bag_io.episodes_from_bags([bag], N, ROT, EXT, STEPS - 1, lengths_m=LENGTHS)


def _valid_bag(directory: Path) -> bytes:
    return write_trainer_bag(directory / "base.mcap", episodes=2, compression="none").read_bytes()


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_truncated_and_corrupted_bags_never_crash_or_poison(tmp_path_factory, data):
    directory = tmp_path_factory.mktemp("fuzz")
    raw = bytearray(_valid_bag(directory))
    mode = data.draw(st.sampled_from(["truncate", "flip", "garbage_tail", "splice"]))
    if mode == "truncate":
        raw = raw[: data.draw(st.integers(0, len(raw)))]
    elif mode == "flip":
        for _ in range(data.draw(st.integers(1, 8))):
            i = data.draw(st.integers(0, len(raw) - 1))
            raw[i] = data.draw(st.integers(0, 255))
    elif mode == "garbage_tail":
        raw = raw[: data.draw(st.integers(8, len(raw)))] + data.draw(st.binary(min_size=1, max_size=200))
    else:
        i = data.draw(st.integers(0, len(raw)))
        raw = raw[:i] + data.draw(st.binary(min_size=1, max_size=64)) + raw[i:]
    path = directory / "fuzzed.mcap"
    path.write_bytes(bytes(raw))
    report = {}
    try:
        obs, achieved, goal, action = read([path], report)
    except bag_io.BagError as exc:
        assert "no usable episode" in str(exc)
    else:
        assert obs.shape[1:] == (STEPS + 1, 3 * N + 3) and action.shape[1:] == (STEPS, 2 * N)
        for array in (obs, achieved, goal, action):
            assert np.isfinite(array).all()
        assert np.abs(action).max() <= 1.0 + 1e-5 and np.abs(obs[..., -3:]).max() <= sum(LENGTHS) * 1.01
    for reader in (lambda: bag_io.bag_summary(path), lambda: list(bag_io.read_messages(path, allow_truncated=True)),
                   lambda: list(bag_io.read_messages(path))):
        try:
            reader()
        except bag_io.BagError as exc:
            assert str(path) in str(exc)
