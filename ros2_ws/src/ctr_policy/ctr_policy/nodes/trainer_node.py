"""trainer_node: DDPG + HER training through the ROS graph, every episode recorded to an MCAP bag.

The learner and its loop are :class:`ctr_policy.learning.train.Trainer`'s (agent, HER buffer, noise,
tolerance schedule, :meth:`~ctr_policy.learning.train.Trainer.run`, checkpoints). This node gives it
:class:`GraphEnv`, which steps the robot that publishes ``joint_states`` and ``tip_pose`` (sim_node
now, a hardware driver later) instead of the batched NumPy simulator (one robot, so one episode per
batch), and :class:`GraphHooks`: bags, an episode budget, per-episode checkpoints, signals.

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
another node publishes on ``joint_delta`` (:mod:`ctr_policy.nodes.command_arbiter`).

Recording: ``joint_states``, ``tip_pose``, ``trainer/goal``, ``joint_delta`` and ``training_step`` to
``<output_dir>/bags/<run>_<k>/<run>_<k>_0.mcap`` (+ ``metadata.yaml``), one bag per run or, with
``bag_split_episodes`` N > 0, one per N episodes. What the trainer received is recorded in the
subscription callback that also feeds the learner (raw CDR bytes, receive time); what it
publishes is recorded as it is sent. The bag is flushed after every episode.

Outputs in ``output_dir``: ``checkpoint.pt`` + ``replay.npz`` (every ``checkpoint_interval_episodes``
and at the end, atomic, :meth:`Trainer.save_checkpoint`), ``policy.pt`` (weights only),
``config.json``, ``summary.json``. ``prefill_bags`` (bag files or folders) pre-fills the replay
buffer with the complete episodes recorded there (:func:`ctr_policy.bags.episodes_from_bags`).
SIGINT or SIGTERM: the episode in progress stops (its messages stay in the bag; it is not put
in the buffer), the bag is closed (summary, footer, metadata) and the checkpoint and policy written.

The step limits (``step_preset``) must be the robot driver's, given as ``max_rotation_step_rad`` /
``max_extension_step_m`` (sim_node's parameters and defaults: 5 deg, 1 mm = ``release``): the node
refuses to start when they differ. The tube count is checked against the driver's ``sample_goal``
answer and joint names.
"""

from __future__ import annotations

import dataclasses
import json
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

from ctr_policy.bags import BagError, episodes_from_bags, format_skipped, mcap_files
from ctr_policy.nodes.bag_recorder import BagRecorder
from ctr_policy.learning.checkpoint_io import CheckpointError
from ctr_policy.storage import SpaceReserve, StorageError, atomic_write_text, storage_error
from ctr_policy.nodes.command_arbiter import joint_delta_conflict
from ctr_policy.control.controller import answers_command, tip_matches_joints
from ctr_policy.learning.config import TrainConfig, field_kind, field_problems, field_range, option_name
from ctr_policy.deploy.file_checks import NonFiniteError
from ctr_policy.learning.train import Trainer, TrainingHooks
from ctr_sim.core.frames import BASE_FRAME, is_base_frame
from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS, StepLimits
from ctr_sim.core.mdp import action_size, action_to_joint_delta, goal_errors_m, is_success, joint_observation, observation_size, sparse_reward
from ctr_sim.ros_common.node_parameters import (STEP_LIMITS_SOURCE, NodeParameter, declare, help_rows, problem, renamed_problem,
                                                step_limit_parameters, step_limits_from)
from ctr_sim.ros_common.ros_conversions import joints_from_joint_state
from ctr_sim.core.tubes import resolve_tubes

# TrainConfig fields that are not parameters here: one robot, episodes instead of steps, no
# simulator evaluation, output_dir / checkpoint_interval_episodes instead, and no domain
# randomisation (the dr_* options perturb the simulator; the robot on the graph cannot be perturbed), and
# no workspace_goal_fraction (the goals come from the robot driver's sample_goal service).
RANDOMIZATION_FIELDS = {f.name for f in dataclasses.fields(TrainConfig) if f.name.startswith("dr_")}
SIMULATOR_ONLY_FIELDS = RANDOMIZATION_FIELDS | {"workspace_goal_fraction"}
EXCLUDED_FIELDS = {"num_envs", "total_steps", "eval_interval", "eval_goals", "eval_seed", "eval_tolerance_mm",
                   "checkpoint_interval", "out_dir", "progress"} | SIMULATOR_ONLY_FIELDS
