"""The reach / follow task of policy_node: when a goal or path ends, and what is reported while it runs.

ROS-free, so that it is tested in plain pytest (test/test_reach_task.py); policy_node only adapts
it to ROS (actions, messages, clocks, logging). One :class:`ReachTask` is the active goal
(``kind == "reach"``) or path (``kind == "path"``, its waypoints scheduled by
:class:`ctr_policy.control.controller.PathFollower`). On every command slot the node calls
:meth:`ReachTask.step` with the current time, whether the state may be acted on
(:meth:`ctr_policy.control.controller.StateGate.ready`'s reason) and the state; the answer is a
:class:`TaskStep`: the feedback to publish, a new waypoint to display, the outcome when the task
ends, or else the goal to compute the next command for. After sending it the node calls
:meth:`ReachTask.sent`.

The rules, in order: a cancel request ends the task (canceled); a robot problem (another tube
count, two state publishers) aborts it; without a state that may be acted on nothing is sent and
the task times out at its deadline; a reach goal succeeds when the tip is within ``tolerance_m``;
a path ends when the follower has left its last waypoint (success when every waypoint was left
within tolerance; otherwise ``completed``, the misses named); a task past its deadline times out; otherwise a command is due. Action
feedback (only for tasks with a ``handle``) goes out at most every ``FEEDBACK_PERIOD_S``, and for
a path also on every waypoint left.

Times are seconds on the caller's monotonic clock; positions are metres.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from ctr_policy.control.controller import PathFollower, error_stats_m

STALE_REASONS = ("stale", "no_state")  # StateGate.ready reasons that mean "no fresh robot state"


@dataclass
class TaskFeedback:
    """Progress for an action client: reach (``error_m``, ``tip_m``, ``steps``) or path (``waypoint_index``, ``error_m``)."""

    error_m: float
    tip_m: np.ndarray | None = None
    steps: int = 0
    waypoint_index: int = -1


@dataclass
class TaskOutcome:
    """How a task ended: ``success``, the result ``message``, whether it was ``canceled``, and whether it
    ran to its end (``completed``: a path followed to its last waypoint, some beyond tolerance: the
    action succeeds with ``success`` false, as nav2's waypoint follower reports missed waypoints)."""

    success: bool
    message: str
    canceled: bool = False
    completed: bool = False


@dataclass
class TaskStep:
    """What the node does on one command slot (see :meth:`ReachTask.step`).

    ``feedback``: publish it first; ``show_goal_m``: the path moved on to this waypoint (display it);
    ``outcome``: the task ended (no command); ``goal_m``: compute and send a command towards this
    goal; ``stale``: the state is not fresh (the node warns). With neither outcome nor goal, wait.
    """

    outcome: TaskOutcome | None = None
    goal_m: np.ndarray | None = None
    feedback: TaskFeedback | None = None
    show_goal_m: np.ndarray | None = None
    stale: bool = False


@dataclass
class ReachTask:
    """The active goal or path (see the module docstring). ``handle``: the caller's reference for
    the goal (policy_node: the action's goal handle; None for goals from topics, which get no feedback)."""

    FEEDBACK_PERIOD_S: ClassVar[float] = 0.05

    kind: str  # "reach" or "path"
    goal_m: np.ndarray | None
    tolerance_m: float
    deadline_s: float
    follower: PathFollower | None = None
    handle: object = None
    steps: int = 0
    last_feedback_s: float = 0.0

    @classmethod
    def reach(cls, goal_m, tolerance_m: float, deadline_s: float, handle=None) -> "ReachTask":
        """Reach ``goal_m`` (m) within ``tolerance_m`` before ``deadline_s``."""
        return cls("reach", np.asarray(goal_m, dtype=float), float(tolerance_m), float(deadline_s), handle=handle)

    @classmethod
    def path(cls, waypoints_m, tolerance_m: float, deadline_s: float, steps_per_waypoint: int, approach_steps: int,
             handle=None) -> "ReachTask":
        """Follow ``waypoints_m`` (k, 3) in order (:class:`PathFollower`'s schedule) before ``deadline_s``."""
        follower = PathFollower(waypoints_m, tolerance_m, steps_per_waypoint, approach_steps)
        return cls("path", None, float(tolerance_m), float(deadline_s), follower=follower, handle=handle)

    @property
    def target_m(self) -> np.ndarray:
        """The point the policy drives to now: the goal, or the path's current waypoint."""
        return self.goal_m if self.kind == "reach" else self.follower.goal_m

    @property
    def path_m(self) -> np.ndarray | None:
        """The path's waypoints (None for a reach goal)."""
        return None if self.kind == "reach" else self.follower.waypoints_m

    def _feedback_due(self, now_s: float) -> bool:
        return self.handle is not None and now_s - self.last_feedback_s >= self.FEEDBACK_PERIOD_S

    def step(self, now_s: float, not_ready: str, state, cancel_requested: bool = False, robot_problem: str = "") -> TaskStep:
        """One command slot. ``not_ready``: "" when the state may be acted on, else StateGate's reason;
        ``state``: the latest state (``tip_m`` read) when it may; ``robot_problem``: why the robot
        must not be driven ("" when it may)."""
        if cancel_requested:
            return TaskStep(outcome=TaskOutcome(False, "canceled", canceled=True))
        if robot_problem:
            return TaskStep(outcome=TaskOutcome(False, f"aborted: {robot_problem}"))
        if not_ready:
            stale = not_ready in STALE_REASONS
            if now_s > self.deadline_s:
                return TaskStep(outcome=TaskOutcome(False, f"timed out after {self.steps} commands" + (
                    " (no fresh robot state)" if stale else "")), stale=stale)
            return TaskStep(stale=stale)
        tip_m = state.tip_m
        step = TaskStep()
        if self.kind == "path":
            follower = self.follower
            advanced = follower.update(tip_m)
            if advanced and not follower.done:
                step.show_goal_m = follower.goal_m
            if self.handle is not None:
                if advanced:
                    step.feedback = TaskFeedback(follower.errors_m[-1], waypoint_index=follower.index - 1)
                elif self._feedback_due(now_s) and not follower.done:
                    step.feedback = TaskFeedback(follower.error_m(tip_m), waypoint_index=follower.index)
                if step.feedback is not None:
                    self.last_feedback_s = now_s
            if follower.done:
                stats = error_stats_m(follower.errors_m)
                ok = follower.reached_all()
                step.outcome = TaskOutcome(ok, f"followed {len(follower.errors_m)} waypoints: mean error {stats['mean_m'] * 1e3:.3f} mm, "
                                           f"max {stats['max_m'] * 1e3:.3f} mm" + ("" if ok else f"; {follower.beyond_tolerance_text()}"),
                                           completed=True)
                return step
            goal = follower.goal_m
        else:
            goal = self.goal_m
            error = float(np.linalg.norm(tip_m - goal))
            if error <= self.tolerance_m:
                step.outcome = TaskOutcome(True, f"reached: error {error * 1e3:.3f} mm <= {self.tolerance_m * 1e3:.3f} mm")
                return step
            if self._feedback_due(now_s):
                self.last_feedback_s = now_s
                step.feedback = TaskFeedback(error, tip_m=tip_m, steps=self.steps)
        if now_s > self.deadline_s:
            step.outcome = TaskOutcome(False, f"timed out after {self.steps} commands")
            return step
        step.goal_m = goal
        return step

    def sent(self) -> None:
        """A command computed for :meth:`step`'s goal went out."""
        self.steps += 1
        if self.kind == "path":
            self.follower.count_step()

    def final_error_m(self, tip_m) -> float:
        """A reach goal's distance (m) from ``tip_m`` (None: no state yet, NaN)."""
        return float(np.linalg.norm(tip_m - self.goal_m)) if tip_m is not None else float("nan")

    def path_summary(self) -> dict:
        """A path's tracking errors (mean, std, max, m: :func:`error_stats_m`) and the tips where it left each waypoint."""
        return {**error_stats_m(self.follower.errors_m), "followed_m": list(self.follower.followed_m)}
