"""Validation of joint commands and node parameters, ROS-free so that every node can reuse it.

A joint-delta command is one increment per tube: ``rotation_delta_rad`` (rad) and
``extension_delta_m`` (m), index 0 = tube 1 (innermost). Rules, applied by :func:`validate_joint_delta`:

* every value must be finite; a NaN or inf anywhere rejects the whole command;
* each array must be empty (no change for that joint kind) or have one entry per tube;
  any other length rejects the whole command;
* increments beyond the per-step limits are clipped to the limit (``policy='clip'``, the
  default) or reject the whole command (``policy='reject'``);
* an increment outside its physical range (``|rotation| > 2 pi`` rad, ``|extension| > 1 m``: longer
  than any tube) rejects the whole command under either policy: it is a units or encoding error,
  not a command that clipping could make sense of.

Absolute joints (``set_joints``, ``initial_*``, :func:`validate_joints`) have a physical range too:
``|rotation| <= 2 pi`` rad (one turn either way; inside it, rotations are wrapped to (-pi, pi]) and
``|extension| <= 1 m`` (longer than any tube; inside it, infeasible extensions are projected or
rejected by ``over_limit_policy`` as before). Outside it the request is refused: 1e308 rad used
to be answered "applied" with a meaningless wrapped angle, and degrees sent as radians or
millimetres as metres land there too.

Per-step limits: the paper's text gives 5 degrees and 0.1 mm per step; the authors' released
environments use 5 degrees and 1 mm. The limits are :class:`ctr_sim.core.limits.StepLimits` (default 5 degrees
and 1 mm; ``StepLimits.preset("paper")`` for the paper's text).

Every message names the offending field so that a warning can be acted on.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from ctr_sim.core.kinematics import TubeSet, extensions_feasible, project_extensions, wrap_angle_rad
from ctr_sim.core.limits import DEFAULT_LIMITS, StepLimits
from ctr_sim.ros_common.executors import EXECUTOR_PARAMETER
from ctr_sim.ros_common.realtime import REALTIME_PRIORITY_PARAMETER
from ctr_sim.ros_common.node_parameters import NodeParameter, at_least_a_hundredth_hz, problem, step_limit_parameters

OVER_LIMIT_POLICIES = ("clip", "reject")
# Each service's request queue: 0 keeps all (ctr_sim.ros_common.service_qos.KEEP_ALL; this module stays ROS-free),
# N > 0 keeps the last N. rclpy's default of 10 lost 2460 of a burst of 2500 calls without a word, and a
# keep-last 5000 lost what went beyond it (issue #34; benchmarks/service_burst.py, docs/faults.md).
SERVICE_QUEUE_DEPTH = 0
MAX_ABS_ROTATION_RAD = 2.0 * math.pi  # physical range of an absolute rotation and of a rotation increment (rad)
MAX_ABS_EXTENSION_M = 1.0  # physical range of an absolute extension and of an increment (m): longer than any tube
LIMIT_SLACK = 1.0 + 1e-12  # a value up to this factor over a per-step limit is within it (rounding of a limit-sized command)




@dataclass
class CommandCheck:
    """Outcome of a validation.

    Attributes:
        accepted: False when the command must not be applied at all.
        rotation_rad: the (possibly clipped) rotation values, shape (n,), rad; None when rejected.
        extension_m: the (possibly clipped) extension values, shape (n,), m; None when rejected.
        problems: one human-readable line per issue, each naming the field.
        clipped: True when values were changed to satisfy a limit.
    """

    accepted: bool
    rotation_rad: np.ndarray | None = None
    extension_m: np.ndarray | None = None
    problems: list[str] = field(default_factory=list)
    clipped: bool = False

    @property
    def message(self) -> str:
        """All problems in one line ('' when there are none)."""
        return "; ".join(self.problems)


def _as_array(values: Sequence[float], name: str, n_tubes: int, allow_empty: bool, problems: list[str]):
    arr = np.asarray(list(values), dtype=float)
    if arr.ndim != 1:
        problems.append(f"{name}: expected a flat array, got shape {arr.shape}")
        return None
    if arr.size == 0 and allow_empty:
        return np.zeros(n_tubes)
    if arr.size != n_tubes:
        expected = f"0 or {n_tubes}" if allow_empty else f"{n_tubes}"
        problems.append(f"{name}: expected {expected} entries (one per tube), got {arr.size}")
        return None
    finite = np.isfinite(arr)
    if not finite.all():
        bad = np.flatnonzero(~finite)
        problems.append(f"{name}[{int(bad[0])}]: must be finite, got {float(arr[bad[0]])!r}")
        return None
    return arr


def _outside_range(name: str, arr: np.ndarray, bound: float, unit: str, problems: list[str]) -> bool:
    """Append a problem naming ``name[i]`` and return True when some ``|arr[i]| > bound``."""
    beyond = np.abs(arr) > bound
    if not beyond.any():
        return False
    i = int(np.flatnonzero(beyond)[0])
    problems.append(f"{name}[{i}]: {arr[i]:.6g} {unit} is outside the physical range [{-bound:.6g}, {bound:.6g}] {unit}")
    return True


def _check_policy(policy: str) -> None:
    if policy not in OVER_LIMIT_POLICIES:
        raise ValueError(f"over_limit_policy: must be one of {OVER_LIMIT_POLICIES}, got {policy!r}")


def _physical_arrays(rotation, extension, names: tuple[str, str], n_tubes: int, allow_empty: bool, problems: list[str]):
    """``(rotation, extension)`` as float arrays of ``n_tubes`` finite values within the physical ranges,
    or None with the reasons (naming the fields ``names``) appended to ``problems``."""
    rot = _as_array(rotation, names[0], n_tubes, allow_empty, problems)
    ext = _as_array(extension, names[1], n_tubes, allow_empty, problems)
    if rot is None or ext is None:
        return None
    if (_outside_range(names[0], rot, MAX_ABS_ROTATION_RAD, "rad", problems)
            or _outside_range(names[1], ext, MAX_ABS_EXTENSION_M, "m", problems)):
        return None
    return rot, ext


def _within_limits(rotation_delta_rad, extension_delta_m, n_tubes: int, limits: StepLimits) -> CommandCheck | None:
    """The usual command (n finite values each, all within the limits) accepted in Python floats,
    a fraction of the NumPy path's cost on n values; None for anything else, which the full rules
    of :func:`validate_joint_delta` then judge (and word)."""
    try:
        rotation = [float(v) for v in rotation_delta_rad]
        extension = [float(v) for v in extension_delta_m]
    except (TypeError, ValueError):
        return None
    if len(rotation) != n_tubes or len(extension) != n_tubes:
        return None
    rotation_limit, extension_limit = limits.rotation_rad * LIMIT_SLACK, limits.extension_m * LIMIT_SLACK
    # `not (|v| <= limit)` is also true for NaN, so a non-finite value takes the full path
    if any(not (abs(v) <= rotation_limit) for v in rotation) or any(not (abs(v) <= extension_limit) for v in extension):
        return None
    return CommandCheck(True, np.array(rotation), np.array(extension))


def validate_joint_delta(
    rotation_delta_rad: Sequence[float],
    extension_delta_m: Sequence[float],
    n_tubes: int,
    limits: StepLimits = DEFAULT_LIMITS,
    policy: str = "clip",
) -> CommandCheck:
    """Check one joint-delta command; see the module docstring for the rules."""
    _check_policy(policy)
    within = _within_limits(rotation_delta_rad, extension_delta_m, n_tubes, limits)
    if within is not None:
        return within
    problems: list[str] = []
    arrays = _physical_arrays(rotation_delta_rad, extension_delta_m, ("rotation_delta_rad", "extension_delta_m"), n_tubes, True, problems)
    if arrays is None:
        return CommandCheck(False, problems=problems)
    rot, ext = arrays
    clipped = False
    for name, arr, limit, unit in (
        ("rotation_delta_rad", rot, limits.rotation_rad, "rad"),
        ("extension_delta_m", ext, limits.extension_m, "m"),
    ):
        beyond = np.abs(arr) > limit * LIMIT_SLACK
        if beyond.any():
            i = int(np.flatnonzero(beyond)[0])
            problems.append(f"{name}[{i}]: |{arr[i]:.6g}| {unit} exceeds the per-step limit {limit:.6g} {unit}")
            if policy == "reject":
                return CommandCheck(False, problems=problems)
            np.clip(arr, -limit, limit, out=arr)
            clipped = True
    return CommandCheck(True, rot, ext, problems, clipped)


def validate_joints(
    rotation_rad: Sequence[float],
    extension_m: Sequence[float],
    tubes: TubeSet,
    policy: str = "clip",
) -> CommandCheck:
    """Check absolute joints (a set-joints request or an initial configuration).

    Values outside the physical range (module docstring) are refused. Rotations are wrapped to
    (-pi, pi]; extensions outside the constraints of Eqs. 4 and 5 are
    projected onto them (``policy='clip'``) or rejected (``policy='reject'``).
    """
    _check_policy(policy)
    problems: list[str] = []
    arrays = _physical_arrays(rotation_rad, extension_m, ("rotation_rad", "extension_m"), tubes.n_tubes, False, problems)
    if arrays is None:
        return CommandCheck(False, problems=problems)
    rot, ext = arrays
    rot = wrap_angle_rad(rot)
    clipped = False
    if not extensions_feasible(tubes, ext):
        problems.append(
            f"extension_m: {np.round(ext, 6).tolist()} m violates the joint constraints "
            f"(-L_i <= beta_i <= 0, bases and tips ordered; L = {list(tubes.lengths_m)} m)"
        )
        if policy == "reject":
            return CommandCheck(False, problems=problems)
        ext = project_extensions(tubes, ext)
        clipped = True
    return CommandCheck(True, rot, ext, problems, clipped)


def _off_or_at_least_a_hundredth_hz(value) -> str | None:
    """0 (off) or a rate from 0.01 Hz."""
    return None if value == 0 else at_least_a_hundredth_hz(value)


SIM_NODE_PARAMETERS = {
    "tubes": NodeParameter("paper3", "tube set: 'paper2', 'paper3', 'paper4' (Table 1) or a YAML file path; read-only", "str", read_only=True),
    "model": NodeParameter("dominant_stiffness", "kinematic model of the simulated robot: 'dominant_stiffness' (the paper's) or "
                           "'cosserat' (torsionally compliant, ctr_sim.core.cosserat; needs tube mechanics); read-only", "str",
                           choices=("dominant_stiffness", "cosserat"), read_only=True),
    # at least 0.01 Hz: a slower timer's period (ns) overflows rclpy's timer (3e-159 Hz did, applied and then raising)
    "rate_hz": NodeParameter(100.0, "publication rate of joint_states and tip_pose (Hz)", unit="Hz", low=0.0, high=10000.0, low_open=True,
                             check=at_least_a_hundredth_hz),
    "backbone_rate_hz": NodeParameter(10.0, "publication rate of the backbone Path (Hz); 0 disables it", unit="Hz", low=0.0, high=1000.0,
                                      note="(0 disables the backbone)", check=_off_or_at_least_a_hundredth_hz),
    **step_limit_parameters(),  # max_rotation_step_rad, max_extension_step_m (also policy_node's and trainer_node's)
    "command_timeout_s": NodeParameter(0.5, "commands stamped earlier than this are stale (s); 0 = no check", unit="s", low=0.0,
                                       high=3600.0, note="(0 = no stale check)"),
    "over_limit_policy": NodeParameter("clip", "'clip' (clip to the limits, warn) or 'reject' (drop the command, warn)", "str",
                                       choices=OVER_LIMIT_POLICIES),
    "seed": NodeParameter(0, "seed of the RNG used by sample_goal and reset_robot(randomize)", "int", low=0, high=2**63 - 1),
    "state_qos": NodeParameter("reliable", "QoS of joint_states/tip_pose: 'reliable' or 'sensor_data'; read-only", "str",
                               choices=("reliable", "sensor_data"), read_only=True),
    "service_queue_depth": NodeParameter(SERVICE_QUEUE_DEPTH, "request queue of each service (reset_robot, set_joints, "
                                         "sample_goal): 0 keeps all (no request is dropped; a keep-all client beyond DDS's limits "
                                         "gets an error from its send); N keeps the last N (a burst beyond N loses its oldest "
                                         "requests without a word; rclpy's default is 10); docs/faults.md; read-only", "int",
                                         low=0, high=100_000, read_only=True, note="(0 = keep all)"),
    "tip_noise_m": NodeParameter(0.0, "standard deviation of the simulated tip tracker per axis (m): tip_pose, robot_state and "
                                 "the services' tips are measured, true_tip_pose stays true (rung 4 of the sim-to-real ladder: "
                                 "0.0008; ctr_sim.driver.measurement_noise)", unit="m", low=0.0, high=0.01),
    "joint_noise_rad": NodeParameter(0.0, "standard deviation of the simulated rotation encoders (rad) on what is published as "
                                     "measured; the robot moves from its true joints (rung 4: 0.01745, 1 degree)", unit="rad",
                                     low=0.0, high=0.2),
    "noise_seed": NodeParameter(0, "seed of the measurement noise (tip_noise_m, joint_noise_rad)", "int", low=0, high=2**63 - 1),
    "executor": EXECUTOR_PARAMETER,
    "realtime_priority": REALTIME_PRIORITY_PARAMETER,
    "task_services": NodeParameter(True, "also serve the training task's sample_goal and reset_robot (ctr_sim.task); false: "
                                   "the driver contract only, with task_node beside it as beside a hardware driver; read-only",
                                   "bool", read_only=True),
}


def parameter_problem(name: str, value) -> str | None:
    """Why ``value`` is not acceptable for the sim_node parameter ``name``, or None when it is.

    Array parameters of joints (``initial_*``) are checked against the tube set elsewhere.
    """
    return problem(SIM_NODE_PARAMETERS, name, value)


def command_stamp_problem(stamp_sec: int, stamp_nanosec: int, now_s: float, timeout_s: float) -> str | None:
    """Why a command with this header stamp must be dropped (None when it may be applied).

    A zero stamp (0 s, 0 ns) means "unstamped" and is never stale. Otherwise, with
    ``timeout_s`` > 0, a stamp more than ``timeout_s`` before ``now_s`` is stale, one more than
    ``timeout_s`` after it comes from the future (a wrong clock; it would otherwise never turn
    stale), and a negative stamp is refused outright. ``timeout_s`` = 0 turns the check off.
    """
    if stamp_sec == 0 and stamp_nanosec == 0:
        return None
    if timeout_s <= 0.0:
        return None
    if stamp_sec < 0:
        return f"header.stamp: negative ({stamp_sec} s); use 0 for an unstamped command"
    age_s = now_s - (stamp_sec + stamp_nanosec * 1e-9)
    if age_s > timeout_s:
        return f"header.stamp: stale command ({age_s:.3f} s old > command_timeout_s {timeout_s:g} s)"
    if age_s < -timeout_s:
        return f"header.stamp: {-age_s:.3f} s in the future (> command_timeout_s {timeout_s:g} s; clocks differ?)"
    return None