# sim_node's default tube set. tolerance_decay_steps 0: tolerance_decay_fraction of the run's steps
# (episodes x episode steps), so a short run on the graph ends at the final tolerance too; with
# episodes 0 (until a signal) there is no budget, and the decay takes UNBOUNDED_DECAY_STEPS.
FIELD_DEFAULTS = {"tubes": "paper3", "tolerance_decay_steps": 0}
UNBOUNDED_DECAY_STEPS = 300_000
SUMMARY_RESERVE = ".summary.reserve"  # a few kB held in the run folder so that a full disk still gets summary.json
NODE_PARAMETERS = {
    "episodes": NodeParameter(20, "episodes to train for; 0 = until SIGINT/SIGTERM", "int", low=0, high=10**9),
    "output_dir": NodeParameter("", "run folder (default runs/ros-<tubes>-<noise>-<preset>-seed<seed>)", "str"),
    "checkpoint_interval_episodes": NodeParameter(10, "episodes between checkpoints (one is also written at the end)", "int", low=1, high=10**9),
    "bag_split_episodes": NodeParameter(0, "start a new bag every this many episodes; 0 = one bag per run", "int", low=0, high=10**9),
    "bag_flush_interval_s": NodeParameter(0.0, "seconds between flushes of the bag besides the one after every episode; 0 = only "
                                          "after every episode (a kill -9 loses at most the episode in progress)", unit="s", low=0.0, high=3600.0),
    "response_timeout_s": NodeParameter(5.0, "seconds to wait for the robot driver's answer (the state after a command, a service "
                                        "reply) before giving up (s)", unit="s", low=0.0, high=3600.0, low_open=True),
    "settle_timeout_s": NodeParameter(0.25, "seconds after which an unchanged state is taken as the result of a command (s)",
                                      unit="s", low=0.0, high=60.0, low_open=True),
    "connect_timeout_s": NodeParameter(30.0, "seconds to wait for the robot driver (subscriber of joint_delta, services, state)",
                                       unit="s", low=0.0, high=3600.0, low_open=True),
    "randomize_start": NodeParameter(True, "call reset_robot(randomize=true) before the first episode", "bool"),
    "state_qos": NodeParameter("reliable", "QoS of the joint_states/tip_pose subscriptions: 'reliable' or 'sensor_data'", "str",
                               choices=("reliable", "sensor_data")),
    # The robot driver's per-step limits (sim_node's parameters of the same names and defaults): step_preset
    # must give the same, or the learner would scale its actions by other step sizes than the robot applies.
    **step_limit_parameters("step_preset must give the same"),
}


# Former names of node parameters: given under one, the node refuses to start, naming the new one.
# (policy_node's state_timeout_s is its stale-state limit; this was trainer_node's "give up waiting".)
RENAMED_PARAMETERS = {"state_timeout_s": ("response_timeout_s", "trainer_node's time to wait for the robot driver's answer")}


def _config_rule(name: str):
    """TrainConfig's own rule on field ``name`` (:func:`ctr_policy.learning.config.field_problems`)."""
    def check(value) -> str | None:
        return field_problems(dataclasses.replace(TrainConfig(), **{name: value})).get(name)
    return check


def _config_parameter(f: dataclasses.Field) -> NodeParameter:
    kind = field_kind(f)
    low, high, low_open, high_open = field_range(f.name) or (None, None, False, False)
    return NodeParameter(FIELD_DEFAULTS.get(f.name, f.default), f.metadata.get("help", ""), kind, low=low, high=high,
                         low_open=low_open, high_open=high_open, read_only=True, check=_config_rule(f.name))


