"""task_node: the training task's services beside a robot driver that offers only the driver contract.

Serves
    ``sample_goal`` (ctr_interfaces/SampleGoal): joints drawn uniformly from the feasible joint space
        of ``tubes`` (Eqs. 4-5, seeded by ``seed``) and the tip they reach on the task's model
        (``model``: dominant_stiffness or cosserat), frame ``<frame_prefix>ctr_base``, metres. The
        robot does not move. On hardware the goal is the model's tip of those joints: reachable in
        the model, within the model's error of the robot's workspace (docs/cosserat.md).
    ``reset_robot`` (ctr_interfaces/ResetRobot): random feasible joints (``randomize``) or the
        initial joints (``initial_rotation_rad`` / ``initial_extension_m``, default every rotation
        0 rad, every tube half extended), applied through the driver's ``set_joints``; the answer is
        the driver's (joints applied, tip measured). No driver, or none answering within
        ``driver_timeout_s``: success false and a message naming the service; nothing moved.

Run it beside a driver in the same namespace (``sim_node --ros-args -p task_services:=false`` or a
hardware driver), with trainer_node as the client; one task_node per robot. Its draws are the ones
sim_node's in-process task services make for the same seed (:class:`ctr_sim.task.sampler.TaskSampler`).
"""

from __future__ import annotations

import numpy as np
from ctr_interfaces.srv import ResetRobot, SetJoints
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.callback_groups import MutuallyExclusiveCallbackGroup
from rclpy.node import Node

from ctr_sim.core import kinematics
from ctr_sim.core.frames import BASE_FRAME, frame_prefix_problem, prefixed
from ctr_sim.core.plants import node_robot
from ctr_sim.driver.command_validation import SIM_NODE_PARAMETERS, validate_joints
from ctr_sim.ros_common.node_parameters import NodeParameter, declare, help_rows, problem
from ctr_sim.ros_common.service_qos import request_qos
from ctr_sim.task.sampler import TaskSampler
from ctr_sim.task.services import TaskServices

PARAMETERS = {
    "tubes": NodeParameter("paper3", "tube set: a preset (paper2, paper3, paper4) or a YAML file; read-only", "str", read_only=True),
    "model": NodeParameter("dominant_stiffness", "kinematic model of the goals: dominant_stiffness or cosserat; read-only", "str",
                           choices=("dominant_stiffness", "cosserat"), read_only=True),
    "seed": NodeParameter(0, "seed of the RNG of sample_goal and reset_robot(randomize); read-only", "int", low=0, high=2**63 - 1,
                          read_only=True),
    "frame_prefix": NodeParameter("", "prefix of the goal frame (e.g. 'robot1/'); read-only", "str", read_only=True,
                                  check=frame_prefix_problem),
    "driver_timeout_s": NodeParameter(5.0, "how long reset_robot waits for the driver's set_joints answer (s)", unit="s",
                                      low=0.0, high=3600.0, low_open=True),
    "service_queue_depth": SIM_NODE_PARAMETERS["service_queue_depth"],  # the same queues as sim_node's services
}
JOINT_PARAMETERS = {
    "initial_rotation_rad": "joints of reset_robot(randomize=false): rotation of each tube (rad); [] = 0",
    "initial_extension_m": "joints of reset_robot(randomize=false): extension of each tube (m); [] = half extended",
}


class TaskNode(Node):
    """See the module docstring."""

    def __init__(self, **node_kwargs):
        super().__init__("task_node", **node_kwargs)
        declare(self, PARAMETERS)
        for name, text in JOINT_PARAMETERS.items():
            self.declare_parameter(name, [], ParameterDescriptor(description=text, dynamic_typing=True, read_only=True))
        value = {name: self.get_parameter(name).value for name in PARAMETERS}
        problems = [p for p in (problem(PARAMETERS, n, v) for n, v in value.items()) if p]
        if problems:
            raise ValueError("; ".join(problems))
        tubes, plant = node_robot(value["tubes"], value["model"])
        self.tubes = tubes
        self._initial = self._initial_joints()
        self.driver_timeout_s = float(value["driver_timeout_s"])
        # The driver's answer and the timeout arrive while reset_robot's callback waits (it holds the
        # node's default, mutually exclusive group): they get a group of their own.
        self._driver_group = MutuallyExclusiveCallbackGroup()
        self._set_joints = self.create_client(SetJoints, "set_joints", callback_group=self._driver_group)
        requests = request_qos(int(value["service_queue_depth"]))
        self.task = TaskServices(self, TaskSampler(tubes, value["seed"], plant), lambda: self._initial, self._move,
                                 prefixed(value["frame_prefix"], BASE_FRAME), requests)
        self.get_logger().info(f"task services for {tubes.n_tubes} tubes ({value['tubes']}, {value['model']}), "
                               f"moving the driver through {self.resolve_service_name(self._set_joints.srv_name)}")

    def _initial_joints(self) -> tuple[np.ndarray, np.ndarray]:
        rotation, extension = kinematics.default_initial_joints(self.tubes)
        given = {name: [float(v) for v in (self.get_parameter(name).value or [])] for name in JOINT_PARAMETERS}
        if given["initial_rotation_rad"]:
            rotation = np.asarray(given["initial_rotation_rad"])
        if given["initial_extension_m"]:
            extension = np.asarray(given["initial_extension_m"])
        check = validate_joints(rotation, extension, self.tubes, policy="reject")
        if not check.accepted:
            raise ValueError(f"initial_rotation_rad / initial_extension_m: {check.message}")
        return check.rotation_rad, check.extension_m

    async def _move(self, rotation_rad, extension_m, message: str, response: ResetRobot.Response):
        """reset_robot: the driver's set_joints with these joints; its answer, or a failure naming the service."""
        service = self.resolve_service_name(self._set_joints.srv_name)
        if not self._set_joints.service_is_ready():
            return _failed(response, f"no driver serves {service}: nothing moved")
        future = self._set_joints.call_async(SetJoints.Request(rotation_rad=list(map(float, rotation_rad)),
                                                                extension_m=list(map(float, extension_m))))
        timer = self.create_timer(self.driver_timeout_s, future.cancel, callback_group=self._driver_group)  # await returns None when cancelled
        try:
            answer = await future
        finally:
            self.destroy_timer(timer)
        if answer is None:
            self._set_joints.remove_pending_request(future)
            return _failed(response, f"the driver did not answer {service} within driver_timeout_s = {self.driver_timeout_s:g} s")
        response.success = bool(answer.success)
        response.message = message if answer.success else f"{service} refused: {answer.message}"
        response.rotation_rad, response.extension_m, response.tip = answer.rotation_rad, answer.extension_m, answer.tip
        return response


def _failed(response: ResetRobot.Response, message: str) -> ResetRobot.Response:
    response.success = False
    response.message = message
    return response


def main(args=None) -> None:
    from ctr_sim.ros_common.node_help import exit_if_help, run_node

    exit_if_help("task_node", __doc__, help_rows(PARAMETERS) + [(n, [], t) for n, t in JOINT_PARAMETERS.items()], args)
    run_node("task_node", TaskNode, args)


if __name__ == "__main__":
    main()
