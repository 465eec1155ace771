"""Closed-loop control logic of policy_node, ROS-free so that it is tested in plain pytest.

Pieces, one per concern:

* :func:`check_goal`: a Cartesian goal is accepted only in frame ``ctr_base`` (or an empty frame),
  with finite coordinates, inside the workspace; the refusal names the field.
* :func:`policy_increments`: one control step of a policy, its action turned into per-tube
  increments in rad and m by the MDP's :func:`ctr_sim.core.mdp.action_to_joint_delta` (Eq. 7).
* :class:`StateGate`: which robot state may be acted on (its rules :func:`tip_matches_joints` and
  :func:`answers_command` are also trainer_node's). The state is fresh while the last
  ``joint_states`` arrived within ``state_timeout_s``; a new command is computed only from a
  state *newer than the last command*: joints and tip received after that command was sent, the
  tip not older than the joints, and the joints changed since the state the command was computed
  from (or ``settle_s`` passed, for a command that moved nothing, e.g. at a joint limit). The
  last rule matters because sim_node also publishes on a timer: a timer message can arrive after
  a command was sent but before it was applied, and acting on it would apply an increment twice.
  A command known to move the joints (``on_command(..., moves_joints=True)``, predicted with
  :func:`command_moves_joints`) waits for changed joints up to ``state_timeout_s`` instead of
  ``settle_s``: on a loaded machine sim_node can take longer than ``settle_s`` to apply a
  command, and the settle rule then re-acted on the pre-command state
  (benchmarks/bench_control_loop.py counted 35 of 218 such commands at load 19).
* :class:`CommandSchedule`: when the next command is due at ``control_rate_hz``, and how much
  lateness after a stall is made up for (``catch_up_periods``).
* :class:`PathFollower`: the waypoint schedule used to follow a path (see its docstring).

Times are seconds on one monotonic clock chosen by the caller; positions are metres.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ctr_policy.deploy.policy_validation import format_xyz_m, short_repr
from ctr_sim.core.frames import ACCEPTED_FRAMES, BASE_FRAME
from ctr_sim.core.limits import StepLimits
from ctr_sim.core.mdp import action_to_joint_delta, apply_increment, joint_observation
from ctr_sim.core.tubes import TubeSet, TubeSetError, tubes_from_dict


@dataclass
class GoalCheck:
    """Outcome of :func:`check_goal`: ``goal_m`` (3,) when accepted, else a ``message`` naming the field."""

    accepted: bool
    goal_m: np.ndarray | None = None
    message: str = ""


def check_goal(xyz, frame_id: str, workspace=None, margin_m: float | None = None, field_prefix: str = "goal",
               point_field: str | None = None) -> GoalCheck:
    """Validate one goal point (m) given in ``frame_id`` (one of ``ctr_sim.core.frames.ACCEPTED_FRAMES``).

    Args:
        xyz: three coordinates in metres.
        frame_id: the header frame; ``ctr_base`` or empty (taken as ``ctr_base``).
        workspace: a :class:`ctr_policy.control.workspace.Workspace`, or None to skip the workspace check.
        margin_m: largest distance (m) to the nearest reachable tip sample; None: the workspace's.
        field_prefix: how the message names the message field (``goal``, ``path.poses[3]``, ...).
        point_field: how the message names the point itself; default ``<field_prefix>.point``
            (a PointStamped's), e.g. ``goal_pose.pose.position`` for a PoseStamped.
    """
    point_field = f"{field_prefix}.point" if point_field is None else point_field
    if frame_id not in ACCEPTED_FRAMES:
        return GoalCheck(False, message=f"{field_prefix}.header.frame_id: must be '{BASE_FRAME}' (or empty), got {short_repr(frame_id)}")
    values = [float(v) for v in xyz]
    for axis, value in zip("xyz", values):
        if not math.isfinite(value):
            return GoalCheck(False, message=f"{point_field}.{axis}: must be finite, got {value!r}")
    goal = np.asarray(values, dtype=float)
    if workspace is not None:
        distance = float(workspace.nearest_distance_m(goal[None])[0])
        margin = workspace.margin_m if margin_m is None else float(margin_m)
        if not distance <= margin:
            where = "more than one margin" if not distance < 1.0 else f"{distance * 1e3:.2f} mm"
            return GoalCheck(
                False,
                message=(
                    f"{point_field}: {format_xyz_m(goal)} m is outside the workspace: "
                    f"{where} from the nearest reachable tip (workspace_margin_m = {margin * 1e3:.2f} mm)"
                ),
            )
    return GoalCheck(True, goal_m=goal)


def policy_tube_problem(policy, tubes: TubeSet) -> str | None:
    """Why ``policy`` cannot drive a robot with ``tubes`` (None when it can): the tube set stored in
    the policy file must equal the robot's, field by field."""
    try:
        stored = tubes_from_dict(policy.tubes, source=f"policy {policy.source} field 'tubes'")
    except TubeSetError as exc:
        return str(exc)
    if stored.n_tubes != tubes.n_tubes:
        return f"policy {policy.source} was trained on {stored.n_tubes} tubes, the robot has {tubes.n_tubes} (parameter 'tubes')"
    if policy.n_tubes != tubes.n_tubes:
        return f"policy {policy.source} outputs actions for {policy.n_tubes} tubes, the robot has {tubes.n_tubes}"
    if stored.kinematic_dict() != tubes.kinematic_dict():  # diameters are display-only
        return (
            f"policy {policy.source} was trained on tubes {stored.to_dict()['tubes']}, "
            f"the robot (parameter 'tubes') has {tubes.to_dict()['tubes']}"
        )
    return None


def policy_step_sizes(policy) -> tuple[float, float]:
    """The increments (rad, m) that an action of magnitude 1 meant in training."""
    env = dict(policy.env or {})
    limits = StepLimits.preset(env.get("step_preset", "release"))
    return float(env.get("rotation_step_rad", limits.rotation_rad)), float(env.get("extension_step_m", limits.extension_m))


def command_moves_joints(tubes: TubeSet, rotation_rad, extension_m, rotation_delta_rad, extension_delta_m) -> bool:
    """Whether applying the increments to the joints changes them, as sim_node applies them
    (rotations wrapped to (-pi, pi], extensions projected onto Eqs. 4 and 5)."""
    rotation = np.asarray(rotation_rad, dtype=float)
    extension = np.asarray(extension_m, dtype=float)
    new_rotation, new_extension = apply_increment(tubes, rotation, extension, np.asarray(rotation_delta_rad, dtype=float),
                                                  np.asarray(extension_delta_m, dtype=float))
    # lists of Python floats compare as np.array_equal does (NaN unequal, -0.0 == 0.0), in a fraction of its time
    return new_rotation.tolist() != rotation.tolist() or new_extension.tolist() != extension.tolist()


def policy_increments(policy, rotation_rad, extension_m, tip_m, goal_m, step_sizes: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """One control step: the policy's increments (rad, m) for the state and goal (m)."""
    if hasattr(policy, "act_state"):  # ctr_policy.deploy.numpy_policy.NumpyPolicy: one sample, preallocated
        action = policy.act_state(rotation_rad, extension_m, tip_m, goal_m)
    else:
        obs = joint_observation(np.asarray(rotation_rad)[None], np.asarray(extension_m)[None], np.asarray(tip_m, dtype=float)[None])
        action = policy.act(obs, np.asarray(goal_m, dtype=np.float32)[None])[0]
    return action_to_joint_delta(action, *step_sizes)


def tip_matches_joints(joints_stamp, tip_stamp, joints_seq: int | None = None, tip_seq: int | None = None) -> bool:
    """Whether a tip belongs to the joints it is paired with (one half of the fresh-state rule).

    Both stamped (> 0, any one unit): the tip is stamped no earlier than the joints. Otherwise the
    tip was received after the joints (receipt numbers ``joints_seq`` / ``tip_seq``, policy_node's
    :class:`StateGate`); a caller without receipt numbers (trainer_node) compares the stamps as they are.
    """
    if joints_seq is None or tip_seq is None or (joints_stamp > 0 and tip_stamp > 0):
        return tip_stamp >= joints_stamp
    return tip_seq > joints_seq


def joints_changed(before, after) -> bool:
    """Whether the joints ``after`` (rotation, extension) differ from ``before`` (NaN unequal, -0.0 == 0.0)."""
    return not (np.array_equal(before[0], after[0]) and np.array_equal(before[1], after[1]))


def answers_command(received_after: bool, waited_s: float, settle_s: float, joints_before, joints_now) -> bool:
    """Whether a state is the robot's answer to a command (the other half of the fresh-state rule).

    It is when it was received after the command went out, and its joints changed from
    ``joints_before`` (those the command was computed from; None: not known, any state counts) or
    ``settle_s`` passed since the command (``waited_s``: a command that moved nothing, e.g. at a
    joint limit). A driver that also publishes on a timer (sim_node) may send a state after the
    command but before applying it; acting on that one would apply an increment twice. Used by
    :class:`StateGate` (policy_node) and by trainer_node's wait for the result of a step.
    """
    if not received_after:
        return False
    return waited_s >= settle_s or joints_before is None or joints_changed(joints_before, joints_now)


@dataclass
class RobotState:
    """One robot state: joints (rad, m), tip (m) and when each part arrived (caller's clock, s)."""

    rotation_rad: np.ndarray
    extension_m: np.ndarray
    tip_m: np.ndarray


class StateGate:
    """Decides when a state may be acted on (see the module docstring).

    Feed it with :meth:`on_joints` and :meth:`on_tip`, tell it about every command with
    :meth:`on_command`, and ask :meth:`ready` before computing a command.
    """

    def __init__(self, state_timeout_s: float = 0.5, settle_s: float = 0.02):
        self.state_timeout_s = float(state_timeout_s)
        self.settle_s = float(settle_s)
        self._joints: tuple[np.ndarray, np.ndarray] | None = None
        self._joints_stamp_s = 0.0
        self._joints_seq = 0
        self._joints_received_s: float | None = None
        self._tip: np.ndarray | None = None
        self._tip_stamp_s = 0.0
        self._tip_seq = 0
        self._seq = 0  # receipt counter shared by both topics
        self._command_seq: int | None = None
        self._command_s: float | None = None
        self._command_joints: tuple[np.ndarray, np.ndarray] | None = None
        self._command_moves: bool | None = None

    # --- inputs ---------------------------------------------------------------------------
    def on_joints(self, rotation_rad, extension_m, stamp_s: float, now_s: float) -> None:
        """A joint_states message: joints and its header stamp (s; 0 when unstamped)."""
        self._seq += 1
        self._joints = (np.asarray(rotation_rad, dtype=float), np.asarray(extension_m, dtype=float))
        self._joints_stamp_s = float(stamp_s)
        self._joints_seq = self._seq
        self._joints_received_s = float(now_s)

    def on_tip(self, tip_m, stamp_s: float, now_s: float) -> None:
        """A tip_pose message: position (m) and its header stamp (s; 0 when unstamped)."""
        self._seq += 1
        self._tip = np.asarray(tip_m, dtype=float)
        self._tip_stamp_s = float(stamp_s)
        self._tip_seq = self._seq

    def on_command(self, now_s: float, moves_joints: bool | None = None) -> None:
        """A command was just sent, computed from :meth:`state`. ``moves_joints``: whether it changes
        the joints (:func:`command_moves_joints`); True: unchanged joints are waited on up to
        ``state_timeout_s`` instead of ``settle_s``; None (unknown) or False: ``settle_s``."""
        self._command_seq = self._seq
        self._command_s = float(now_s)
        self._command_joints = self._joints
        self._command_moves = moves_joints

    def reset_commands(self) -> None:
        """Forget the last command (a new goal may start from the current state at once)."""
        self._command_seq = self._command_s = self._command_joints = self._command_moves = None

    # --- queries --------------------------------------------------------------------------
    def fresh(self, now_s: float) -> bool:
        """True while the last joint_states arrived within ``state_timeout_s``."""
        return self._joints_received_s is not None and now_s - self._joints_received_s <= self.state_timeout_s

    def state_age_s(self, now_s: float) -> float:
        """Seconds since the last joint_states (inf before the first)."""
        return math.inf if self._joints_received_s is None else now_s - self._joints_received_s

    def paired(self) -> bool:
        """Joints and tip belong together: the tip is not older than the joints."""
        if self._joints is None or self._tip is None:
            return False
        return tip_matches_joints(self._joints_stamp_s, self._tip_stamp_s, self._joints_seq, self._tip_seq)

    def ready(self, now_s: float) -> tuple[bool, str]:
        """Whether a command may be computed now, and why not (a short reason) when it may not."""
        if not self.fresh(now_s):
            return False, "stale" if self._joints is not None else "no_state"
        if not self.paired():
            return False, "unpaired"
        if self._command_seq is None:
            return True, ""
        received_after = self._joints_seq > self._command_seq and self._tip_seq > self._command_seq
        settle_s = self.state_timeout_s if self._command_moves else self.settle_s
        if not answers_command(received_after, now_s - self._command_s, settle_s, self._command_joints, self._joints):
            return False, "waiting"
        return True, ""

    def state(self) -> RobotState | None:
        """The latest joints and tip (None before both arrived)."""
        if self._joints is None or self._tip is None:
            return None
        return RobotState(self._joints[0], self._joints[1], self._tip)


@dataclass
class CommandSchedule:
    """A fixed-rate command schedule: one command per ``period_s`` on average.

    A command is due from ``slack_s`` before its slot (timer jitter). Each sent command moves the
    slot one period on, so a late command does not delay the ones after it; after a stall the
    slots left behind are made up for (commands are due at once, as fast as the caller sends them)
    until the schedule is caught up, but the slot is never left more than ``catch_up_periods``
    periods behind the time of a command: a longer backlog is dropped. So after a long stall
    ``catch_up_periods + 1`` missed slots are made up for, one more when ``slack_s`` is a whole
    period (policy_node at 1 kHz). 1, the default, is policy_node's rule before the parameter existed.
    """

    period_s: float
    catch_up_periods: int = 1
    slack_s: float = 1e-3
    next_due_s: float = -math.inf

    def __post_init__(self) -> None:
        if not (math.isfinite(self.period_s) and self.period_s > 0.0):
            raise ValueError(f"period_s: must be a finite number > 0, got {self.period_s!r}")
        if isinstance(self.catch_up_periods, bool) or not isinstance(self.catch_up_periods, numbers.Integral) or self.catch_up_periods < 1:
            raise ValueError(f"catch_up_periods: must be an integer >= 1, got {self.catch_up_periods!r}")

    def due(self, now_s: float) -> bool:
        """Whether a command may go out at ``now_s``."""
        return now_s >= self.next_due_s - self.slack_s

    def sent(self, now_s: float) -> None:
        """A command went out at ``now_s``: the next slot is one period on (never more than the backlog behind now)."""
        if math.isfinite(self.next_due_s):
            self.next_due_s = max(self.next_due_s + self.period_s, now_s - self.catch_up_periods * self.period_s)
        else:
            self.next_due_s = now_s + self.period_s

    def restart(self) -> None:
        """A new task: the next command is due at once."""
        self.next_due_s = -math.inf


@dataclass
class PathFollower:
    """Follow waypoints in order by moving the policy's goal along them.

    As in the paper ("appending the goal ... and running continuously"), the policy's goal is the
    current waypoint. The follower advances to the next waypoint when the tip is within
    ``tolerance_m`` of the current one, or after ``steps_per_waypoint`` commands on it
    (``approach_steps`` for the first waypoint, which the robot may start far from). The tracking
    error of a waypoint is the tip's distance to it at the moment the follower leaves it.

    Call :meth:`update` with every new tip before computing a command and :meth:`count_step`
    after sending one.
    """

    waypoints_m: np.ndarray
    tolerance_m: float
    steps_per_waypoint: int = 10
    approach_steps: int = 300
    index: int = 0
    steps_on_waypoint: int = 0
    errors_m: list = field(default_factory=list)
    followed_m: list = field(default_factory=list)

    def __post_init__(self) -> None:
        self.waypoints_m = np.asarray(self.waypoints_m, dtype=float).reshape(-1, 3)
        if len(self.waypoints_m) == 0:
            raise ValueError("path.poses: the path has no waypoints")
        if self.steps_per_waypoint < 1 or self.approach_steps < 1:
            raise ValueError("steps_per_waypoint and approach_steps must be >= 1")

    @property
    def done(self) -> bool:
        return self.index >= len(self.waypoints_m)

    @property
    def goal_m(self) -> np.ndarray:
        """The waypoint being tracked (the last one once done)."""
        return self.waypoints_m[min(self.index, len(self.waypoints_m) - 1)]

    def error_m(self, tip_m) -> float:
        return float(np.linalg.norm(np.asarray(tip_m, dtype=float) - self.goal_m))

    def update(self, tip_m) -> bool:
        """Record the waypoint and advance when reached or out of steps; returns True on advancing."""
        if self.done:
            return False
        error = self.error_m(tip_m)
        budget = self.approach_steps if self.index == 0 else self.steps_per_waypoint
        if error <= self.tolerance_m or self.steps_on_waypoint >= budget:
            self.errors_m.append(error)
            self.followed_m.append(np.asarray(tip_m, dtype=float).copy())
            self.index += 1
            self.steps_on_waypoint = 0
            return True
        return False

    def count_step(self) -> None:
        self.steps_on_waypoint += 1

    def reached_all(self) -> bool:
        """True when every waypoint was left within tolerance."""
        return self.done and all(e <= self.tolerance_m for e in self.errors_m)

    def beyond_tolerance_text(self, limit: int = 5) -> str:
        """Which waypoints were left beyond tolerance, e.g. ``1 of 100 waypoints beyond the 1.000 mm
        tolerance: #37 at 1.070 mm`` (the worst ``limit`` named), or "" when none."""
        beyond = [(i, e) for i, e in enumerate(self.errors_m) if not e <= self.tolerance_m]
        if not beyond:
            return ""
        worst = sorted(beyond, key=lambda ie: -ie[1])[:limit]
        named = ", ".join(f"#{i} at {e * 1e3:.3f} mm" for i, e in sorted(worst))
        more = f" (the {limit} worst named)" if len(beyond) > limit else ""
        return (f"{len(beyond)} of {len(self.errors_m)} waypoints beyond the {self.tolerance_m * 1e3:.3f} mm tolerance: "
                f"{named}{more}")


def error_stats_m(errors_m) -> dict[str, float]:
    """Mean, standard deviation and maximum (m) of tracking errors (zeros for none)."""
    errors = np.asarray(errors_m, dtype=float)
    if errors.size == 0:
        return {"mean_m": 0.0, "std_m": 0.0, "max_m": 0.0}
    return {"mean_m": float(errors.mean()), "std_m": float(errors.std()), "max_m": float(errors.max())}
