"""sim_node: the simulated concentric tube robot on the ROS graph (a thin adapter over kinematics).

Publishes
    ``joint_states`` (sensor_msgs/JointState): ``tube_<i>_rotation`` (rad) and ``tube_<i>_extension``
        (m), i = 1 innermost, immediately after every applied command and otherwise at ``rate_hz``:
        a timer tick within two periods of a command's publication is skipped, so while commands
        arrive at least every two periods the states go out on the commands only (a closed loop
        near ``rate_hz`` gets one state per command, not the timer's as well), and a state is never
        older than three periods; without commands, every tick publishes.
    ``tip_pose`` (geometry_msgs/PoseStamped, frame ``ctr_base``, metres (every frame name with the
        ``frame_prefix`` parameter's prefix, e.g. ``robot1/ctr_base``: :mod:`ctr_sim.core.frames`); the orientation of the tip
        frame, z along the backbone tangent, :func:`ctr_sim.ros_common.visualization.tip_transform`), with the
        same timing, and ``/tf`` ``ctr_base -> ctr_tip`` with it while /tf has a subscriber.
    ``robot_state`` (ctr_interfaces/RobotState): the joints and the tip pose of the two topics above
        in one message under one stamp, with the same timing (policy_node's ``state_topic:=robot_state``:
        one message per state instead of two). Each of the three state topics is sent only while it
        has a subscriber; none is latched, so a new subscriber gets the next state.
        With ``tip_noise_m`` / ``joint_noise_rad`` above 0 the three carry a fresh reading of the
        simulated sensors at every publication (:mod:`ctr_sim.driver.measurement_noise`).
    ``true_tip_pose`` (geometry_msgs/PoseStamped): the true tip under the measured one's stamp, with
        the same timing, while it has a subscriber: the simulator's ground truth for scores (equal to
        ``tip_pose`` without noise; a hardware driver has no such topic).
    ``/tf_static`` ``world -> ctr_base`` (parameters ``world_frame``, ``base_xyz_m``,
        ``base_rpy_rad``) and ``robot_markers`` (visualization_msgs/MarkerArray of the tubes, with
        the backbone): :mod:`ctr_sim.ros_common.visualization`.
    ``backbone`` (nav_msgs/Path, frame ``ctr_base``) at ``backbone_rate_hz`` while it has a subscriber,
        transient local.
Subscribes
    ``joint_commands`` (sensor_msgs/JointState, reliable): absolute position targets by joint name,
        topic_based_ros2_control's command topic; each becomes the increment towards its target and
        then goes through the same checks as a JointDelta (:mod:`ctr_sim.driver.joint_commands`).
    ``joint_delta`` (ctr_interfaces/JointDelta, reliable): each message is one increment, applied
        once on receipt: clipped per step (or rejected, ``over_limit_policy``), rotations wrapped to
        (-pi, pi], extensions projected onto Eqs. 4 and 5, then the new state is published at once,
        so a controller can run closed loop faster than the timer. A message whose header stamp is
        older than ``command_timeout_s`` is dropped as stale, and so is one that far in the future or
        negative (a zero stamp is never stale; :func:`ctr_sim.driver.command_validation.command_stamp_problem`). When no
        command arrived for ``command_timeout_s`` the node logs once that it holds still: the robot
        only ever moves on a command, so a dead controller leaves it where it is.
Diagnostics
    ``/diagnostics`` (diagnostic_msgs/DiagnosticArray) at 1 Hz: state rate achieved against
        ``rate_hz``, commands applied / rejected / stale (in the last second), the last problem
        (:mod:`ctr_sim.driver.sim_diagnostics`).
Services
    ``set_joints`` (ctr_interfaces/SetJoints), the driver contract's absolute move
    (:mod:`ctr_sim.driver.contract`); with ``task_services`` (default true) also the training
    task's ``reset_robot`` (ctr_interfaces/ResetRobot) and ``sample_goal`` (ctr_interfaces/SampleGoal),
    :mod:`ctr_sim.task`, which task_node serves beside a driver without them. Each queues
    requests by ``service_queue_depth`` (default keep-all: between processes no request of a burst is dropped
    by the server; :mod:`ctr_sim.ros_common.service_qos`, docs/faults.md). Another node of this name or another
    publisher of the state topics is logged as an error (:class:`ctr_sim.ros_common.graph_checks.DuplicateWatch`).

Step limits: the paper's text gives 5 degrees and 0.1 mm per step, the authors' released
environments 5 degrees and 1 mm; the defaults here are 5 degrees (0.0872664626 rad) and 1 mm.
Set ``max_extension_step_m:=0.0001`` for the paper's text.

QoS: state topics are reliable, keep-last 100 on the writer by default (reliable like joint_state_publisher, so that
robot_state_publisher, rosbag2 and best-effort subscribers all match); ``state_qos:=sensor_data``
makes them best effort.
"""

