"""policy_node: a trained policy driving a concentric tube robot on the ROS graph (thin adapter).

The control logic (goal checks, the stale-state gate, action scaling, the path schedule) lives in
:mod:`ctr_policy.control.controller`, the task's state machine (success, timeouts, feedback pacing,
cancel) in :mod:`ctr_policy.control.reach_task`; this node only translates between topics/actions and them.

Subscribes
    ``joint_states`` (sensor_msgs/JointState, names ``tube_<i>_rotation`` / ``tube_<i>_extension``)
        and ``tip_pose`` (geometry_msgs/PoseStamped, frame ``ctr_base``): the robot state, best
        effort (matches reliable and best-effort publishers). With ``state_topic:=robot_state``
        instead ``robot_state`` (ctr_interfaces/RobotState, sim_node's): both in one message, so one
        message per state reaches the node instead of two (the fast path of a 1 kHz loop).
    ``goal`` (geometry_msgs/PointStamped, metres): reach this point. Goals, paths and clicked points
        may be in any frame with a transform to the base frame ``<frame_prefix>ctr_base`` on
        ``/tf`` / ``/tf_static`` (``world``, ``ctr_goal_plane``, ...): they are transformed at their
        stamp, and refused naming the frame when no transform exists (:mod:`ctr_policy.nodes.goal_frames`).
    ``goal_pose`` (geometry_msgs/PoseStamped, RViz's "2D Goal Pose") and ``clicked_point``
        (geometry_msgs/PointStamped, RViz's "Publish Point"): the same, with the same checks; of a
        pose only the position is used (the tip's orientation is not controlled: the policy reaches
        positions, Eq. 8). With RViz's fixed frame ``ctr_goal_plane`` (published by this node,
        ``goal_plane_z_m`` above the base) the 2-D tools give goals at that height in the workspace.
    ``path`` (nav_msgs/Path, any frame as ``goal``): follow its positions in order.
Publishes
    ``joint_delta`` (ctr_interfaces/JointDelta, reliable, stamped with the node clock), or with
        ``command_interface:=joint_commands`` absolute targets on ``joint_commands`` (sensor_msgs/JointState,
        topic_based_ros2_control's convention; :mod:`ctr_policy.nodes.command_output`): one policy
        step per message, at most ``control_rate_hz``, only while a goal or path is active and the
        state is fresh, and each computed from a state newer than the previous command.
    ``current_goal`` (geometry_msgs/PointStamped, transient local): the point the policy drives to
        now (the goal, or the current waypoint of a path); ``current_path`` (nav_msgs/Path,
        transient local): the active path; ``goal_markers`` (visualization_msgs/MarkerArray): both
        as markers for RViz / Foxglove.
    ``/diagnostics`` (diagnostic_msgs/DiagnosticArray, 1 Hz): controller, policy file, command rate,
        stale state, refusals (:mod:`ctr_policy.nodes.policy_diagnostics`); ``/tf_static`` the goal plane.
Actions
    ``reach_goal`` (ctr_interfaces/ReachGoal) and ``follow_path`` (ctr_interfaces/FollowPath).
    Invalid requests are accepted and aborted at once with ``message`` naming the field, so the
    caller learns why (rules and limits: :mod:`ctr_policy.deploy.policy_validation`, e.g. a request's
    ``tolerance_m`` and at most 10 000 poses). A new goal or path (topic or action) preempts the
    active one. A goal or path is refused while another node publishes on ``joint_delta``
    (trainer_node, a second policy_node: :mod:`ctr_policy.nodes.command_arbiter`), so two controllers
    never drive the robot at once. A non-finite state is ignored; a non-finite policy output
    sends no command and aborts the goal. Goals are also refused, and the active one aborted,
    naming both sides, while the state is of another tube count than ``tubes``, the driver's own
    ``tubes`` parameter names other tubes (:mod:`ctr_policy.nodes.driver_tubes`), or the state comes
    from two publishers at once (:mod:`ctr_policy.nodes.robot_match`, docs/faults.md); a path goal's poses
    are not kept after they are read (:mod:`ctr_policy.nodes.goal_memory`).

A goal ends when the tip is within the tolerance (success), on its timeout, or when cancelled
(:class:`ctr_policy.control.reach_task.ReachTask`); after that no commands are sent and the robot holds still. Paths follow
:class:`ctr_policy.control.controller.PathFollower`: the policy's goal is the current waypoint; the node
advances when the tip is within tolerance of it or after ``path_steps_per_waypoint`` commands
(``approach_steps`` for the first waypoint).

Executor: one single-threaded executor serves subscriptions, timer and actions without blocking
and without locks (a MultiThreadedExecutor would add thread hand-offs to every control step).
An accepted goal is handed to the control loop at once (``handle_accepted_callback``), and only
when it ends is ``goal_handle.execute()`` called, whose execute callback sets the final state and
returns the stored result in the same executor pass. So no coroutine waits while the robot moves:
rclpy's tasks that await a future are resumed on every ``spin_once`` (ros2/rclpy#1405), which under
the EventsExecutor was a busy loop costing a whole core. The goal's status is therefore ACCEPTED
while it runs (feedback is published as usual) and becomes EXECUTING and final in one step.
Which one is the ``executor`` parameter (:mod:`ctr_sim.ros_common.executors`): rclpy's Python
SingleThreadedExecutor by default, or its C++ EventsExecutor for control rates of 500 Hz-1 kHz.
With ``realtime_priority`` above 0 every thread of the node runs on SCHED_FIFO once it spins
(:mod:`ctr_sim.ros_common.realtime`), so other busy processes no longer delay the control step.
"""

