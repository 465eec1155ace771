"""GraphClient: a client node with helpers that spin until an answer arrives or a deadline passes.

The client side of the ``ctr`` command, the demo, the benchmarks and the tests (reach_goal and
follow_path actions, sample_goal, topic collection, a Path publisher).
"""

from __future__ import annotations

import os
import sys
import time

import numpy as np

from ctr_sim.core.frames import BASE_FRAME
from ctr_sim.ros_common.service_qos import caller_qos


ROS_ARGS: list[str] = []  # rclpy arguments of the command line (``ctr ... --ros-args -r __ns:=/robot1``): its nodes' remaps


class GraphClient:
    """A client node with helpers that spin until an answer arrives or a deadline passes."""

    RESEND_S = 2.0  # an unanswered idempotent service request (or action goal request) is sent again after this long
    GOAL_ANSWER_S = 10.0  # how long an action goal request is resent before the call gives up

    def __init__(self, name: str = "ctr_cli", context=None, domain_id: int | None = None):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node

        from ctr_sim.ros_common.dds_defaults import apply_dds_defaults

        apply_dds_defaults()
        self._owns_context = context is None
        if context is None:
            context = rclpy.Context()
            kwargs = {"domain_id": domain_id} if domain_id is not None else {}
            rclpy.init(args=ROS_ARGS or None, context=context, **kwargs)
        self.context = context
        self.node = Node(name, context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self._action_clients = {}
        self._service_clients = {}

    def spin_until(self, predicate, timeout_s: float) -> bool:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    def spin_for(self, duration_s: float) -> None:
        self.spin_until(lambda: False, duration_s)

    def _action_client(self, action_type, name: str):
        from rclpy.action import ActionClient

        if name not in self._action_clients:
            # deep keep-last (service_qos.caller_qos): every answer of a burst fits, and the server is never pushed back
            self._action_clients[name] = ActionClient(self.node, action_type, name, goal_service_qos_profile=caller_qos,
                                                      result_service_qos_profile=caller_qos, cancel_service_qos_profile=caller_qos)
        return self._action_clients[name]

    def wait_for_server(self, name: str, timeout_s: float = 30.0) -> bool:
        from ctr_interfaces.action import FollowPath, ReachGoal

        client = self._action_client({"reach_goal": ReachGoal, "follow_path": FollowPath}[name], name)
        return self.spin_until(client.server_is_ready, timeout_s)

    def _run_action(self, action_type, name: str, goal, timeout_s: float, on_feedback=None):
        """Send ``goal``; returns ``(status_name, result)``; raises TimeoutError."""
        from action_msgs.msg import GoalStatus

        client = self._action_client(action_type, name)
        if not self.spin_until(client.server_is_ready, min(timeout_s, 30.0)):
            raise TimeoutError(f"action server '{name}' not available (is policy_node running on ROS_DOMAIN_ID "
                               f"{os.environ.get('ROS_DOMAIN_ID', '0')}?)")
        callback = (lambda fb: on_feedback(fb.feedback)) if on_feedback else None
        # The goal request is sent again every RESEND_S while unanswered, for GOAL_ANSWER_S: a request written
        # while a restarted policy_node's server is not matched yet is lost in DDS, and a killed server still
        # counts as ready until its lease ends (docs/faults.md). Should a lost-looking request arrive after all,
        # the server takes the newer goal (preempting the older): the newest accepted one is followed.
        requests = self._send_until_answered(lambda: client.send_goal_async(goal, feedback_callback=callback), self.GOAL_ANSWER_S)
        if not any(f.done() for f in requests):
            raise TimeoutError(f"'{name}': no answer to the goal request ({len(requests)} sent in {self.GOAL_ANSWER_S:g} s)")
        if len(requests) > 1:
            self.spin_until(lambda: all(f.done() for f in requests), 0.2)  # a late answer to an earlier copy
        answered = [f.result() for f in requests if f.done()]
        handle = next((h for h in reversed(answered) if h.accepted), answered[-1])
        if not handle.accepted:
            return "rejected", None
        result_future = handle.get_result_async()
        if not self.spin_until(result_future.done, timeout_s):
            handle.cancel_goal_async()
            self.spin_for(0.5)
            raise TimeoutError(f"'{name}': no result within {timeout_s:.0f} s (goal cancelled)")
        response = result_future.result()
        names = {GoalStatus.STATUS_SUCCEEDED: "succeeded", GoalStatus.STATUS_ABORTED: "aborted", GoalStatus.STATUS_CANCELED: "canceled"}
        return names.get(response.status, f"status {response.status}"), response.result

    def reach(self, xyz_m, frame_id: str = BASE_FRAME, tolerance_m: float = 0.0, timeout_s: float = 0.0, on_feedback=None, wait_s: float = 60.0):
        """reach_goal action; ``tolerance_m`` / ``timeout_s`` 0 = the server's defaults."""
        from ctr_interfaces.action import ReachGoal

        goal = ReachGoal.Goal()
        goal.goal.header.frame_id = frame_id
        goal.goal.header.stamp = self.node.get_clock().now().to_msg()
        goal.goal.point.x, goal.goal.point.y, goal.goal.point.z = (float(v) for v in xyz_m)
        goal.tolerance_m = float(tolerance_m)
        goal.timeout_s = float(timeout_s)
        return self._run_action(ReachGoal, "reach_goal", goal, (timeout_s or wait_s) + 10.0, on_feedback)

    def follow(self, points_m, tolerance_m: float = 0.0, timeout_s: float = 0.0, on_feedback=None, wait_s: float = 180.0,
               frame_id: str = ""):
        """follow_path action through ``points_m`` (k, 3) in ``frame_id`` (empty: the robot's base frame)."""
        from ctr_interfaces.action import FollowPath
        from ctr_sim.ros_common.ros_conversions import path_msg

        goal = FollowPath.Goal()
        goal.path = path_msg(self.node.get_clock().now().to_msg(), np.asarray(points_m, dtype=float), frame_id)
        goal.tolerance_m = float(tolerance_m)
        goal.timeout_s = float(timeout_s)
        return self._run_action(FollowPath, "follow_path", goal, (timeout_s or wait_s) + 10.0, on_feedback)

    def sample_goal(self, timeout_s: float = 10.0):
        """sim_node's sample_goal service response."""
        from ctr_interfaces.srv import SampleGoal

        # One client for the node's lifetime: a new one per call adds DDS endpoints that every
        # participant of the domain keeps (sim_node and policy_node grew about 13 and 6 kB a call).
        client = self._service_clients.get("sample_goal")
        if client is None:
            client = self._service_clients["sample_goal"] = self.node.create_client(SampleGoal, "sample_goal", qos_profile=caller_qos)
        if not self.spin_until(client.service_is_ready, timeout_s):
            raise TimeoutError("service 'sample_goal' not available (is sim_node running?)")
        # Sent again every RESEND_S while unanswered (a sample is as good as another): a request
        # written while a restarted sim_node's service is not matched yet is lost in DDS (volatile),
        # and a killed server still counts as "ready" until its lease ends (docs/faults.md).
        futures = self._send_until_answered(lambda: client.call_async(SampleGoal.Request()), timeout_s)
        for future in futures:
            if not future.done():
                client.remove_pending_request(future)
        answered = next((f for f in futures if f.done()), None)
        if answered is None:
            raise TimeoutError(f"sample_goal: no response within {timeout_s:g} s ({len(futures)} requests)")
        return answered.result()

    def _send_until_answered(self, send, timeout_s: float) -> list:
        """``send()`` (a request, returning its future) again every ``RESEND_S`` until one is answered or
        ``timeout_s`` passed; the futures of every copy sent (none done: no answer in time)."""
        futures, deadline = [], time.monotonic() + timeout_s
        while not any(f.done() for f in futures) and time.monotonic() < deadline:
            futures.append(send())
            self.spin_until(lambda: any(f.done() for f in futures), min(self.RESEND_S, max(deadline - time.monotonic(), 0.0)))
        return futures

    def set_parameters(self, node_name: str, values: dict, timeout_s: float = 10.0) -> list:
        """Set parameters of another node (what ``ros2 param set`` does); returns the results
        (``successful``, ``reason``) in the order of ``values``."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        client = self.node.create_client(SetParameters, f"/{node_name.lstrip('/')}/set_parameters")
        try:
            if not self.spin_until(client.service_is_ready, timeout_s):
                raise TimeoutError(f"node '{node_name}' offers no set_parameters service")
            request = SetParameters.Request(parameters=[Parameter(k, value=v).to_parameter_msg() for k, v in values.items()])
            future = client.call_async(request)
            if not self.spin_until(future.done, timeout_s):
                raise TimeoutError(f"{node_name}/set_parameters: no response")
            return list(future.result().results)
        finally:
            self.node.destroy_client(client)

    def collect(self, topic: str, count: int, timeout_s: float = 10.0) -> list:
        """The next ``count`` messages of ``joint_states`` or ``tip_pose``."""
        from geometry_msgs.msg import PoseStamped
        from rclpy.qos import qos_profile_sensor_data
        from sensor_msgs.msg import JointState

        types = {"joint_states": JointState, "tip_pose": PoseStamped}
        if topic.lstrip("/") not in types:
            raise ValueError(f"topic: one of {sorted(types)}, got {topic!r}")
        received: list = []
        sub = self.node.create_subscription(types[topic.lstrip("/")], topic, received.append, qos_profile_sensor_data)
        self.spin_until(lambda: len(received) >= count, timeout_s)
        self.node.destroy_subscription(sub)
        return received[:count]

    def close(self) -> None:
        import rclpy

        for client in self._action_clients.values():
            client.destroy()
        for client in self._service_clients.values():
            self.node.destroy_client(client)
        self.executor.shutdown()
        self.node.destroy_node()
        if self._owns_context:
            rclpy.try_shutdown(context=self.context)


def publish_path(points_m) -> int:
    """Publish a nav_msgs/Path once on ``path`` (after a subscriber appears) and return 0."""
    from nav_msgs.msg import Path
    from rclpy.qos import QoSProfile

    from ctr_sim.ros_common.ros_conversions import path_msg

    client = GraphClient("ctr_path_publisher")
    try:
        pub = client.node.create_publisher(Path, "path", QoSProfile(depth=1))
        if not client.spin_until(lambda: pub.get_subscription_count() > 0, 10.0):
            print("error: nobody subscribes to 'path' (is policy_node running?)", file=sys.stderr)
            return 1
        pub.publish(path_msg(client.node.get_clock().now().to_msg(), np.asarray(points_m)))
        client.spin_for(0.3)
        print(f"published a Path of {len(points_m)} waypoints on 'path'")
        return 0
    finally:
        client.close()
