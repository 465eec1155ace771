"""``sample_goal`` and ``reset_robot`` (ctr_interfaces) served on a node from a :class:`TaskSampler`.

The group is mounted by sim_node (moving its own state) and by task_node (moving a driver through its
``set_joints`` service); what moves the robot is the ``move`` callable given to it. Requests queue
``qos`` deep (a burst is answered, not dropped; docs/faults.md).
"""

from __future__ import annotations

import inspect
from typing import Awaitable, Callable

from ctr_interfaces.srv import ResetRobot, SampleGoal

from ctr_sim.ros_common.ros_conversions import point_msg
from ctr_sim.task.sampler import TaskSampler
from ctr_sim.ros_common.service_qos import serve

# move(rotation_rad, extension_m, message, response) fills and returns a ResetRobot response
# (success, message, joints applied, tip), or an awaitable of it.
MoveFn = Callable[..., "ResetRobot.Response | Awaitable[ResetRobot.Response]"]


class TaskServices:
    """The training-task service group on ``node``: ``reset_robot`` to the initial joints
    (``initial_joints()``) or to random ones, ``sample_goal`` (the robot does not move)."""

    def __init__(self, node, sampler: TaskSampler, initial_joints: Callable, move: MoveFn, base_frame: str, qos):
        self.node, self.sampler, self.initial_joints, self.move, self.base_frame = node, sampler, initial_joints, move, base_frame
        serve(node, ResetRobot, "reset_robot", self._on_reset, qos)
        serve(node, SampleGoal, "sample_goal", self._on_sample_goal, qos)

    async def _on_reset(self, request: ResetRobot.Request, response: ResetRobot.Response):
        joints = self.sampler.random_joints() if request.randomize else self.initial_joints()
        message = "reset to random joints" if request.randomize else "reset to initial joints"
        result = self.move(*joints, message, response)
        return (await result) if inspect.isawaitable(result) else result

    def _on_sample_goal(self, request: SampleGoal.Request, response: SampleGoal.Response):
        rotation, extension, tip = self.sampler.goal()
        response.success = True
        response.message = "sampled uniformly from the feasible joint space"
        response.goal.header.stamp = self.node.get_clock().now().to_msg()
        response.goal.header.frame_id = self.base_frame
        response.goal.point = point_msg(tip)
        response.rotation_rad = rotation.tolist()
        response.extension_m = extension.tolist()
        return response