from __future__ import annotations

import math
import time

import numpy as np
from ctr_interfaces.action import FollowPath, ReachGoal
from ctr_interfaces.msg import RobotState
from geometry_msgs.msg import PointStamped, PoseStamped
from nav_msgs.msg import Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import CancelResponse, GoalResponse
from rclpy.node import Node
from rclpy.qos import QoSProfile, qos_profile_sensor_data
from sensor_msgs.msg import JointState

from ctr_policy.deploy import policy_validation
from ctr_policy.nodes.command_arbiter import joint_delta_conflict
from ctr_policy.nodes.goal_memory import release_request
from ctr_policy.nodes.robot_match import RobotMatch
from ctr_policy.nodes.command_output import PARAMETER as COMMAND_INTERFACE_PARAMETER
from ctr_policy.nodes.goal_frames import PARAMETERS as GOAL_FRAME_PARAMETERS
from ctr_policy.control.controllers import CONTROLLERS, DEFAULT_CONTROLLER, NEEDS_POLICY
from ctr_policy.control.controller import (
    CommandSchedule,
    GoalCheck,
    StateGate,
    check_goal,
    command_moves_joints,
    policy_increments,
    policy_step_sizes,
    policy_tube_problem,
)
from ctr_policy.control.reach_task import ReachTask, TaskFeedback
from ctr_sim.ros_common.executors import EXECUTOR_PARAMETER
from ctr_sim.ros_common.realtime import REALTIME_PRIORITY_PARAMETER
from ctr_sim.core.limits import StepLimits
from ctr_sim.ros_common.node_parameters import (STEP_LIMITS_SOURCE, NodeParameter, at_least_a_hundredth_hz, declare, help_rows,
                                                step_limit_parameters, step_limits_from)
from ctr_sim.ros_common.node_parameters import problem as parameter_problem
from ctr_sim.ros_common.ros_conversions import JointSetMismatch, joints_from_joint_state, point_msg, stamp_to_s
from ctr_sim.ros_common.service_qos import KEEP_ALL, GuardedActionServer, request_qos
from ctr_sim.core.tubes import TubeSetError, resolve_tubes

STATE_TOPICS = ("joint_states", "robot_state")  # joint_states + tip_pose, or both in one RobotState message

