"""trainer_node: DDPG + HER training through the ROS graph, every episode recorded to an MCAP bag.

The learner is :class:`ctr_policy.train.Trainer` unchanged (agent, HER buffer, noise, tolerance
schedule, ``collect_episodes``, ``train_batch``, checkpoints); only its environment is replaced
by :class:`GraphEnv`, which steps the robot that publishes ``joint_states`` and ``tip_pose``
(sim_node now, a hardware driver later) instead of the batched NumPy simulator. One robot, so
one episode per ``collect_episodes`` call.

Per episode: ``sample_goal`` (service of the robot driver; sim_node has it) gives a reachable goal,
published as ``trainer/goal`` (geometry_msgs/PointStamped; its own namespace, so policy_node, which
listens on ``goal``, never takes it for a goal of its own). Per step: the latest state (joints from
``joint_states`` by name, tip from ``tip_pose``) gives the observation (Eq. 2); the learner's
exploratory action (actor + noise, or uniform during warm-up / with probability ``random_eps``)
is scaled by the step limits to a ``joint_delta`` (ctr_interfaces/JointDelta); the trainer then
waits for the state that resulted: a ``joint_states`` newer than the command whose joints differ
from the ones before it (or, when nothing moved within ``settle_timeout_s``, e.g. at a joint
limit, the newest one), and a ``tip_pose`` stamped no earlier than it. The sparse reward (Eq. 9)
and the tip error go out on ``training_step`` (ctr_interfaces/TrainingStep). Between episodes the
episode goes to the HER buffer and ``updates_per_step`` gradient updates per step are made.

One controller at a time: the trainer does not start, and stops before the next episode, while
another node publishes on ``joint_delta`` (:mod:`ctr_policy.command_arbiter`).

Recording: ``joint_states``, ``tip_pose``, ``trainer/goal``, ``joint_delta`` and ``training_step`` to
``<output_dir>/bags/<run>_<k>/<run>_<k>_0.mcap`` (+ ``metadata.yaml``), one bag per run or, with
``bag_split_episodes`` N > 0, one per N episodes. What the trainer received is recorded in the
subscription callback that also feeds the learner (raw CDR bytes, receive time); what it
publishes is recorded as it is sent. The bag is flushed after every episode.

Outputs in ``output_dir``: ``checkpoint.pt`` + ``replay.npz`` (every ``checkpoint_interval_episodes``
and at the end, atomic, :meth:`Trainer.save_checkpoint`), ``policy.pt`` (weights only),
``config.json``, ``summary.json``. ``prefill_bags`` (bag files or folders) pre-fills the replay
buffer with the complete episodes recorded there (:func:`ctr_policy.bag_io.episodes_from_bags`).
SIGINT or SIGTERM: the episode in progress stops (its messages stay in the bag; it is not put
in the buffer), the bag is closed (summary, footer, metadata) and the checkpoint and policy written.

The step limits (``step_preset``) must be the robot driver's (sim_node default: 5 deg, 1 mm =
``release``); the tube count is checked against the driver's ``sample_goal`` answer and joint names.
"""

from __future__ import annotations

import dataclasses
import json
import math
import signal
import sys
import threading
import time
from pathlib import Path

import numpy as np
import rclpy
from ctr_interfaces.msg import JointDelta, TrainingStep
from ctr_interfaces.srv import ResetRobot, SampleGoal
from geometry_msgs.msg import PointStamped, PoseStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import JointState

from ctr_policy.bag_io import BagError, episodes_from_bags, format_skipped, mcap_files
from ctr_policy.bag_recorder import BagRecorder
from ctr_policy.checkpoint_io import CheckpointError
from ctr_policy.command_arbiter import joint_delta_conflict
from ctr_policy.config import TrainConfig
from ctr_policy.file_checks import NonFiniteError
from ctr_sim.env import STEP_PRESETS_M, joint_observation, sparse_reward
from ctr_sim.ros_conversions import BASE_FRAME, joints_from_joint_state

