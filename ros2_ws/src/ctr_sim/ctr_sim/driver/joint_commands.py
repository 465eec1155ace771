"""Absolute joint position commands (``joint_commands``, sensor_msgs/JointState), the ros2_control side of sim_node.

topic_based_ros2_control's hardware interface (``topic_based_ros2_control/TopicBasedSystem``)
publishes the position commands of its joints as a JointState on ``joint_commands`` and reads the
robot on ``joint_states``; sim_node speaks both, so a ros2_control stack (a
JointTrajectoryController, a ForwardCommandController) can drive the simulated robot, and
policy_node (``command_interface:=joint_commands``) can drive a robot whose driver takes them.

Mapping: the joints are sim_node's ``tube_<i>_rotation`` (rad, revolute, wrapped to (-pi, pi])
and ``tube_<i>_extension`` (m, prismatic), i = 1 innermost. ``position`` holds the target of each
named joint; a joint not named, or named with NaN (ros2_control's "no command yet"), holds its
position. The command becomes an increment towards the target (the rotation the shorter way
round), which then goes through exactly the checks of JointDelta: limited per step
(``max_rotation_step_rad`` / ``max_extension_step_m``, clipped or rejected by
``over_limit_policy``), rotations wrapped, extensions projected onto Eqs. 4 and 5. So a far target
is approached by one step per command, as a ros2_control hardware interface that re-sends its
command each update cycle does.
"""

from __future__ import annotations

import math

import numpy as np

from ctr_sim.core.kinematics import wrap_angle_rad


def increments_towards(names, positions, joint_names: list[str], rotation_rad, extension_m) -> tuple[np.ndarray, np.ndarray]:
    """Increments (rotation (n,), extension (n,)) from the joints to the targets of a JointState command.

    Raises ValueError naming the field: a name that is not one of ``joint_names``, a repeated name,
    ``position`` of another length than ``name``, an infinite target, or no finite target at all.
    """
    names, positions = list(names), list(positions)
    if len(positions) != len(names):
        raise ValueError(f"joint_commands.position: {len(positions)} entries for {len(names)} names")
    n = len(rotation_rad)
    index = {name: i for i, name in enumerate(joint_names)}
    current = np.concatenate([np.asarray(rotation_rad, float), np.asarray(extension_m, float)])
    target = current.copy()
    seen, commanded = set(), 0
    for k, (name, value) in enumerate(zip(names, positions)):
        if name not in index:
            raise ValueError(f"joint_commands.name[{k}]: unknown joint {name!r} (joints: {', '.join(joint_names)})")
        if name in seen:
            raise ValueError(f"joint_commands.name[{k}]: joint {name!r} named twice")
        seen.add(name)
        value = float(value)
        if math.isnan(value):
            continue
        if not math.isfinite(value):
            raise ValueError(f"joint_commands.position[{k}] ({name}): must be finite (NaN = no command), got {value!r}")
        target[index[name]] = value
        commanded += 1
    if commanded == 0:
        raise ValueError("joint_commands.position: no finite target (every joint NaN or none named)")
    delta = target - current
    delta[:n] = wrap_angle_rad(delta[:n])  # the shorter way round
    return delta[:n], delta[n:]


def command_positions(rotation_rad, extension_m, rotation_delta_rad, extension_delta_m) -> list[float]:
    """The absolute targets (JointState.position order of :func:`ctr_sim.ros_common.ros_conversions.joint_names`) of increments."""
    rotation = wrap_angle_rad(np.asarray(rotation_rad, float) + np.asarray(rotation_delta_rad, float))
    extension = np.asarray(extension_m, float) + np.asarray(extension_delta_m, float)
    return [float(v) for v in rotation] + [float(v) for v in extension]