PARAMETERS = {
    "policy_path": NodeParameter("", "policy file (.pt); empty = the shipped policy for 'tubes'; not loaded by the jacobian and fine "
                                 "controllers, which need none (read-only)", "str", read_only=True),
    "tubes": NodeParameter("paper3", "tube set of the robot: 'paper2'..'paper4' or a YAML path; must match the policy and sim (read-only)",
                           "str", read_only=True),
    "control_rate_hz": NodeParameter(100.0, "largest command rate (Hz)", unit="Hz", low=0.0, high=2000.0, low_open=True,
                                     check=at_least_a_hundredth_hz),  # a slower timer's period overflows rclpy's timer
    "catch_up_periods": NodeParameter(1, "command periods of lateness the rate schedule makes up for after a stall, by sending "
                                      "each command as soon as a newer state arrives; a longer backlog is dropped", "int", low=1, high=1000),
    "goal_tolerance_m": NodeParameter(0.001, "default goal / waypoint tolerance (m); may change at run time", unit="m",
                                      low=0.0, high=0.1, low_open=True),
    "state_timeout_s": NodeParameter(0.5, "no joint_states within this long (s): the state is stale and no command is sent", unit="s",
                                     low=0.0, high=60.0, low_open=True),
    "workspace_margin_m": NodeParameter(0.005, "goals farther than this from every sampled reachable tip are refused (m)", unit="m",
                                        low=0.0, high=0.05, low_open=True),
    "goal_timeout_s": NodeParameter(30.0, "default time limit of a goal (s)", unit="s", low=0.0, high=3600.0, low_open=True),
    "path_timeout_s": NodeParameter(120.0, "default time limit of a whole path (s)", unit="s", low=0.0, high=36000.0, low_open=True),
    "path_steps_per_waypoint": NodeParameter(10, "commands on one waypoint before moving on to the next", "int", low=1, high=100_000),
    "approach_steps": NodeParameter(300, "commands allowed to reach the first waypoint of a path", "int", low=1, high=1_000_000),
    "settle_s": NodeParameter(0.02, "a command that changed no joint counts as applied after this long (s)", unit="s",
                              low=0.0, high=1.0, low_open=True),
    "controller": NodeParameter(DEFAULT_CONTROLLER, "what computes the commands: policy, jacobian (damped least squares on the nominal "
                                "kinematics), fine or policy+fine (the default: the best measured; ctr_policy.control.controllers; "
                                "read-only)", "str",
                                choices=CONTROLLERS, read_only=True),
    "hold_and_average_window": NodeParameter(0, "0: off; N: the controller behind hold-and-average (near the goal the robot holds "
                                             "still and averages up to N state readings before a command, holding within 0.5 mm: "
                                             "for a noisy tracker; ctr_policy.control.measurement_averaging); read-only", "int",
                                             low=0, high=1000, read_only=True),
    "action_queue_depth": NodeParameter(KEEP_ALL, "request queues of reach_goal and follow_path (goal, result and cancel "
                                        "requests): 0 keeps all (no goal of a burst is dropped); N keeps the last N (a burst "
                                        "beyond N loses goals without a word; rclpy's default is 10); docs/faults.md; read-only",
                                        "int", low=0, high=100_000, read_only=True, note="(0 = keep all)"),
    "command_interface": COMMAND_INTERFACE_PARAMETER,
    **GOAL_FRAME_PARAMETERS,
    "executor": EXECUTOR_PARAMETER,
    "realtime_priority": REALTIME_PRIORITY_PARAMETER,
    "state_topic": NodeParameter("joint_states", "where the robot state comes from: joint_states (with tip_pose), or robot_state "
                                 "(ctr_interfaces/RobotState: joints and tip in one message; read-only)", "str",
                                 choices=STATE_TOPICS, read_only=True),
    # The robot driver's per-step limits (sim_node's parameters of the same names and defaults): a policy
    # trained with other step sizes would command other increments than it learned, so it is refused.
    **step_limit_parameters("the policy's step size must equal it (read-only)"),
}