# TrainConfig fields that are not parameters here: one robot, episodes instead of steps, no
# simulator evaluation, output_dir / checkpoint_interval_episodes instead.
EXCLUDED_FIELDS = {"num_envs", "total_steps", "eval_interval", "eval_goals", "eval_seed", "eval_tolerance_mm",
                   "checkpoint_interval", "out_dir", "progress"}
# sim_node's default tube set; a run here has no step budget, so the tolerance decay has a fixed length
FIELD_DEFAULTS = {"tubes": "paper3", "tolerance_decay_steps": 300_000}
NOISE_TYPES = ("type1", "type2", "type3", "type4")
SCHEDULES = ("constant", "linear", "exponential")
NODE_PARAMETERS = {
    # name: (default, description)
    "episodes": (20, "episodes to train for; 0 = until SIGINT/SIGTERM"),
    "output_dir": ("", "run folder (default runs/ros-<tubes>-<noise>-<preset>-seed<seed>)"),
    "checkpoint_interval_episodes": (10, "episodes between checkpoints (one is also written at the end)"),
    "bag_split_episodes": (0, "start a new bag every this many episodes; 0 = one bag per run"),
    "bag_flush_interval_s": (0.0, "seconds between flushes of the bag besides the one after every episode; 0 = only after "
                                  "every episode (a kill -9 loses at most the episode in progress)"),
    "state_timeout_s": (5.0, "seconds to wait for the state after a command before giving up (s)"),
    "settle_timeout_s": (0.25, "seconds after which an unchanged state is taken as the result of a command (s)"),
    "connect_timeout_s": (30.0, "seconds to wait for the robot driver (subscriber of joint_delta, services, state)"),
    "randomize_start": (True, "call reset_robot(randomize=true) before the first episode"),
    "state_qos": ("reliable", "QoS of the joint_states/tip_pose subscriptions: 'reliable' or 'sensor_data'"),
}


class StopRequested(Exception):
    """SIGINT/SIGTERM arrived: end the run now."""


class GraphError(RuntimeError):
    """The robot driver did not answer as expected (timeout, refused service, wrong tube count)."""


def _check(name: str, value) -> str | None:
    """Why ``value`` is not valid for parameter ``name`` (None when it is)."""
    def positive_int(v, minimum=1):
        return isinstance(v, int) and not isinstance(v, bool) and v >= minimum

    def finite(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    int_min = {"episodes": 0, "checkpoint_interval_episodes": 1, "bag_split_episodes": 0, "episode_steps": 0,
               "buffer_size": 1, "batch_size": 1, "future_k": 0, "warmup_steps": 0, "param_adapt_interval": 1,
               "tolerance_decay_steps": 1, "threads": 1, "policy_delay": 1}
    if name in int_min and not positive_int(value, int_min[name]):
        return f"{name}: must be an integer >= {int_min[name]}, got {value!r}"
    if name == "seed" and not (isinstance(value, int) and not isinstance(value, bool) and value >= 0):
        return f"seed: must be an integer >= 0, got {value!r}"
    if name == "noise_type" and value not in NOISE_TYPES:
        return f"noise_type: must be one of {NOISE_TYPES}, got {value!r}"
    if name == "step_preset" and value not in STEP_PRESETS_M:
        return f"step_preset: must be one of {sorted(STEP_PRESETS_M)}, got {value!r}"
    if name == "tolerance_schedule" and value not in SCHEDULES:
        return f"tolerance_schedule: must be one of {SCHEDULES}, got {value!r}"
    if name == "state_qos" and value not in ("reliable", "sensor_data"):
        return f"state_qos: must be 'reliable' or 'sensor_data', got {value!r}"
    if name == "tubes":
        from ctr_sim.tubes import resolve_tubes

        try:
            resolve_tubes(value)
        except Exception as exc:  # noqa: BLE001 - any failure to resolve is a bad value
            return f"tubes: {exc}"
    if name == "hidden_sizes":
        try:
            sizes = [int(x) for x in str(value).split(",") if x.strip()]
        except ValueError:
            sizes = []
        if not sizes or min(sizes) < 1:
            return f"hidden_sizes: must be comma-separated positive widths like '128,128,128', got {value!r}"
    if name == "policy_average_tau" and not (finite(value) and 0.0 <= value < 1.0):
        return f"policy_average_tau: must be in [0, 1), got {value!r}"
    if name in ("random_eps",) and not (finite(value) and 0.0 <= value <= 1.0):
        return f"{name}: must be a probability in [0, 1], got {value!r}"
    if name in ("gamma", "tau") and not (finite(value) and 0.0 < value <= 1.0):
        return f"{name}: must be in (0, 1], got {value!r}"
    positive = ("learning_rate", "sigma_single", "sigma_rotation_rad", "sigma_extension_m", "ou_sigma_extension_m",
                "ou_theta", "param_sigma", "tolerance_initial_mm", "tolerance_final_mm", "state_timeout_s",
                "settle_timeout_s", "connect_timeout_s", "lr_final_scale", "target_noise_clip")
    if name == "bag_flush_interval_s" and not (finite(value) and value >= 0.0):
        return f"bag_flush_interval_s: must be a finite value >= 0 s, got {value!r}"
    if name in positive and not (finite(value) and value > 0.0):
        return f"{name}: must be a finite value > 0, got {value!r}"
    if name in ("action_l2", "updates_per_step", "target_policy_noise") and not (finite(value) and value >= 0.0):
        return f"{name}: must be a finite value >= 0, got {value!r}"
    return None


def _config_fields() -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(TrainConfig) if f.name not in EXCLUDED_FIELDS]


