"""sim_node, policy_node and a client in one process, on one executor: the graph of the policy_node tests.

The ``policy_graph`` fixture (:mod:`ctr_policy.testing.fixtures`) makes one on the test's own
context and domain id and closes it after the test. Needs rclpy (imported on first use).
"""

from __future__ import annotations


def params(**values) -> list:
    """rclpy Parameters from keyword arguments."""
    from rclpy.parameter import Parameter

    return [Parameter(k, value=v) for k, v in values.items()]


class PolicyGraph:
    """sim_node (``sim=False``: none) + policy_node + a :class:`GraphClient` recording ``joint_delta``.

    ``sim_parameters`` go to sim_node (``frame_prefix``, ``base_xyz_m``, ...), ``policy_parameters`` to policy_node (``policy_path`` among them: without it, the shipped
    policy of ``tubes``). Ready once policy_node hears the client's ``goal`` publisher and, with a
    sim_node, has its first state."""

    def __init__(self, context, *, sim: bool = True, tubes: str = "paper3", sim_seed: int = 3, ready_timeout_s: float = 20.0,
                 sim_parameters: dict | None = None, **policy_parameters):
        from ctr_interfaces.msg import JointDelta
        from geometry_msgs.msg import PointStamped

        from ctr_policy.nodes.graph_client import GraphClient
        from ctr_policy.nodes.policy_node import PolicyNode
        from ctr_sim.driver.sim_node import SimNode

        self.client = GraphClient("test_client", context=context)
        self.sim = self.policy = None
        try:
            self.sim = SimNode(context=context, parameter_overrides=params(tubes=tubes, seed=sim_seed, **(sim_parameters or {}))) if sim else None
            self.policy = PolicyNode(context=context, parameter_overrides=params(tubes=tubes, **policy_parameters))
            for node in (self.sim, self.policy):
                if node is not None:
                    self.client.executor.add_node(node)
            self.deltas: list = []
            self.client.node.create_subscription(JointDelta, "joint_delta", self.deltas.append, 100)
            self.goal_pub = self.client.node.create_publisher(PointStamped, "goal", 10)
            assert self.client.spin_until(lambda: self.goal_pub.get_subscription_count() > 0
                                          and (self.sim is None or self.policy.gate.state() is not None), ready_timeout_s), \
                "policy_node did not hear the goal topic or get a first state"
        except BaseException:
            self.close()
            raise

    def publisher(self, msg_type, topic: str, timeout_s: float = 10.0):
        """A publisher of the client on ``topic``, returned once a subscriber has matched it."""
        pub = self.client.node.create_publisher(msg_type, topic, 10)
        assert self.client.spin_until(lambda: pub.get_subscription_count() > 0, timeout_s), f"no subscriber matched {topic}"
        return pub

    def publish_goal(self, xyz, frame: str = "ctr_base") -> None:
        from geometry_msgs.msg import PointStamped

        msg = PointStamped()
        msg.header.frame_id = frame
        msg.point.x, msg.point.y, msg.point.z = (float(v) for v in xyz)
        self.goal_pub.publish(msg)

    def send(self, action_type, name: str, goal):
        """Send an action goal; returns its goal handle once the server answered."""
        client = self.client._action_client(action_type, name)
        assert self.client.spin_until(client.server_is_ready, 10.0)
        sent = client.send_goal_async(goal)
        assert self.client.spin_until(sent.done, 10.0)
        return sent.result()

    def result(self, handle, timeout_s: float = 60.0):
        future = handle.get_result_async()
        assert self.client.spin_until(future.done, timeout_s), "the action never ended with a result"
        return future.result()

    @staticmethod
    def reach_goal(xyz, tolerance_m: float = 0.0, timeout_s: float = 0.0):
        """A ReachGoal goal in ctr_base (0 = the server's defaults)."""
        from ctr_interfaces.action import ReachGoal

        goal = ReachGoal.Goal()
        goal.goal.header.frame_id = "ctr_base"
        goal.goal.point.x, goal.goal.point.y, goal.goal.point.z = (float(v) for v in xyz)
        goal.tolerance_m, goal.timeout_s = float(tolerance_m), float(timeout_s)
        return goal

    def sampled(self) -> tuple:
        """A goal from sim_node's sample_goal service, as (x, y, z)."""
        p = self.client.sample_goal().goal.point
        return (p.x, p.y, p.z)

    def close(self) -> None:
        for node in (self.sim, self.policy):
            if node is not None:
                self.client.executor.remove_node(node)
                node.destroy_node()
        self.sim = self.policy = None
        self.client.close()