from __future__ import annotations


import numpy as np
from ctr_interfaces.msg import JointDelta, RobotState
from ctr_interfaces.srv import ResetRobot, SetJoints
from nav_msgs.msg import Path
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState

from ctr_sim.core import kinematics
from ctr_sim.driver.command_validation import (
    SIM_NODE_PARAMETERS,
    CommandCheck,
    command_stamp_problem,
    parameter_problem,
    validate_joint_delta,
    validate_joints,
)
from ctr_sim.core.limits import StepLimits
from ctr_sim.core.mdp import apply_increment, feasible_joints
from ctr_sim.core.plants import node_robot
from ctr_sim.driver.measurement_noise import MeasurementNoise
from ctr_sim.ros_common.visualization import quaternion_xyzw
from ctr_sim.ros_common.node_parameters import declare, help_rows
from ctr_sim.ros_common.service_qos import request_qos, serve
from ctr_sim.ros_common.ros_conversions import (
    joint_names,
    joint_state_msg,
    path_msg,
    point_msg,
    pose_stamped_msg,
    set_path_points,
)

BACKBONE_POINTS_PER_SECTION = 10
PARAMETERS = SIM_NODE_PARAMETERS  # the table of ctr_sim.driver.command_validation (ROS-free, so its rules are testable alone)
STATE_HISTORY_DEPTH = 100  # the state writers' history (a slow reliable reader misses none of a burst this long)
NOISE_PARAMETERS = ("tip_noise_m", "joint_noise_rad", "noise_seed")
JOINT_PARAMETERS = {
    "initial_rotation_rad": "initial rotation per tube (rad), innermost first; empty = all 0",
    "initial_extension_m": "initial extension per tube (m), innermost first; empty = every tube half extended",
}