def _config_fields() -> list[dataclasses.Field]:
    return [f for f in dataclasses.fields(TrainConfig) if f.name not in EXCLUDED_FIELDS]


# Every parameter but prefill_bags (a string array, declared on its own): the TrainConfig fields, then the node's own.
# All read-only: a run's configuration is fixed when it starts.
PARAMETERS = {**{f.name: _config_parameter(f) for f in _config_fields()},
              **{name: dataclasses.replace(spec, read_only=True) for name, spec in NODE_PARAMETERS.items()}}


class StopRequested(Exception):
    """SIGINT/SIGTERM arrived: end the run now."""


class GraphError(RuntimeError):
    """The robot driver did not answer as expected (timeout, refused service, wrong tube count)."""


class GraphEnv:
    """The :class:`ctr_policy.learning.train.TrainingEnv` of one robot on the ROS graph.

    The MDP is the simulator's (:mod:`ctr_sim.core.mdp`: Eq. 2 observation, Eq. 9 reward at
    ``goal_tolerance_m``); :meth:`reset` asks the driver for a goal and :meth:`step` commands one
    joint increment and waits for the state that resulted, both through ``node``. ``episode`` is
    the index reported on ``training_step`` (:class:`GraphHooks` sets it before each episode).
    """

    num_envs = 1

    def __init__(self, node: "TrainerNode", config: TrainConfig) -> None:
        self.node = node
        self.tubes = resolve_tubes(config.tubes)
        self.n_tubes = self.tubes.n_tubes
        self.step_preset = config.step_preset
        self.limits = StepLimits.preset(config.step_preset)
        self.max_episode_steps = int(config.episode_steps or DEFAULT_EPISODE_STEPS[config.step_preset])
        self.obs_dim, self.action_dim = observation_size(self.n_tubes), action_size(self.n_tubes)
        self.goal_tolerance_m = config.tolerance_final_mm * 1e-3
        self.np_random = np.random.default_rng(config.seed)  # unused draws: the driver samples goals; kept for checkpoints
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

    def reset(self) -> dict[str, np.ndarray]:
        self.t = 0
        self.goal_m = self.node.new_goal()[None]
        return self._observe(self.node.current_state())

    def step(self, actions: np.ndarray):
        rotation_delta_rad, extension_delta_m = action_to_joint_delta(np.asarray(actions, float).reshape(-1), self.limits.rotation_rad, self.limits.extension_m)
        state = self.node.command(rotation_delta_rad, extension_delta_m, self._state)
        obs = self._observe(state)
        error = goal_errors_m(state.tip[None], self.goal_m)
        reward = sparse_reward(state.tip[None], self.goal_m, self.goal_tolerance_m)
        success = is_success(state.tip[None], self.goal_m, self.goal_tolerance_m)
        self.node.report_step(self.episode, self.t, float(reward[0]), float(error[0]), self.goal_tolerance_m, bool(success[0]))
        self.t += 1
        truncated = np.array([self.t >= self.max_episode_steps])
        return obs, reward, np.array([False]), truncated, {"is_success": success, "error_m": error}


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
        # An override of an undeclared parameter is ignored by rclpy; a dr_* option given here would be silently lost.
        given = sorted(SIMULATOR_ONLY_FIELDS & set(getattr(self, "_parameter_overrides", {})))
        if given:
            self.destroy_node()
            what = ("domain randomisation" if given[0] in RANDOMIZATION_FIELDS else "the share of workspace-uniform goals")
            why = ("which cannot be perturbed" if given[0] in RANDOMIZATION_FIELDS else "whose goals come from its sample_goal service")
            raise ValueError(f"{given[0]}: {what} is an option of the simulated training (python -m ctr_policy.train "
                             f"{option_name(given[0])}); trainer_node trains on the robot on the graph, {why}")
        renamed = renamed_problem(getattr(self, "_parameter_overrides", {}), RENAMED_PARAMETERS)
        if renamed:
            self.destroy_node()
            raise ValueError(renamed)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        declare(self, PARAMETERS)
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
        self.n_tubes = resolve_tubes(self.param("tubes")).n_tubes
        robot = step_limits_from(self.param)
        mismatch = StepLimits.preset(self.param("step_preset")).mismatch(robot, f"step_preset {self.param('step_preset')!r}", STEP_LIMITS_SOURCE)
        if mismatch:
            raise ValueError(f"step_preset: the learner's step sizes differ from the robot's limits: {mismatch}")
        self.received = {"/joint_states": 0, "/tip_pose": 0}
        self.published = {"/trainer/goal": 0, "/joint_delta": 0, "/training_step": 0}
        self.recorder: BagRecorder | None = None
        self.bag_paths: list[Path] = []
        reliable = QoSProfile(depth=10)
        self._goal_pub = self.create_publisher(PointStamped, "trainer/goal", reliable)
        self._delta_pub = self.create_publisher(JointDelta, "joint_delta", reliable)
        self._step_pub = self.create_publisher(TrainingStep, "training_step", QoSProfile(depth=100))
        self._sample_goal = self.create_client(SampleGoal, "sample_goal")
        self._reset_robot = self.create_client(ResetRobot, "reset_robot")
        from ctr_policy.nodes.trainer_diagnostics import trainer_diagnostics

        self._diagnostics = trainer_diagnostics(self)  # /diagnostics at 1 Hz

    # -- parameters
    def param(self, name: str):
        if name == "prefill_bags":
            return list(self.get_parameter_or(name, Parameter(name, Parameter.Type.STRING_ARRAY, [])).value or [])
        return self.get_parameter(name).value

    @staticmethod
    def _on_set_parameters(params) -> SetParametersResult:
        for p in params:
            value = p.value
            if p.type_ == Parameter.Type.INTEGER and p.name in PARAMETERS and PARAMETERS[p.name].kind == "float":
                value = float(value)
            reason = problem(PARAMETERS, p.name, value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def train_config(self) -> TrainConfig:
        values = {}
        for f in _config_fields():
            value = self.param(f.name)
            values[f.name] = float(value) if field_kind(f) == "float" else value
        c = TrainConfig(**values, num_envs=1, total_steps=2**62, progress=False)
        c.out_dir = self.param("output_dir") or f"runs/ros-{c.run_name()}"
        if c.tolerance_decay_steps == 0:  # the curriculum follows the episode budget (issue 33)
            from ctr_sim.core.limits import DEFAULT_EPISODE_STEPS

            run_steps = int(self.param("episodes")) * (c.episode_steps or DEFAULT_EPISODE_STEPS[c.step_preset])
            c.tolerance_decay_steps = max(1, round(c.tolerance_decay_fraction * run_steps)) if run_steps else UNBOUNDED_DECAY_STEPS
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
        self.recorder.add_topic("joint_states", JointState, self._state_qos(), self._on_joint_state)
        self.recorder.add_topic("tip_pose", PoseStamped, self._state_qos(), self._on_tip)

    def _state_qos(self) -> QoSProfile:
        return QoSProfile(depth=10) if self.param("state_qos") == "reliable" else qos_profile_sensor_data

    def close_bag(self) -> None:
        if self.recorder is not None:
            self.recorder.close()

    def _publish(self, publisher, msg) -> None:
        self.recorder.publish(publisher, msg)
        self.published[publisher.topic_name] += 1

    # -- state
    def _on_joint_state(self, msg: JointState) -> None:
        self.received["/joint_states"] += 1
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
        """The robot's answer to a command, by policy_node's fresh-state rule (:mod:`ctr_policy.control.controller`:
        :func:`~ctr_policy.control.controller.tip_matches_joints`, :func:`~ctr_policy.control.controller.answers_command`):
        the first state with joint seq >= ``min_seq`` and a tip stamped no earlier than its joints whose
        joints moved from ``previous`` (None: any), or once ``settle_timeout_s`` passed the newest one with
        seq >= ``min_seq`` or, when given, ``settled_min_seq`` (at most ``min_seq``: a state from before the
        wait). GraphError after ``timeout_s`` (default ``response_timeout_s``)."""
        start = time.monotonic()
        settle_s = float(self.param("settle_timeout_s"))
        deadline = start + float(timeout_s or self.param("response_timeout_s"))
        before = None if previous is None else (previous.alpha, previous.beta)
        with self._cv:
            while True:
                if self.stop_event.is_set():
                    raise StopRequested()
                joint, tip = self._joint, self._tip
                if joint is not None and tip is not None and tip_matches_joints(joint[2], tip[1]):
                    waited_s = time.monotonic() - start
                    if answers_command(joint[3] >= min_seq, waited_s, settle_s, before, joint[:2]) or (
                            settled_min_seq is not None and waited_s >= settle_s and joint[3] >= settled_min_seq):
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
        deadline = time.monotonic() + float(self.param("response_timeout_s"))
        while not done.wait(0.02):
            if self.stop_event.is_set():
                raise StopRequested()
            if time.monotonic() > deadline:
                raise GraphError(f"{what}: no answer from {client.srv_name} within {self.param('response_timeout_s')} s")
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
        frame = response.goal.header.frame_id  # the driver's base frame: ctr_base, or <frame_prefix>ctr_base of one robot of several
        if not is_base_frame(frame, prefixed=True):
            raise GraphError(f"sample_goal: goal in frame {frame!r}, expected the robot's base frame ({BASE_FRAME!r}, or prefixed)")
        goal = PointStamped()
        goal.header.stamp = self.get_clock().now().to_msg()
        goal.header.frame_id = frame or BASE_FRAME
        goal.point = response.goal.point
        self._publish(self._goal_pub, goal)
        return np.array([goal.point.x, goal.point.y, goal.point.z])

    def randomize_robot(self) -> None:
        before = self._wait_state(1, None, timeout_s=self.param("connect_timeout_s"))
        self._call(self._reset_robot, ResetRobot.Request(randomize=True), "reset_robot")
        self._wait_state(before.joint_seq + 1, before)

    def wait_for_driver(self) -> None:
        """Until the driver subscribes to joint_delta, offers sample_goal (and reset_robot if needed) and has
        sent a joint_states of this trainer's joints; GraphError naming what is missing or mismatched."""
        deadline = time.monotonic() + float(self.param("connect_timeout_s"))
        clients = [self._sample_goal] + ([self._reset_robot] if self.param("randomize_start") else [])
        probed = []  # one joint_states, unrecorded (the bag opens only once the driver is accepted)
        probe = self.create_subscription(JointState, "joint_states", probed.append, self._state_qos())
        try:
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
                    if probed:
                        try:
                            joints_from_joint_state(probed[0], self.n_tubes)
                        except ValueError as exc:  # another robot: its joints are not this trainer's (names both sides)
                            raise GraphError(f"joint_states: {exc} (the trainer is configured for {self.n_tubes} tubes, "
                                             f"tubes:={self.param('tubes')})") from None
                        return
                    missing.append("a joint_states message")
                if time.monotonic() > deadline:
                    raise GraphError(f"robot driver not found within {self.param('connect_timeout_s')} s: missing {', '.join(missing)}")
                time.sleep(0.05)
        finally:
            self.destroy_subscription(probe)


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


class GraphHooks(TrainingHooks):
    """trainer_node's part of :meth:`ctr_policy.learning.train.Trainer.run`: one robot on the ROS graph.

    Start: the driver check (:meth:`TrainerNode.wait_for_driver`; a refusal writes nothing, not even
    the run folder), resume (``resume``), ``config.json``, the first bag, the replay pre-fill from bags
    (through :meth:`Trainer.store_episodes`, the path of collected episodes) and a random start. Per episode: bag rotation (``bag_split_episodes``), a flush after collection,
    a checkpoint every ``checkpoint_interval_episodes``. The run ends after ``episodes`` episodes
    (0: never), on SIGINT/SIGTERM (``node.stop_event``) or on a driver or bag error (kept in
    ``error``); the bag is closed and the checkpoint written in every case.
    """

    def __init__(self, node: TrainerNode):
        self.node = node
        self.collect_s = 0.0
        self.steps_this_run = 0
        self.prefilled_transitions = 0
        self.prefill_skipped: dict[str, int] = {}
        self.stopped_by_signal = False
        self.error = ""
        self._checkpoint_refused = False
        self._opened = False  # the run folder was opened (start got past the driver check)
        self._bag_index = 0
        self._t0 = 0.0

    def _bag_path(self, trainer: Trainer, index: int) -> Path:
        return trainer.out_dir / "bags" / f"ros-{trainer.config.run_name()}_{self._stamp}_{index:04d}"

    def prefill(self, trainer: Trainer) -> int:
        files = prefill_paths(self.node.param("prefill_bags"))
        if not files:
            return 0
        env, buffer = trainer.env, trainer.buffer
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
            trainer.store_episodes(obs, achieved, goal, action)
        self.prefilled_transitions = len(obs) * env.max_episode_steps
        self.node.get_logger().info(f"prefill: {len(obs)} episodes ({self.prefilled_transitions} transitions) from {len(files)} bag file(s)")
        return self.prefilled_transitions

    def checkpoint(self, trainer: Trainer) -> bool:
        """checkpoint.pt + replay.npz + policy.pt as one unit; False (and ``error`` set) if refused."""
        if self._checkpoint_refused:
            return False
        try:
            trainer.save_checkpoint({})
        except NonFiniteError as exc:
            self._checkpoint_refused = True
            self._note_error(f"checkpoint not written: {exc}")
            return False
        except StorageError as exc:  # a full disk: the previous checkpoint stays current, no .tmp folder is left
            self._checkpoint_refused = True
            self._note_error(f"checkpoint not written: {exc}")
            return False
        return True

    def _note_error(self, text: str) -> None:
        """Log an error; the first one of the run is the summary's ``error`` (a full disk fails every later write too)."""
        self.node.get_logger().error(text)
        if not self.error:
            self.error = text

    # -- TrainingHooks
    def start(self, trainer: Trainer) -> None:
        node, c = self.node, trainer.config
        node.wait_for_driver()  # refused before anything is written: no run folder for a run that never started
        self._opened = True
        if trainer.open_run_folder():
            node.get_logger().info(f"resumed from {trainer.out_dir / 'checkpoint.pt'} at episode {trainer.episodes}")
        params = {**dataclasses.asdict(c), **{n: node.param(n) for n in NODE_PARAMETERS}, "prefill_bags": node.param("prefill_bags")}
        (trainer.out_dir / "config.json").write_text(json.dumps(params, indent=2) + "\n")
        self._stamp = time.strftime("%Y%m%d_%H%M%S")
        self.budget = int(node.param("episodes"))
        self.split = int(node.param("bag_split_episodes"))
        self.every = int(node.param("checkpoint_interval_episodes"))
        self.start_episodes = trainer.episodes
        # room for summary.json however full the disk gets (released just before it is written)
        self._reserve = SpaceReserve(trainer.out_dir / SUMMARY_RESERVE)
        node.open_bag(self._bag_path(trainer, 0))
        self.prefill(trainer)
        if node.param("randomize_start"):
            node.randomize_robot()

    def done(self, trainer: Trainer) -> bool:
        return (self.node.stop_event.is_set() or self._checkpoint_refused
                or (self.budget != 0 and trainer.episodes - self.start_episodes >= self.budget))

    def before_collect(self, trainer: Trainer) -> None:
        done = trainer.episodes - self.start_episodes
        if self.split and done and done % self.split == 0 and done // self.split != self._bag_index:
            self._bag_index = done // self.split
            self.node.open_bag(self._bag_path(trainer, self._bag_index))
        trainer.env.episode = trainer.episodes  # the index GraphEnv reports on training_step
        self._t0 = time.perf_counter()

    def after_collect(self, trainer: Trainer, collected: int) -> None:
        self.collect_s += time.perf_counter() - self._t0
        self.steps_this_run += collected
        self.node.recorder.flush()

    def after_update(self, trainer: Trainer, collected: int) -> None:
        if (trainer.episodes - self.start_episodes) % self.every == 0 and not self.checkpoint(trainer):
            return  # refused: done() ends the run
        success = float(trainer.recent_success[-1]) if trainer.recent_success else 0.0
        self.node.get_logger().info(
            f"episode {trainer.episodes}: success at the end {success:.0f}, "
            f"{self.steps_this_run / max(self.collect_s, 1e-9):.0f} steps/s, buffer {trainer.buffer.transitions} transitions")

    def finish(self, trainer: Trainer, exc: BaseException | None) -> dict:
        node = self.node
        if isinstance(exc, CheckpointError):  # resume=true with a checkpoint that cannot be used: nothing to save
            raise exc
        if isinstance(exc, (GraphError, BagError)):
            self._note_error(str(exc))
        if not self._opened:  # refused at the driver check, or stopped before it: nothing was written, nothing is
            if exc is not None and not isinstance(exc, (StopRequested, GraphError)):
                raise exc
            self.stopped_by_signal = node.stop_event.is_set()
            return {"run": str(trainer.out_dir), "episodes": trainer.episodes, "env_steps": trainer.env_steps, "updates": trainer.updates,
                    "steps_this_run": 0, "bags": [], "stopped_by_signal": self.stopped_by_signal, "error": self.error,
                    "written": False}
        # A signal between episodes (during the updates or a checkpoint) ends the loop by done(),
        # not by StopRequested: it is a stop by signal all the same.
        self.stopped_by_signal = node.stop_event.is_set()
        if self.stopped_by_signal:
            node.get_logger().info("stop requested: closing the bag and writing the checkpoint")
        try:
            node.close_bag()
        except BagError as bag_exc:  # a full disk: the bag file is closed all the same; the checkpoint is still tried
            self._note_error(str(bag_exc))
        self.checkpoint(trainer)
        if exc is not None and not isinstance(exc, (StopRequested, GraphError, BagError)):
            raise exc  # anything else: bag closed and checkpoint written, then it propagates
        summary = {
            "run": str(trainer.out_dir), "episodes": trainer.episodes, "env_steps": trainer.env_steps, "updates": trainer.updates,
            "steps_this_run": self.steps_this_run, "collect_s": round(self.collect_s, 3),
            "steps_per_s": round(self.steps_this_run / self.collect_s, 1) if self.collect_s else 0.0,
            "prefilled_transitions": self.prefilled_transitions, "prefill_skipped": self.prefill_skipped, "buffer_transitions": trainer.buffer.transitions,
            "bags": [str(p) for p in node.bag_paths], "received": dict(node.received), "published": dict(node.published),
            "stopped_by_signal": self.stopped_by_signal, "error": self.error,
        }
        reserve = getattr(self, "_reserve", None)
        if reserve is not None:
            reserve.release()
        try:
            atomic_write_text(trainer.out_dir / "summary.json", json.dumps(summary, indent=2) + "\n")
        except OSError as write_exc:  # the temporary file is removed
            failure = storage_error(trainer.out_dir / "summary.json", write_exc)
            self._note_error(str(failure))
            summary["error"] = self.error
        return summary


class GraphTrainer:
    """A :class:`Trainer` on :class:`GraphEnv` with :class:`GraphHooks`: what ``main`` (and the tests) run."""

    def __init__(self, node: TrainerNode):
        self.node = node
        self.config = node.train_config()
        self.env = GraphEnv(node, self.config)
        self.trainer = Trainer(self.config, env=self.env)
        self.hooks = GraphHooks(node)
        self.out_dir = self.trainer.out_dir

    def run(self) -> dict:
        return self.trainer.run(self.hooks)


def main(args=None) -> None:
    from ctr_sim.ros_common.node_help import exit_if_help

    exit_if_help("trainer_node", __doc__, help_rows(NODE_PARAMETERS) + help_rows(
        {n: s for n, s in PARAMETERS.items() if n not in NODE_PARAMETERS}), args)
    from ctr_sim.ros_common.dds_defaults import apply_dds_defaults

    apply_dds_defaults()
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