class PolicyNode(Node):
    """See the module docstring."""

    PACING_SLACK_S = 1e-3  # a command may go out this much before its slot (timer jitter)
    RESULT_KEEP_S = 60
    REFUSAL_LOG_PERIOD_S = 1.0

    def __init__(self, **node_kwargs):
        super().__init__("policy_node", **node_kwargs)
        declare(self, PARAMETERS)
        problems = [p for p in (parameter_problem(PARAMETERS, n, self._param(n)) for n in PARAMETERS) if p]
        if problems:
            raise ValueError("; ".join(problems))
        try:
            self.tubes = resolve_tubes(self._param("tubes"))
        except TubeSetError as exc:
            raise ValueError(f"tubes: {exc}") from exc
        self.n_tubes = self.tubes.n_tubes
        robot_limits = step_limits_from(self._param)
        name = self._param("controller")
        if name not in NEEDS_POLICY:  # jacobian, fine: model-based, no policy file is read or checked
            path = ""
            self.policy = None
            self.step_sizes = (robot_limits.rotation_rad, robot_limits.extension_m)
        else:
            path = self._load_policy(robot_limits)
        from ctr_policy.control.controllers import make_controller

        # the controller gets the policy's step limits: its actions are scaled by them below
        # the plain policy is used as it is: NumpyPolicy's one-sample act_state is the fast path of policy_increments
        self.controller = self.policy if name == "policy" else make_controller(name, self.tubes, StepLimits(*self.step_sizes), self.policy)
        window = int(self._param("hold_and_average_window"))
        if window:  # a noisy tracker: hold still and average near the goal (docs/cosserat.md, rung 4)
            from ctr_policy.control.measurement_averaging import AveragingSettings, HoldAndAverage
            from ctr_policy.control.controllers import as_controller

            self.controller = HoldAndAverage(as_controller(self.controller), self.n_tubes, AveragingSettings(window=window))
        self._finish_init(path)

    def _load_policy(self, robot_limits: StepLimits) -> str:
        """Load and check the policy file (tube set, step sizes); returns its path. ValueError naming the field."""
        from ctr_policy.deploy.numpy_policy import NumpyPolicy
        from ctr_policy.deploy.policy_io import Policy, PolicyFileError, load_policy
        from ctr_policy.deploy.policy_paths import default_policy_path

        path = self._param("policy_path") or str(default_policy_path(self.n_tubes))
        try:
            import torch

            torch.set_num_threads(1)  # torch only loads the file; inference runs in NumPy
            self.policy = load_policy(path)
            if isinstance(self.policy, Policy):  # the torch actor's actions without torch overhead (other
                self.policy = NumpyPolicy(self.policy)  # objects with Policy's interface are used as they are)
        except PolicyFileError as exc:
            raise ValueError(f"policy_path: {exc}") from exc
        problem = policy_tube_problem(self.policy, self.tubes)
        if problem:
            raise ValueError(f"policy_path / tubes: {problem}")
        self.step_sizes = policy_step_sizes(self.policy)
        mismatch = StepLimits(*self.step_sizes).mismatch(robot_limits, "policy", STEP_LIMITS_SOURCE)
        if mismatch:
            raise ValueError(f"policy_path: {path!r} was trained with other step sizes than the robot's limits: {mismatch}")
        return path

    def _finish_init(self, path: str) -> None:
        from ctr_policy.control.workspace import Workspace
        from ctr_policy.nodes.command_output import CommandOutput
        from ctr_policy.nodes.goal_frames import GoalFrames

        self.workspace = Workspace(self.tubes, margin_m=float(self._param("workspace_margin_m")))
        self.gate = StateGate(float(self._param("state_timeout_s")), float(self._param("settle_s")))
        self.task: ReachTask | None = None  # the active goal or path (ctr_policy.control.reach_task)
        self.commands_sent = 0
        self.last_refusal = ""
        self.last_outcome = ""
        self.states_ignored = 0
        self.refusals = 0
        self._refusal_logged_s: dict[str, float] = {}  # field -> when last logged (monotonic s)

        # the robot on the state topics must be of this tube count and the only one (ctr_policy.nodes.robot_match)
        with_info = self._param("executor") != "events"  # rclpy's EventsExecutor passes no message info (robot_match)
        self.robot_match = RobotMatch(self, ("robot_state",) if self._param("state_topic") == "robot_state" else ("joint_states", "tip_pose"),
                                      self.n_tubes, f"policy_node tubes:={self._param('tubes')} " + (f"(policy {path})" if path else f"(controller {self._param('controller')})"),
                                      sequence_numbers=with_info, tubes=self.tubes)
        self.goal_frames = GoalFrames(self, self._param("frame_prefix"), float(self._param("goal_plane_z_m")))
        self._tf_pending, self._tf_deadline, self._tf_timer = None, None, None  # a goal waiting for its transform
        self.command_output = CommandOutput(self, self._param("command_interface"), self.n_tubes, self.goal_frames.base_frame)
        if self._param("state_topic") == "robot_state":
            self.create_subscription(RobotState, "robot_state", self._state_callback(self._on_robot_state, with_info), qos_profile_sensor_data)
        else:
            self.create_subscription(JointState, "joint_states", self._state_callback(self._on_joint_states, with_info), qos_profile_sensor_data)
            self.create_subscription(PoseStamped, "tip_pose", self._state_callback(self._on_tip_pose, with_info), qos_profile_sensor_data)
        self.create_subscription(PointStamped, "goal", self._on_goal_topic, QoSProfile(depth=10))
        # RViz's goal tools beside `goal` (same checks; of a pose only the position is used).
        self.create_subscription(PoseStamped, "goal_pose", lambda m: self._on_goal_point(m.pose.position, m.header, "goal_pose",
                                                                                        "goal_pose.pose.position"), QoSProfile(depth=10))
        self.create_subscription(PointStamped, "clicked_point", lambda m: self._on_goal_point(m.point, m.header, "clicked_point"), QoSProfile(depth=10))
        from ctr_policy.nodes.goal_display import GoalDisplay

        self._display = GoalDisplay(self, self.goal_frames.base_frame)
        self.create_subscription(Path, "path", self._on_path_topic, QoSProfile(depth=1))
        self.action_servers = {}
        requests = request_qos(int(self._param("action_queue_depth")))
        self._outcomes: dict[bytes, tuple[str, object]] = {}  # goal id -> (status, result), until _conclude_goal
        for name, action_type, accept in (
            ("reach_goal", ReachGoal, self._accept_reach),
            ("follow_path", FollowPath, self._accept_path),
        ):
            self.action_servers[name] = GuardedActionServer(
                self, action_type, name, execute_callback=self._conclude_goal, handle_accepted_callback=accept,
                goal_callback=lambda _request: GoalResponse.ACCEPT,
                cancel_callback=lambda _handle: CancelResponse.ACCEPT,
                # rclpy keeps every finished goal's result for result_timeout (default 900 s: about
                # 80 kB a goal); clients ask for it on acceptance, so a minute is plenty. Request
                # queues that keep all by default (rclpy's is keep-last 10), so that every goal of
                # a burst (each preempting the one before) is answered and gets its result; an
                # answer DDS refuses is logged, never raised (GuardedActionServer, docs/faults.md).
                result_timeout=self.RESULT_KEEP_S,
                goal_service_qos_profile=requests, result_service_qos_profile=requests, cancel_service_qos_profile=requests,
            )
        self._timer = None
        self._schedule = CommandSchedule(1.0 / float(self._param("control_rate_hz")), int(self._param("catch_up_periods")), self.PACING_SLACK_S)
        self._make_timer()
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        from ctr_policy.nodes.policy_diagnostics import policy_diagnostics

        self._diagnostics = policy_diagnostics(self, path)  # /diagnostics at 1 Hz
        self.get_logger().info(
            f"controller {self._param('controller')}, policy {path or '(none)'} ({self.n_tubes} tubes, {self._param('tubes')}; inference: "
            f"{getattr(self.policy, 'inference_path', type(self.policy).__name__) if self.policy is not None else 'model-based'}), control at <= {self._param('control_rate_hz')} Hz, "
            f"tolerance {self._param('goal_tolerance_m') * 1e3:.3g} mm"
        )

    # --- parameters ---------------------------------------------------------------------------
    def _param(self, name: str):
        return self.get_parameter(name).value

    def _on_set_parameters(self, params) -> SetParametersResult:
        for p in params:
            reason = parameter_problem(PARAMETERS, p.name, p.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, params) -> None:
        names = {p.name for p in params}
        self.gate.state_timeout_s = float(self._param("state_timeout_s"))
        self.gate.settle_s = float(self._param("settle_s"))
        self._schedule.catch_up_periods = int(self._param("catch_up_periods"))
        if "goal_plane_z_m" in names:
            self.goal_frames.set_plane(float(self._param("goal_plane_z_m")))
        if "workspace_margin_m" in names:
            self.workspace.set_margin(float(self._param("workspace_margin_m")))
        if "control_rate_hz" in names:
            self._make_timer()

    def _make_timer(self) -> None:
        if self._timer is not None:
            self.destroy_timer(self._timer)
        self._period_s = self._schedule.period_s = 1.0 / float(self._param("control_rate_hz"))
        # The timer ticks at the control rate while a goal or path is active (cancelled in between:
        # an idle node does not wake). Its ticks are the command slots: against a simulator that
        # answers a command within a fraction of a period, a 1 kHz loop then sends one command per
        # tick from the state that answered the one before, instead of bursts on state arrival with
        # gaps between them (docs/benchmarks.md, 2026-12-24). A state that comes after its slot is
        # acted on at once (_on_state).
        self._timer = self.create_timer(self._period_s, self._control_step)
        if self.task is None:
            self._timer.cancel()

    # --- state --------------------------------------------------------------------------------
    @staticmethod
    def _state_callback(method, with_info: bool):
        """``method`` as a subscription callback: with two arguments rclpy passes the message info
        (its publication sequence number, for robot_match), with one it does not (EventsExecutor)."""
        return (lambda msg, info: method(msg, info)) if with_info else method

    def _on_joint_states(self, msg: JointState, info=None) -> None:
        try:
            rotation, extension = joints_from_joint_state(msg, self.n_tubes)
        except JointSetMismatch as exc:  # another tube count: refused goals and an aborted one, naming both sides
            self._robot_mismatch("joint_states", exc.state_tubes, str(exc))
            return
        except ValueError as exc:  # a missing joint, or a position list that does not match the names
            self._ignore_state("joint_states", str(exc))
            return
        problem = (policy_validation.finite_state_problem("joint_states.position (rotation)", rotation)
                   or policy_validation.finite_state_problem("joint_states.position (extension)", extension))
        if problem:
            self._ignore_state("joint_states", problem)
            return
        if self.robot_match.mismatch:
            self.robot_match.on_state_tubes("joint_states", self.n_tubes)  # the matching robot is back
        now = time.monotonic()
        self.robot_match.on_sequence("joint_states", info, now)
        self.gate.on_joints(rotation, extension, stamp_to_s(msg.header.stamp), now)
        self._on_state(now)  # the tip of this state may have come first (two topics: no order between them)

    def _on_tip_pose(self, msg: PoseStamped, info=None) -> None:
        p = msg.pose.position
        problem = policy_validation.finite_state_problem("tip_pose.pose.position", (p.x, p.y, p.z))
        if problem:
            self._ignore_state("tip_pose", problem)
            return
        now = time.monotonic()
        self.robot_match.on_sequence("tip_pose", info, now)
        self.gate.on_tip((p.x, p.y, p.z), stamp_to_s(msg.header.stamp), now)
        self._on_state(now)

    def _on_robot_state(self, msg: RobotState, info=None) -> None:
        """joint_states and tip_pose in one message (``state_topic:=robot_state``), with the same checks."""
        p = msg.tip.position
        tip_m = (p.x, p.y, p.z)
        if len(msg.rotation_rad) != self.n_tubes or self.robot_match.mismatch:
            if len(msg.rotation_rad) == len(msg.extension_m):  # a consistent state of another tube count
                if self._robot_mismatch("robot_state", len(msg.rotation_rad), ""):
                    return
        problem = policy_validation.robot_state_problem(msg.rotation_rad, msg.extension_m, tip_m, self.n_tubes)
        if problem:
            self._ignore_state("robot_state", problem)
            return
        now = time.monotonic()
        self.robot_match.on_sequence("robot_state", info, now)
        stamp_s = stamp_to_s(msg.header.stamp)
        self.gate.on_joints(msg.rotation_rad, msg.extension_m, stamp_s, now)
        self.gate.on_tip(tip_m, stamp_s, now)
        self._on_state(now)

    def _robot_mismatch(self, topic: str, state_tubes: int, detail: str) -> str:
        """A state of ``state_tubes`` tubes on ``topic``: "" when it matches; else the mismatch, logged,
        and the active goal aborted with it (goals are refused while it lasts, :meth:`_conflict`)."""
        text = self.robot_match.on_state_tubes(topic, state_tubes, detail)
        if text:
            self.states_ignored += 1
            self.get_logger().error(text, throttle_duration_sec=5.0)
            if self.task is not None:
                self._refuse(text)
                self._finish(False, f"aborted: {text}")
        return text

    def _ignore_state(self, topic: str, problem: str) -> None:
        """A state message that failed its checks: counted and logged (throttled), nothing else."""
        self.states_ignored += 1
        self.get_logger().warning(f"{topic} ignored: {problem}", throttle_duration_sec=2.0)

    def _on_state(self, now: float) -> None:
        """A state message arrived: act on it at once if a command is due (the gate decides whether
        joints and tip are both newer than the last command)."""
        # A state that arrives after the command was due is acted on at once instead of at the
        # next timer tick, so the loop keeps control_rate_hz under scheduling jitter.
        if self.task is not None and self._schedule.due(now):
            self._control_step()

    # --- goals --------------------------------------------------------------------------------
    def _refuse(self, text: str) -> None:
        self.last_refusal = text
        self.refusals += 1
        # Throttled per refused field (the text up to its first ':'): a flood of one bad input does
        # not flood the log, and a refusal of another field is still logged at once. The text is
        # already short; the table of fields is bounded.
        field = text.split(":", 1)[0][:80]
        now_s = time.monotonic()
        if now_s - self._refusal_logged_s.get(field, -math.inf) >= self.REFUSAL_LOG_PERIOD_S:
            if len(self._refusal_logged_s) >= 256:
                self._refusal_logged_s.clear()
            self._refusal_logged_s[field] = now_s
            self.get_logger().warning(f"refused: {text}")

    def _check_point(self, point, header, field_prefix: str, point_field: str | None = None):
        """The goal in the base frame (tf at its stamp: :mod:`ctr_policy.nodes.goal_frames`), checked;
        refusals name ``point_field`` (default ``<field_prefix>.point``) for the point's own problems."""
        xyz, message = self.goal_frames.point((point.x, point.y, point.z), header, field_prefix)
        if message:
            return GoalCheck(False, message=message)
        return check_goal(xyz, "", self.workspace, field_prefix=field_prefix, point_field=point_field)

    def _check_path(self, path: Path, field_prefix: str = "path"):
        """Waypoints (m, 3) of ``path`` in the base frame, or a refusal message naming the field (one batched check)."""
        path, message = self.goal_frames.path(path, field_prefix)
        if message:
            return None, message
        return policy_validation.path_points(path, self.workspace, field_prefix, accepted_frames=("", self.goal_frames.base_frame))

    def _tolerance(self, requested: float) -> float:
        return float(requested) if requested > 0 and math.isfinite(requested) else float(self._param("goal_tolerance_m"))

    def _timeout(self, requested: float, name: str) -> float:
        return float(requested) if requested > 0 and math.isfinite(requested) else float(self._param(name))

    def _start(self, task: ReachTask) -> None:
        if self.task is not None:
            self._finish(False, "preempted by a new goal")
        self.task = task
        self._display.show(task.target_m, task.path_m)
        if hasattr(self.controller, "reset"):
            self.controller.reset(1)  # stateful controllers (the fine stage) start afresh per goal
        self.gate.reset_commands()
        self._schedule.restart()
        self._timer.reset()  # ticks from now on fall on the command schedule
        self._control_step()  # the first command goes out at once when the state allows

    def _on_goal_topic(self, msg: PointStamped) -> None:
        self._on_goal_point(msg.point, msg.header, "goal")

    TRANSFORM_WAIT_S = 1.0  # a goal in a frame not heard yet waits this long for /tf or /tf_static (tf2_ros MessageFilter)

    def _wait_for_transform(self, message: str, retry) -> bool:
        """True when a goal refused only for want of a transform waits for one (up to TRANSFORM_WAIT_S).

        A just-started node may hear a goal before the latched /tf_static of the robot's base (it
        comes in the same executor pass, after it). ``retry()`` is run again at 20 Hz until the
        transform arrives or the time is up, then refused as usual. Only while the tf listener is
        young (:meth:`GoalFrames.may_still_arrive`): later an unknown frame is refused at once. One goal waits at a time: a
        newer one replaces it (as a newer goal preempts the active one).
        """
        now = time.monotonic()
        if ".header.frame_id: no transform from" not in message or (self._tf_deadline is None and not self.goal_frames.may_still_arrive(now)):
            return False
        deadline = self._tf_deadline if self._tf_deadline is not None else now + self.TRANSFORM_WAIT_S
        if now >= deadline:
            return False
        self._tf_pending = (retry, deadline)
        if self._tf_timer is None:
            self._tf_timer = self.create_timer(0.05, self._retry_pending_goal)
        self._tf_timer.reset()
        return True

    def _retry_pending_goal(self) -> None:
        pending, self._tf_pending = self._tf_pending, None
        if pending is not None:
            retry, self._tf_deadline = pending
            try:
                retry()
            finally:
                self._tf_deadline = None
        if self._tf_pending is None:
            self._tf_timer.cancel()

    def _on_goal_point(self, point, header, topic: str, point_field: str | None = None) -> None:
        check = self._check_point(point, header, topic, point_field)
        if self._wait_for_transform(check.message, lambda: self._on_goal_point(point, header, topic, point_field)):
            return
        message = check.message if not check.accepted else self._conflict()
        if message:
            self._refuse(message)
            return
        tolerance = self._tolerance(0.0)
        self._start(ReachTask.reach(check.goal_m, tolerance, time.monotonic() + self._timeout(0.0, "goal_timeout_s")))

    def _conflict(self) -> str:
        return joint_delta_conflict(self, self.command_output.topic) or self.robot_match.problem()

    def _on_path_topic(self, msg: Path) -> None:
        points, message = self._check_path(msg)
        if self._wait_for_transform(message, lambda: self._on_path_topic(msg)):
            return
        message = message if points is None else self._conflict()
        if message:
            self._refuse(message)
            return
        self._start(self._path_task(points, self._tolerance(0.0), self._timeout(0.0, "path_timeout_s")))

    def _path_task(self, points: np.ndarray, tolerance: float, timeout_s: float, handle=None) -> ReachTask:
        return ReachTask.path(points, tolerance, time.monotonic() + timeout_s, int(self._param("path_steps_per_waypoint")),
                              int(self._param("approach_steps")), handle=handle)

    # --- actions ------------------------------------------------------------------------------
    def _accept_reach(self, goal_handle) -> None:
        request = goal_handle.request
        check = self._check_point(request.goal.point, request.goal.header, "goal")
        if self._wait_for_transform(check.message, lambda: self._accept_reach(goal_handle)):
            return
        message = check.message or self._request_problem(request, "goal_timeout_s") or self._conflict()
        if message:
            self._refuse(message)
            self._conclude(goal_handle, "aborted", ReachGoal.Result(success=False, final_error_m=math.nan, steps=0, message=message))
            return
        self._start(ReachTask.reach(check.goal_m, self._tolerance(request.tolerance_m),
                                    time.monotonic() + self._timeout(request.timeout_s, "goal_timeout_s"), handle=goal_handle))

    def _accept_path(self, goal_handle) -> None:
        request = goal_handle.request
        points, message = self._check_path(request.path)
        if self._wait_for_transform(message, lambda: self._accept_path(goal_handle)):
            return  # the poses are read again once the transform is there
        release_request(goal_handle)  # the poses are read (or refused): not kept for the result's lifetime (goal_memory)
        request = goal_handle.request  # the copy without poses (tolerance and time limit kept)
        message = message or self._request_problem(request, "path_timeout_s") or self._conflict()
        if message:
            self._refuse(message)
            self._conclude(goal_handle, "aborted", FollowPath.Result(success=False, message=message))
            return
        self._start(self._path_task(points, self._tolerance(request.tolerance_m), self._timeout(request.timeout_s, "path_timeout_s"),
                                    handle=goal_handle))

    def _conclude(self, goal_handle, status: str, result) -> None:
        """End an action goal: store its outcome and let rclpy run :meth:`_conclude_goal` for it."""
        self._outcomes[bytes(goal_handle.goal_id.uuid)] = (status, result)
        goal_handle.execute()  # EXECUTING (unless a cancel is pending), then the execute callback below

    def _conclude_goal(self, goal_handle):
        """The action servers' execute callback: the goal's final state and result, stored by :meth:`_conclude`."""
        status, result = self._outcomes.pop(bytes(goal_handle.goal_id.uuid))
        {"succeeded": goal_handle.succeed, "canceled": goal_handle.canceled}.get(status, goal_handle.abort)()
        return result

    def _request_problem(self, request, timeout_parameter: str) -> str:
        limit_s = PARAMETERS[timeout_parameter].high  # a request may ask for as long as the parameter may be set to
        return (policy_validation.tolerance_problem(request.tolerance_m)
                or policy_validation.timeout_problem(request.timeout_s, limit_s) or "")

    def _result(self, task: ReachTask, success: bool, message: str):
        if task.kind == "reach":
            state = self.gate.state()
            error = task.final_error_m(state.tip_m if state is not None else None)
            return ReachGoal.Result(success=success, final_error_m=error, steps=task.steps, message=message)
        summary = task.path_summary()
        return FollowPath.Result(
            success=success, mean_error_m=summary["mean_m"], std_error_m=summary["std_m"], max_error_m=summary["max_m"],
            followed_tips=[point_msg(p) for p in summary["followed_m"]], message=message,
        )

    def _finish(self, success: bool, message: str, canceled: bool = False, completed: bool = False) -> None:
        """End the task: the action goal succeeds when it succeeded or ran to its end (``completed``: a
        path followed to the last waypoint, ``result.success`` false when some were beyond tolerance)."""
        task, self.task = self.task, None
        if task is None:
            return
        self._timer.cancel()  # no ticks until the next goal (_start resets it)
        result = self._result(task, success, message)
        self.last_outcome = message
        self.get_logger().info(f"{task.kind} {'succeeded' if success else 'ended'}: {message} ({task.steps} commands)")
        if task.handle is not None:
            self._conclude(task.handle, "succeeded" if success or completed else ("canceled" if canceled else "aborted"), result)

    # --- control ------------------------------------------------------------------------------
    def _control_step(self) -> None:
        """One command slot: the task (:class:`ReachTask`) decides; this sends, publishes and logs what it says."""
        task = self.task
        if task is None:
            return
        now = time.monotonic()
        if not self._schedule.due(now):
            return  # paced: at most control_rate_hz (1 ms of slack for timer jitter)
        canceled = task.handle is not None and task.handle.is_cancel_requested
        problem = "" if canceled else self.robot_match.problem(now)  # another tube count, or two state publishers interleaving
        if problem:
            self._refuse(problem)
        ready, why = (False, "") if canceled or problem else self.gate.ready(now)
        state = self.gate.state() if ready else None
        step = task.step(now, "" if ready else why, state, canceled, problem)
        if step.stale:
            self.get_logger().warning(
                f"no joint_states for {self.gate.state_age_s(now):.2f} s (state_timeout_s "
                f"{self.gate.state_timeout_s} s): sending no commands", throttle_duration_sec=2.0,
            )
        if step.feedback is not None:
            self._publish_feedback(task, step.feedback)
        if step.show_goal_m is not None:
            self._display.show(step.show_goal_m)
        if step.outcome is not None:
            self._finish(step.outcome.success, step.outcome.message, canceled=step.outcome.canceled, completed=step.outcome.completed)
            return
        if step.goal_m is None:
            return  # no state to act on yet
        try:
            rotation, extension = policy_increments(self.controller, state.rotation_rad, state.extension_m, state.tip_m, step.goal_m,
                                                    self.step_sizes)
        except ValueError as exc:  # non-finite policy output: refused, no command, the robot holds
            self._refuse(f"policy output: {exc}")
            self._finish(False, f"aborted, no command sent: {exc}")
            return
        self.command_output.send(self.get_clock().now().to_msg(), state.rotation_rad, state.extension_m, rotation, extension)
        self.gate.on_command(now, command_moves_joints(self.tubes, state.rotation_rad, state.extension_m, rotation, extension))
        self._schedule.sent(now)  # fixed rate; a backlog of over catch_up_periods periods is dropped (CommandSchedule)
        task.sent()
        self.commands_sent += 1

    @staticmethod
    def _publish_feedback(task: ReachTask, feedback: TaskFeedback) -> None:
        """The task's progress as the action's feedback message."""
        if task.kind == "reach":
            task.handle.publish_feedback(ReachGoal.Feedback(error_m=feedback.error_m, tip=point_msg(feedback.tip_m), steps=feedback.steps))
        else:
            task.handle.publish_feedback(FollowPath.Feedback(waypoint_index=feedback.waypoint_index, error_m=feedback.error_m))


def main(args=None) -> None:
    from ctr_sim.ros_common.executors import spin_node
    from ctr_sim.ros_common.node_help import exit_if_help, run_node

    exit_if_help("policy_node", __doc__, help_rows(PARAMETERS), args)

    run_node("policy_node", PolicyNode, args, spin_node)


if __name__ == "__main__":
    main()