class SimNode(Node):
    """The simulated robot; see the module docstring for its interface."""

    def __init__(self, **node_kwargs):
        super().__init__("sim_node", **node_kwargs)
        declare(self, PARAMETERS)
        for name, text in JOINT_PARAMETERS.items():
            # Declared with a value ([], dynamically typed) so that get_parameters / `ros2 param dump`
            # return it; an uninitialised DOUBLE_ARRAY declaration answers nothing.
            self.declare_parameter(name, [], ParameterDescriptor(description=text, dynamic_typing=True))
        # the Cosserat plant (model:=cosserat); None: the dominant-stiffness functions
        self.tubes, self._plant = node_robot(self._param("tubes"), self._param("model"))
        if self._plant is not None:
            self._plant_tracker = self._plant.tracker()  # warm start from the last state: the robot stays on its branch
        self.n_tubes = self.tubes.n_tubes
        problems = [p for p in (self._problem(n, self._param(n)) for n in list(PARAMETERS) + list(JOINT_PARAMETERS)) if p]
        if problems:
            raise ValueError("; ".join(problems))
        self._apply_settings()
        self._make_noise()
        self.commands_applied = self.commands_rejected = self.commands_stale = self.states_published = 0
        self.last_problem = ""
        self._last_command_s: float | None = None
        self._holding_logged = True
        self._names = joint_names(self.n_tubes)

        # reliable, keep-last STATE_HISTORY_DEPTH on this writer: a subscriber that falls behind by a burst of states (a
        # recorder, a scoring client) still gets each; its own queue decides what it keeps (a controller: the latest)
        state_qos = qos_profile_sensor_data if self._param("state_qos") == "sensor_data" else QoSProfile(depth=STATE_HISTORY_DEPTH)
        self._joint_pub = self.create_publisher(JointState, "joint_states", state_qos)
        self._tip_pub = self.create_publisher(PoseStamped, "tip_pose", state_qos)
        self._robot_state_pub = self.create_publisher(RobotState, "robot_state", state_qos)
        self._true_tip_pub = self.create_publisher(PoseStamped, "true_tip_pose", state_qos)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self._backbone_pub = self.create_publisher(Path, "backbone", latched)
        self._backbone_msg = None  # built at the first publication, then updated in place
        self.create_subscription(JointDelta, "joint_delta", self._on_joint_delta, QoSProfile(depth=10))
        # ros2_control's side (topic_based_ros2_control): absolute position targets (ctr_sim.driver.joint_commands)
        self.create_subscription(JointState, "joint_commands", self._on_joint_commands, QoSProfile(depth=10))
        from ctr_sim.ros_common.visualization import SimVisualization  # TF and markers for RViz / Foxglove

        self._vis = SimVisualization(self, self.tubes)
        requests = request_qos(int(self._param("service_queue_depth")))  # keep all by default (service_qos, #34)
        serve(self, SetJoints, "set_joints", self._on_set_joints, requests)
        self.task = None  # the training task's services (ctr_sim.task), mounted beside the driver contract
        if self._param("task_services"):
            from ctr_sim.task.sampler import TaskSampler
            from ctr_sim.task.services import TaskServices

            self.task = TaskServices(self, TaskSampler(self.tubes, self._param("seed"), self._plant), self._initial_joints,
                                     self._move_for_task, self._vis.base_frame, requests)
        from ctr_sim.ros_common.graph_checks import DuplicateWatch  # a second driver of this robot's name or state: an error, once per change

        self.duplicates = DuplicateWatch(self, ("joint_states", "tip_pose", "robot_state"))

        self.base_frame = self._vis.base_frame  # <frame_prefix>ctr_base: the frame of every message of this robot
        self._joint_msg = joint_state_msg(None, np.zeros(self.n_tubes), np.zeros(self.n_tubes), self._names)
        self._joint_msg.header.frame_id = self.base_frame
        self._tip_msg = pose_stamped_msg(None, np.zeros(3), self.base_frame)
        self._true_tip_msg = pose_stamped_msg(None, np.zeros(3), self.base_frame)
        self._robot_state_msg = RobotState()
        self._robot_state_msg.header.frame_id = self._tip_msg.header.frame_id
        self._robot_state_msg.tip = self._tip_msg.pose  # one Pose object for both: the tip is written once
        self._set_state(*self._initial_joints())
        self._state_timer = self._backbone_timer = None
        self._command_state_ns = None  # node-clock time of the last command's state publication
        self._make_timers()
        self.create_timer(0.05, self._watchdog)
        # On the steady clock: with use_sim_time and no /clock the ROS timers above never fire.
        self._clock_seen_ns = None
        self.clock_stalled = False
        self.create_timer(self.CLOCK_CHECK_S, self._check_clock, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.add_post_set_parameters_callback(self._after_set_parameters)
        from ctr_sim.driver.sim_diagnostics import sim_diagnostics

        self._diagnostics = sim_diagnostics(self)  # /diagnostics at 1 Hz
        self.get_logger().info(
            f"{self.n_tubes} tubes ({self._param('tubes')}), state at {self._param('rate_hz')} Hz, "
            f"limits {self.limits.rotation_rad:.4g} rad / {self.limits.extension_m:.4g} m per step"
        )

    # --- parameters -------------------------------------------------------------------------
    def _param(self, name: str):
        if name in JOINT_PARAMETERS:
            return [float(v) for v in (self.get_parameter(name).value or [])]
        return self.get_parameter(name).value

    def _problem(self, name: str, value) -> str | None:
        if name in JOINT_PARAMETERS:
            if len(value) == 0:
                return None
            if name == "initial_rotation_rad":
                check = validate_joints(value, [0.0] * self.n_tubes if len(value) == self.n_tubes else [], self.tubes)
            else:
                check = validate_joints([0.0] * len(value), value, self.tubes, policy="reject")
            return None if check.accepted else f"{name}: {check.message}"
        return parameter_problem(name, value)

    def _on_set_parameters(self, params: list[Parameter]) -> SetParametersResult:
        for p in params:
            reason = self._problem(p.name, p.value)
            if reason:
                return SetParametersResult(successful=False, reason=reason)
        return SetParametersResult(successful=True)

    def _after_set_parameters(self, params: list[Parameter]) -> None:
        self._apply_settings()
        if any(p.name in NOISE_PARAMETERS for p in params):
            self._make_noise()
            self._write_state_msgs()  # noise turned off: no reading of the last noisy publication stays in the messages
        if self.task is not None and any(p.name == "seed" for p in params):
            self.task.sampler.reseed(self._param("seed"))
        if any(p.name in ("rate_hz", "backbone_rate_hz") for p in params):
            self._make_timers()

    def _apply_settings(self) -> None:
        self.limits = StepLimits(float(self._param("max_rotation_step_rad")), float(self._param("max_extension_step_m")))
        self.command_timeout_s = float(self._param("command_timeout_s"))
        self.over_limit_policy = self._param("over_limit_policy")

    def _make_noise(self) -> None:
        """The simulated sensors (a parameter change starts their draws again from ``noise_seed``)."""
        self.noise = MeasurementNoise(self._param("tip_noise_m"), self._param("joint_noise_rad"), self._param("noise_seed"))

    def _make_timers(self) -> None:
        for timer in (self._state_timer, self._backbone_timer):
            if timer is not None:
                self.destroy_timer(timer)
        self._state_timer = self.create_timer(1.0 / float(self._param("rate_hz")), self._publish_state_tick)
        self._state_quiet_ns = self.STATE_TICK_QUIET_PERIODS * 1e9 / float(self._param("rate_hz"))
        rate = float(self._param("backbone_rate_hz"))
        self._backbone_timer = self.create_timer(1.0 / rate, self._publish_backbone) if rate > 0 else None

    def _initial_joints(self) -> tuple[np.ndarray, np.ndarray]:
        rotation, extension = kinematics.default_initial_joints(self.tubes)
        if self._param("initial_rotation_rad"):
            rotation = kinematics.wrap_angle_rad(np.asarray(self._param("initial_rotation_rad"), dtype=float))
        if self._param("initial_extension_m"):
            extension = np.asarray(self._param("initial_extension_m"), dtype=float)
        return rotation, extension

    CLOCK_CHECK_S = 2.0

    def _check_clock(self) -> None:
        """Warn while use_sim_time is on and the ROS clock stands still (no /clock publisher)."""
        now_ns = self.get_clock().now().nanoseconds
        stalled = bool(self.get_parameter("use_sim_time").value) and now_ns == self._clock_seen_ns
        if stalled:
            self.get_logger().warning(
                f"use_sim_time is true but the clock has not advanced for {self.CLOCK_CHECK_S:g} s (is /clock "
                "published?): joint_states, tip_pose and backbone are not published on their timers "
                "(commands are still applied and answered)", throttle_duration_sec=10.0)
        self.clock_stalled = stalled
        self._clock_seen_ns = now_ns

    # --- state --------------------------------------------------------------------------------
    def _set_state(self, rotation_rad: np.ndarray, extension_m: np.ndarray) -> None:
        """Store joints made feasible (:func:`ctr_sim.core.mdp.feasible_joints`, so Eqs. 4 and 5 always hold) and the tip."""
        self._store_state(*feasible_joints(self.tubes, rotation_rad, extension_m))

    def _store_state(self, rotation_rad: np.ndarray, extension_m: np.ndarray) -> None:
        """Store feasible joints and their tip (a CosseratConvergenceError leaves the state as it was)."""
        # One evaluation of Eqs. 10-11 gives the tip (tip_pose) and the tip frame (its orientation, TF).
        if self._plant is None:
            self.tip_transform = kinematics.tip_frame(self.tubes, rotation_rad, extension_m)
        else:  # warm-started from the last state; a CosseratConvergenceError leaves the state as it was
            self.tip_transform = self._plant_tracker.solve(rotation_rad, extension_m).frames.copy()
        self.rotation_rad, self.extension_m = rotation_rad, extension_m
        self.tip_m = self.tip_transform[:3, 3].copy()
        self._write_state_msgs()

    def _write_state_msgs(self) -> None:
        """The true state into the state messages (a noisy publication overwrites its copy of the readings)."""
        quaternion = quaternion_xyzw(self.tip_transform)
        # The state messages are built once and updated in place (published synchronously, so a
        # later update never reaches an earlier publication).
        rotation, extension = self.rotation_rad.tolist(), self.extension_m.tolist()
        self._joint_msg.position = rotation + extension
        p, q = self._tip_msg.pose.position, self._tip_msg.pose.orientation  # also robot_state's tip (one object)
        p.x, p.y, p.z = self.tip_m.tolist()
        q.x, q.y, q.z, q.w = quaternion
        true_pose = self._true_tip_msg.pose
        true_pose.position.x, true_pose.position.y, true_pose.position.z = self.tip_m.tolist()
        true_pose.orientation.x, true_pose.orientation.y, true_pose.orientation.z, true_pose.orientation.w = quaternion
        self._robot_state_msg.rotation_rad = rotation
        self._robot_state_msg.extension_m = extension
        self._vis.set_tip(self.tip_transform, quaternion)

    STATE_TICK_QUIET_PERIODS = 2  # a tick this many rate_hz periods after a command's state is skipped

    def _publish_state_tick(self) -> None:
        """The rate_hz timer: skipped within STATE_TICK_QUIET_PERIODS periods of a command's publication."""
        if self._command_state_ns is not None:  # (a clock that went back: publish)
            if 0 <= self.get_clock().now().nanoseconds - self._command_state_ns < self._state_quiet_ns:
                return
        self._publish_state()

    def _publish_state(self, command: bool = False) -> None:
        """The state on each state topic that has a subscriber (one stamp for all), and the tip on /tf.
        ``command``: this state answers an applied command (the rate_hz timer stays quiet after it)."""
        now = self.get_clock().now()
        self.states_published += 1
        if command:
            self._command_state_ns = now.nanoseconds
        stamp = now.to_msg()
        if self.noise.active:  # a fresh reading of the simulated sensors in the three measured messages
            rotation, extension, tip = (a.tolist() for a in self.noise.measure(self.rotation_rad, self.extension_m, self.tip_m))
            self._joint_msg.position = rotation + extension
            self._robot_state_msg.rotation_rad = rotation
            p = self._tip_msg.pose.position
            p.x, p.y, p.z = tip
        # the truth first: a client that hears a controller's answer to the measured state has heard the truth of it
        for publisher, msg in ((self._true_tip_pub, self._true_tip_msg), (self._joint_pub, self._joint_msg),
                               (self._tip_pub, self._tip_msg), (self._robot_state_pub, self._robot_state_msg)):
            if publisher.get_subscription_count() > 0:  # a message to nobody still costs its conversion
                msg.header.stamp = stamp
                publisher.publish(msg)
        self._vis.state(stamp)

    def _publish_backbone(self) -> None:
        """The backbone_rate_hz timer: the backbone Path and the tube markers, each only while it has a subscriber.

        With a listener they cost this node's single thread about a millisecond (one backbone
        evaluation for both, messages updated in place, most of it rclpy's conversion); with none,
        nothing, so a 1 kHz loop without a display loses no command slots to them (docs/benchmarks.md).
        """
        backbone_wanted = self._backbone_pub.get_subscription_count() > 0
        if not backbone_wanted and not self._vis.markers_wanted():
            return
        if self._plant is None:
            points = kinematics.backbone_points(
                self.tubes, self.rotation_rad, self.extension_m, points_per_section=BACKBONE_POINTS_PER_SECTION
            )
        else:  # the solved base torsions of the current state: no second solve
            points = self._plant.model.backbone_points(self.rotation_rad, self.extension_m, BACKBONE_POINTS_PER_SECTION,
                                                       base_torsion_per_m=self._plant_tracker.guess)
        stamp = self.get_clock().now().to_msg()
        if backbone_wanted:
            if self._backbone_msg is None:
                self._backbone_msg = path_msg(stamp, points, self.base_frame)
            else:
                set_path_points(self._backbone_msg, stamp, points)
            self._backbone_pub.publish(self._backbone_msg)
        self._vis.markers(stamp, self.rotation_rad, self.extension_m, points, BACKBONE_POINTS_PER_SECTION)

    def _warn(self, text: str) -> None:
        self.last_problem = text
        self.get_logger().warning(text, throttle_duration_sec=1.0)

    # --- commands -----------------------------------------------------------------------------
    def _on_joint_delta(self, msg: JointDelta) -> None:
        self._apply_command("joint_delta", msg.header.stamp, lambda: (msg.rotation_delta_rad, msg.extension_delta_m))

    def _on_joint_commands(self, msg: JointState) -> None:
        """Absolute position targets (topic_based_ros2_control), as increments through JointDelta's checks."""
        from ctr_sim.driver.joint_commands import increments_towards

        self._apply_command("joint_commands", msg.header.stamp,
                            lambda: increments_towards(msg.name, msg.position, self._names, self.rotation_rad, self.extension_m))

    def _apply_command(self, topic: str, stamp, increments) -> None:
        """One command of ``topic``: stale check, ``increments()`` (ValueError: rejected), step limits, apply, publish."""
        now_s = self.get_clock().now().nanoseconds * 1e-9
        problem = command_stamp_problem(stamp.sec, stamp.nanosec, now_s, self.command_timeout_s)
        if problem:
            self.commands_stale += 1
            self._warn(f"{topic} dropped: {problem}")
            return
        try:
            rotation_delta, extension_delta = increments()
        except ValueError as exc:
            self.commands_rejected += 1
            self._warn(f"{topic} rejected: {exc}")
            return
        check: CommandCheck = validate_joint_delta(
            rotation_delta, extension_delta, self.n_tubes, self.limits, self.over_limit_policy
        )
        if not check.accepted:
            self.commands_rejected += 1
            self._warn(f"{topic} rejected: {check.message}")
            return
        if check.clipped:
            self._warn(f"{topic} clipped: {check.message}")
        try:
            self._store_state(*apply_increment(self.tubes, self.rotation_rad, self.extension_m, check.rotation_rad, check.extension_m))
        except ValueError as exc:  # the Cosserat plant did not converge: the robot stays where it was
            self.commands_rejected += 1
            self._warn(f"{topic} rejected: {exc}")
            return
        self._last_command_s = now_s
        self._holding_logged = False
        self.commands_applied += 1
        self._publish_state(command=True)

    def _watchdog(self) -> None:
        if self._holding_logged or self._last_command_s is None or self.command_timeout_s <= 0.0:
            return
        if self.get_clock().now().nanoseconds * 1e-9 - self._last_command_s > self.command_timeout_s:
            self._holding_logged = True
            self.get_logger().info(f"no joint_delta for {self.command_timeout_s} s: holding still")

    # --- services -----------------------------------------------------------------------------
    def _fill_joints(self, response, message: str, success: bool = True):
        """A move's answer with the joints and tip after it, as measured (the truth without noise)."""
        rotation, extension, tip = self.noise.measure(self.rotation_rad, self.extension_m, self.tip_m)
        response.success = success
        response.message = message
        response.rotation_rad = rotation.tolist()
        response.extension_m = extension.tolist()
        response.tip = point_msg(tip)
        return response

    def _move_for_task(self, rotation_rad, extension_m, message: str, response: ResetRobot.Response):
        """reset_robot of the in-process task services: move to the joints, publish, answer."""
        self._set_state(rotation_rad, extension_m)
        self._publish_state()
        return self._fill_joints(response, message)

    def _on_set_joints(self, request: SetJoints.Request, response: SetJoints.Response):
        check = validate_joints(request.rotation_rad, request.extension_m, self.tubes, self.over_limit_policy)
        if not check.accepted:
            self._warn(f"set_joints rejected: {check.message}")
            return self._fill_joints(response, check.message, success=False)
        self._set_state(check.rotation_rad, check.extension_m)
        self._publish_state()
        return self._fill_joints(response, f"applied with clipping: {check.message}" if check.clipped else "applied")


def main(args=None) -> None:
    from ctr_sim.ros_common.executors import spin_node
    from ctr_sim.ros_common.node_help import exit_if_help, run_node
    from ctr_sim.ros_common.visualization import VIS_PARAMETERS

    exit_if_help("sim_node", __doc__, help_rows(PARAMETERS)
                 + [(n, [], t) for n, t in JOINT_PARAMETERS.items()]
                 + [(n, d, t) for n, (d, t) in VIS_PARAMETERS.items()], args)
    run_node("sim_node", SimNode, args, spin_node)

if __name__ == "__main__":
    main()