class GraphEnv:
    """:class:`ctr_sim.env.BatchedCtrReach`'s interface (one robot) over the ROS graph.

    Takes the tube set, step limits, dimensions and episode length of the simulator ``template``
    (the one :class:`Trainer` built); :meth:`reset` and :meth:`step` go through ``node``.
    """

    num_envs = 1

    def __init__(self, node: "TrainerNode", template) -> None:
        self.node = node
        for name in ("tubes", "n_tubes", "step_preset", "limits", "obs_dim", "action_dim", "max_episode_steps",
                     "goal_tolerance_m", "np_random"):
            setattr(self, name, getattr(template, name))
        self._scale = template.limits.scale(template.n_tubes)
        self.alpha_rad = np.zeros((1, self.n_tubes))
        self.beta_m = np.zeros((1, self.n_tubes))
        self.goal_m = np.zeros((1, 3))
        self.episode = 0
        self.t = 0
        self._state = None

    def set_joints(self, alpha_rad, beta_m) -> None:
        """Checkpoint restore: remembered only; the robot is not moved."""
        self.alpha_rad = np.asarray(alpha_rad, float).reshape(1, -1)
        self.beta_m = np.asarray(beta_m, float).reshape(1, -1)

    def _observe(self, state) -> dict[str, np.ndarray]:
        alpha, beta, tip = state.alpha, state.beta, state.tip
        self._state = state
        self.alpha_rad, self.beta_m = alpha[None], beta[None]
        return {
            "observation": joint_observation(alpha, beta, tip)[None],
            "achieved_goal": tip.astype(np.float32)[None],
            "desired_goal": self.goal_m.astype(np.float32),
        }

    def reset(self, goals_m=None, full=None) -> dict[str, np.ndarray]:
        self.episode = self.node.episode_index
        self.t = 0
        self.goal_m = self.node.new_goal()[None] if goals_m is None else np.asarray(goals_m, float).reshape(1, 3)
        return self._observe(self.node.current_state())

    def step(self, actions: np.ndarray):
        action = np.clip(np.asarray(actions, float).reshape(-1), -1.0, 1.0) * self._scale
        state = self.node.command(action[0::2], action[1::2], self._state)
        obs = self._observe(state)
        error = float(np.linalg.norm(state.tip - self.goal_m[0]))
        reward = sparse_reward(state.tip[None], self.goal_m, self.goal_tolerance_m)
        success = error <= self.goal_tolerance_m
        self.node.report_step(self.episode, self.t, float(reward[0]), error, self.goal_tolerance_m, success)
        self.t += 1
        truncated = np.array([self.t >= self.max_episode_steps])
        return obs, reward, np.array([False]), truncated, {"is_success": np.array([success]), "error_m": np.array([error])}


@dataclasses.dataclass
class RobotState:
    alpha: np.ndarray
    beta: np.ndarray
    tip: np.ndarray
    joint_stamp_ns: int
    joint_seq: int


class TrainerNode(Node):
    """The ROS side: parameters, subscriptions (recorded), publications (recorded), service calls."""

    def __init__(self, **kwargs):
        super().__init__("trainer_node", **kwargs)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        for f in _config_fields():
            default = FIELD_DEFAULTS.get(f.name, f.default)
            descriptor = ParameterDescriptor(description=f.metadata.get("help", ""), read_only=True,
                                             dynamic_typing=isinstance(default, float))
            self.declare_parameter(f.name, default, descriptor)
        for name, (default, text) in NODE_PARAMETERS.items():
            self.declare_parameter(name, default, ParameterDescriptor(
                description=text, read_only=True, dynamic_typing=isinstance(default, float)))
        # Declared with a value ([], dynamically typed) so that get_parameters / `ros2 param dump` return it.
        self.declare_parameter("prefill_bags", [], ParameterDescriptor(
            description="bag files or folders (searched recursively for .mcap) whose episodes pre-fill the replay buffer",
            read_only=True, dynamic_typing=True))
        self.stop_event = threading.Event()
        self._cv = threading.Condition()
        self._joint = None  # (alpha, beta, stamp_ns, seq)
        self._joint_seq = 0
        self._tip = None  # (xyz, stamp_ns)
        self._state_problem = ""
        self.episode_index = 0
        self.n_tubes = None
        self.received = {"/joint_states": 0, "/tip_pose": 0}
        self.published = {"/trainer/goal": 0, "/joint_delta": 0, "/training_step": 0}
        self.recorder: BagRecorder | None = None
        self.bag_paths: list[Path] = []
        self._subscriptions_made = False
        reliable = QoSProfile(depth=10)
        self._goal_pub = self.create_publisher(PointStamped, "trainer/goal", reliable)
        self._delta_pub = self.create_publisher(JointDelta, "joint_delta", reliable)
        self._step_pub = self.create_publisher(TrainingStep, "training_step", QoSProfile(depth=100))
        self._sample_goal = self.create_client(SampleGoal, "sample_goal")
        self._reset_robot = self.create_client(ResetRobot, "reset_robot")

    # -- parameters
    def param(self, name: str):
        if name == "prefill_bags":
            return list(self.get_parameter_or(name, Parameter(name, Parameter.Type.STRING_ARRAY, [])).value or [])
        return self.get_parameter(name).value

    @staticmethod
    def _on_set_parameters(params) -> SetParametersResult:
        for p in params:
            value = p.value
            if p.type_ == Parameter.Type.INTEGER and p.name in {f.name for f in _config_fields() if f.type in (float, "float")}:
                value = float(value)
            reason = _check(p.name, value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def train_config(self) -> TrainConfig:
        values = {}
        for f in _config_fields():
            value = self.param(f.name)
            values[f.name] = float(value) if f.type in (float, "float") else value
        c = TrainConfig(**values, num_envs=1, total_steps=2**62, progress=False)
        c.out_dir = self.param("output_dir") or f"runs/ros-{c.run_name()}"
        return c

    # -- bag
    def open_bag(self, path: Path) -> None:
        """Start recording to the bag folder ``path`` (closing the previous bag)."""
        if self.recorder is not None:
            self.recorder.close()
        self.recorder = BagRecorder(self, path, flush_interval_s=float(self.param("bag_flush_interval_s")))
        self.bag_paths.append(path)
        for publisher in (self._goal_pub, self._delta_pub, self._step_pub):
            self.recorder.add_publisher(publisher)
        qos = QoSProfile(depth=10) if self.param("state_qos") == "reliable" else qos_profile_sensor_data
        self.recorder.add_topic("joint_states", JointState, qos, self._on_joint_state)
        self.recorder.add_topic("tip_pose", PoseStamped, qos, self._on_tip)

    def close_bag(self) -> None:
        if self.recorder is not None:
            self.recorder.close()

    def _publish(self, publisher, msg) -> None:
        self.recorder.publish(publisher, msg)
        self.published[publisher.topic_name] += 1

    # -- state
    def _on_joint_state(self, msg: JointState) -> None:
        self.received["/joint_states"] += 1
        if self.n_tubes is None:
            return
        try:
            alpha, beta = joints_from_joint_state(msg, self.n_tubes)
        except ValueError as exc:
            self._state_problem = f"joint_states: {exc}"
            return
        with self._cv:
            self._joint_seq += 1
            self._joint = (alpha, beta, msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, self._joint_seq)
            self._cv.notify_all()

    def _on_tip(self, msg: PoseStamped) -> None:
        self.received["/tip_pose"] += 1
        p = msg.pose.position
        with self._cv:
            self._tip = (np.array([p.x, p.y, p.z]), msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            self._cv.notify_all()

    def _wait_state(self, min_seq: int, previous: RobotState | None, timeout_s: float | None = None,
                    settled_min_seq: int | None = None) -> RobotState:
        """The first state with joint seq >= ``min_seq`` that moved from ``previous`` (or, after the settle
        time, the newest with seq >= ``settled_min_seq``, default ``min_seq``), with a tip stamped no
        earlier than its joints."""
        start = time.monotonic()
        settle = start + float(self.param("settle_timeout_s"))
        deadline = start + float(timeout_s or self.param("state_timeout_s"))
        with self._cv:
            while True:
                if self.stop_event.is_set():
                    raise StopRequested()
                joint, tip = self._joint, self._tip
                if joint is not None and tip is not None and tip[1] >= joint[2]:
                    fresh = joint[3] >= min_seq
                    moved = fresh and (previous is None or not (
                        np.array_equal(joint[0], previous.alpha) and np.array_equal(joint[1], previous.beta)))
                    settled = time.monotonic() >= settle and joint[3] >= (min_seq if settled_min_seq is None else settled_min_seq)
                    if moved or settled:
                        return RobotState(joint[0].copy(), joint[1].copy(), tip[0].copy(), joint[2], joint[3])
                if time.monotonic() >= deadline:
                    problem = f" ({self._state_problem})" if self._state_problem else ""
                    raise GraphError(f"no fresh joint_states + tip_pose within {deadline - start:.1f} s{problem}")
                self._cv.wait(0.02)

    def current_state(self) -> RobotState:
        """The state at the start of an episode: one received from now on (so that it is in the bag, which
        may have just been opened), or after the settle time the latest one (a driver that publishes
        only on commands)."""
        with self._cv:
            seq = self._joint_seq
        return self._wait_state(seq + 1, None, settled_min_seq=1)

    def command(self, rotation_delta_rad: np.ndarray, extension_delta_m: np.ndarray, previous: RobotState) -> RobotState:
        """Publish one joint increment and wait for the state that resulted."""
        msg = JointDelta()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.rotation_delta_rad = [float(v) for v in rotation_delta_rad]
        msg.extension_delta_m = [float(v) for v in extension_delta_m]
        with self._cv:
            seq = self._joint_seq
        self._publish(self._delta_pub, msg)
        return self._wait_state(seq + 1, previous)

    def report_step(self, episode: int, step: int, reward: float, error_m: float, tolerance_m: float, success: bool) -> None:
        msg = TrainingStep()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.episode, msg.step = int(episode), int(step)
        msg.reward, msg.error_m, msg.tolerance_m, msg.is_success = float(reward), float(error_m), float(tolerance_m), bool(success)
        self._publish(self._step_pub, msg)

    # -- services
    def _call(self, client, request, what: str):
        future = client.call_async(request)
        done = threading.Event()
        future.add_done_callback(lambda _: done.set())
        deadline = time.monotonic() + float(self.param("state_timeout_s"))
        while not done.wait(0.02):
            if self.stop_event.is_set():
                raise StopRequested()
            if time.monotonic() > deadline:
                raise GraphError(f"{what}: no answer from {client.srv_name} within {self.param('state_timeout_s')} s")
        response = future.result()
        if not response.success:
            raise GraphError(f"{what}: {client.srv_name} refused: {response.message}")
        return response

    def new_goal(self) -> np.ndarray:
        """Ask the driver for a reachable goal, publish and return it (m, frame ctr_base)."""
        conflict = joint_delta_conflict(self)
        if conflict:
            raise GraphError(conflict)
        response = self._call(self._sample_goal, SampleGoal.Request(), "sample_goal")
        if len(response.rotation_rad) != self.n_tubes:
            raise GraphError(f"sample_goal: the robot has {len(response.rotation_rad)} tubes, the trainer is configured "
                             f"for {self.n_tubes} (parameter tubes)")
        if response.goal.header.frame_id not in ("", BASE_FRAME):
            raise GraphError(f"sample_goal: goal in frame {response.goal.header.frame_id!r}, expected {BASE_FRAME!r}")
        goal = PointStamped()
        goal.header.stamp = self.get_clock().now().to_msg()
        goal.header.frame_id = BASE_FRAME
        goal.point = response.goal.point
        self._publish(self._goal_pub, goal)
        return np.array([goal.point.x, goal.point.y, goal.point.z])

    def randomize_robot(self) -> None:
        before = self._wait_state(1, None, timeout_s=self.param("connect_timeout_s"))
        self._call(self._reset_robot, ResetRobot.Request(randomize=True), "reset_robot")
        self._wait_state(before.joint_seq + 1, before)

    def wait_for_driver(self) -> None:
        """Until the driver subscribes to joint_delta and offers sample_goal (and reset_robot if needed)."""
        deadline = time.monotonic() + float(self.param("connect_timeout_s"))
        clients = [self._sample_goal] + ([self._reset_robot] if self.param("randomize_start") else [])
        while True:
            if self.stop_event.is_set():
                raise StopRequested()
            missing = [c.srv_name for c in clients if not c.service_is_ready()]
            if self._delta_pub.get_subscription_count() == 0:
                missing.append("a subscriber of joint_delta")
            if not missing:
                conflict = joint_delta_conflict(self)
                if conflict:
                    raise GraphError(conflict)
                return
            if time.monotonic() > deadline:
                raise GraphError(f"robot driver not found within {self.param('connect_timeout_s')} s: missing {', '.join(missing)}")
            time.sleep(0.05)


def prefill_paths(entries) -> list[Path]:
    """The .mcap files named by ``prefill_bags`` entries (files, bag folders, or folders of bags)."""
    files: list[Path] = []
    for entry in entries:
        path = Path(entry)
        if path.is_dir() and not any(path.glob("*.mcap")):
            found = sorted(path.rglob("*.mcap"))
            if not found:
                raise GraphError(f"prefill_bags: {entry!r} holds no .mcap file")
            files.extend(found)
        else:
            files.extend(mcap_files(path))
    return files


class GraphTrainer:
    """The training loop of :meth:`Trainer.run`, one robot on the ROS graph, with bags and signals."""

    def __init__(self, node: TrainerNode):
        from ctr_policy.train import Trainer

        self.node = node
        self.config = node.train_config()
        self.trainer = Trainer(self.config)
        self.trainer.env = GraphEnv(node, self.trainer.env)
        node.n_tubes = self.trainer.env.n_tubes
        self.out_dir = self.trainer.out_dir
        self.run_name = f"ros-{self.config.run_name()}"
        self.collect_s = 0.0
        self.steps_this_run = 0
        self.prefilled_transitions = 0
        self.prefill_skipped: dict[str, int] = {}
        self.stopped_by_signal = False
        self.error = ""
        self._checkpoint_refused = False

    def _bag_path(self, index: int) -> Path:
        return self.out_dir / "bags" / f"{self.run_name}_{self._stamp}_{index:04d}"

    def prefill(self) -> int:
        files = prefill_paths(self.node.param("prefill_bags"))
        if not files:
            return 0
        env, buffer = self.trainer.env, self.trainer.buffer
        report: dict = {}
        obs, achieved, goal, action = episodes_from_bags(files, env.n_tubes, env.limits.rotation_rad, env.limits.extension_m,
                                                         env.max_episode_steps, lengths_m=env.tubes.lengths_m, report=report)
        if report["skipped"]:
            self.node.get_logger().warning(f"prefill: skipped {sum(report['skipped'].values())} episode(s) or file(s): "
                                           f"{format_skipped(report)}")
        self.prefill_skipped = dict(report["skipped"])
        if len(obs) > buffer.capacity:
            obs, achieved, goal, action = (a[-buffer.capacity:] for a in (obs, achieved, goal, action))
        if len(obs):
            index = buffer.add_episodes(obs, achieved, goal, action)
            sample = buffer.sample(len(obs) * env.max_episode_steps, episodes=index)
            self.trainer.agent.features.update(sample.obs, sample.achieved, sample.goal)
        self.prefilled_transitions = len(obs) * env.max_episode_steps
        self.node.get_logger().info(f"prefill: {len(obs)} episodes ({self.prefilled_transitions} transitions) from {len(files)} bag file(s)")
        return self.prefilled_transitions

    def checkpoint(self) -> bool:
        """checkpoint.pt + replay.npz + policy.pt as one unit; False (and ``error`` set) if refused."""
        if self._checkpoint_refused:
            return False
        try:
            self.trainer.save_checkpoint({})
        except NonFiniteError as exc:
            self._checkpoint_refused = True
            self.error = f"checkpoint not written: {exc}"
            self.node.get_logger().error(self.error)
            return False
        return True

    def run(self) -> dict:
        node, trainer, c = self.node, self.trainer, self.config
        self.out_dir.mkdir(parents=True, exist_ok=True)
        if c.resume and trainer.load_checkpoint():
            node.get_logger().info(f"resumed from {self.out_dir / 'checkpoint.pt'} at episode {trainer.episodes}")
        params = {**dataclasses.asdict(c), **{n: node.param(n) for n in NODE_PARAMETERS}, "prefill_bags": node.param("prefill_bags")}
        (self.out_dir / "config.json").write_text(json.dumps(params, indent=2) + "\n")
        self._stamp = time.strftime("%Y%m%d_%H%M%S")
        episodes = int(node.param("episodes"))
        split = int(node.param("bag_split_episodes"))
        every = int(node.param("checkpoint_interval_episodes"))
        bag_index = 0
        node.open_bag(self._bag_path(bag_index))
        start_episodes = trainer.episodes
        try:
            self.prefill()
            node.wait_for_driver()
            if node.param("randomize_start"):
                node.randomize_robot()
            while not node.stop_event.is_set() and (episodes == 0 or trainer.episodes - start_episodes < episodes):
                done = trainer.episodes - start_episodes
                if split and done and done % split == 0 and done // split != bag_index:
                    bag_index = done // split
                    node.open_bag(self._bag_path(bag_index))
                node.episode_index = trainer.episodes
                before = trainer.env_steps
                t0 = time.perf_counter()
                trainer.collect_episodes()
                self.collect_s += time.perf_counter() - t0
                collected = trainer.env_steps - before
                self.steps_this_run += collected
                node.recorder.flush()
                if trainer.env_steps >= c.warmup_steps:
                    trainer.train_batch(int(round(c.updates_per_step * collected)))
                if (trainer.episodes - start_episodes) % every == 0 and not self.checkpoint():
                    break
                success = float(trainer.recent_success[-1]) if trainer.recent_success else 0.0
                node.get_logger().info(
                    f"episode {trainer.episodes}: success at the end {success:.0f}, "
                    f"{self.steps_this_run / max(self.collect_s, 1e-9):.0f} steps/s, buffer {trainer.buffer.transitions} transitions")
        except StopRequested:
            pass
        except (GraphError, BagError) as exc:
            self.error = str(exc)
            node.get_logger().error(self.error)
        finally:
            # A signal between episodes (during the updates or a checkpoint) ends the loop by its
            # condition, not by StopRequested: it is a stop by signal all the same.
            self.stopped_by_signal = node.stop_event.is_set()
            if self.stopped_by_signal:
                node.get_logger().info("stop requested: closing the bag and writing the checkpoint")
            node.close_bag()
            self.checkpoint()
        summary = {
            "run": str(self.out_dir), "episodes": trainer.episodes, "env_steps": trainer.env_steps, "updates": trainer.updates,
            "steps_this_run": self.steps_this_run, "collect_s": round(self.collect_s, 3),
            "steps_per_s": round(self.steps_this_run / self.collect_s, 1) if self.collect_s else 0.0,
            "prefilled_transitions": self.prefilled_transitions, "prefill_skipped": self.prefill_skipped, "buffer_transitions": trainer.buffer.transitions,
            "bags": [str(p) for p in node.bag_paths], "received": dict(node.received), "published": dict(node.published),
            "stopped_by_signal": self.stopped_by_signal, "error": self.error,
        }
        tmp = self.out_dir / "summary.json.tmp"
        tmp.write_text(json.dumps(summary, indent=2) + "\n")
        tmp.replace(self.out_dir / "summary.json")
        return summary


def main(args=None) -> None:
    from ctr_sim.node_help import exit_if_help

    exit_if_help("trainer_node", __doc__, [(n, d, t) for n, (d, t) in NODE_PARAMETERS.items()]
                 + [(f.name, FIELD_DEFAULTS.get(f.name, f.default), f.metadata.get("help", ""))
                    for f in dataclasses.fields(TrainConfig) if f.name not in EXCLUDED_FIELDS], args)
    from ctr_sim.dds_defaults import apply_local_discovery_default

    apply_local_discovery_default()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    # SingleThreadedExecutor spun in a thread: the main thread adds subscriptions (a new bag) while it
    # spins, which rclpy's EventsExecutor does not support (it hung here).
    executor = SingleThreadedExecutor()
    spinner = None
    code = 0
    try:
        try:
            node = TrainerNode()
        except Exception as exc:  # noqa: BLE001 - invalid parameters surface as rclpy exceptions
            print(f"trainer_node: invalid configuration: {exc}", file=sys.stderr, flush=True)
            raise SystemExit(2)

        def request_stop(signum, frame):  # noqa: ARG001 - signal handler signature
            node.stop_event.set()

        signal.signal(signal.SIGINT, request_stop)
        signal.signal(signal.SIGTERM, request_stop)
        graph_trainer = GraphTrainer(node)
        executor.add_node(node)
        spinner = threading.Thread(target=executor.spin, name="trainer_node_executor", daemon=True)
        spinner.start()
        try:
            summary = graph_trainer.run()
        except CheckpointError as exc:  # resume=true with a checkpoint that cannot be used
            print(f"trainer_node: {exc}", file=sys.stderr, flush=True)
            code = 2
        else:
            print(json.dumps(summary), flush=True)
            code = 1 if summary["error"] else 0
    finally:
        executor.shutdown(timeout_sec=1.0)
        if spinner is not None:
            spinner.join(timeout=2.0)
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        raise SystemExit(code)


if __name__ == "__main__":
    main()
