"""sim_node's TF (world -> ctr_base static, ctr_base -> ctr_tip), tip orientation, tube markers, parameters, echo QoS."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
tf2_msgs = pytest.importorskip("tf2_msgs.msg")

from geometry_msgs.msg import PoseStamped  # noqa: E402
from rcl_interfaces.msg import ParameterType  # noqa: E402
from rcl_interfaces.srv import GetParameters, ListParameters  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.node import Node  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data  # noqa: E402
from visualization_msgs.msg import Marker, MarkerArray  # noqa: E402

from ctr_sim.driver.sim_node import SimNode  # noqa: E402
from ctr_sim.testing import ros_env, spin_until  # noqa: E402
from ctr_sim.ros_common.visualization import quaternion_xyzw, tip_transform  # noqa: E402

pytestmark = pytest.mark.timeout(120)


def _graph(ros_context, **overrides):
    sim = SimNode(context=ros_context, parameter_overrides=[Parameter(k, value=v) for k, v in overrides.items()])
    client = Node("tf_client", context=ros_context)
    executor = SingleThreadedExecutor(context=ros_context)
    executor.add_node(sim)
    executor.add_node(client)
    return sim, client, executor


def test_tf_tree_tip_pose_and_markers(ros_context):
    sim, client, executor = _graph(ros_context, tubes="paper3", base_xyz_m=[0.1, 0.0, 0.5], base_rpy_rad=[3.14159, 0.0, 0.0],
                                   initial_extension_m=[-0.05, -0.03, -0.01], initial_rotation_rad=[0.5, -1.0, 2.0])
    latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    static, dynamic, tips, markers = [], [], [], []
    client.create_subscription(tf2_msgs.TFMessage, "/tf_static", static.append, latched)
    client.create_subscription(tf2_msgs.TFMessage, "/tf", dynamic.append, QoSProfile(depth=10))
    client.create_subscription(PoseStamped, "tip_pose", tips.append, qos_profile_sensor_data)
    client.create_subscription(MarkerArray, "robot_markers", markers.append, latched)
    try:
        assert spin_until(executor, lambda: static and dynamic and tips and markers, 10.0)
        world = static[-1].transforms[0]
        assert (world.header.frame_id, world.child_frame_id) == ("world", "ctr_base")
        assert world.transform.translation.z == pytest.approx(0.5)
        assert abs(world.transform.rotation.x) == pytest.approx(1.0, abs=1e-5)  # roll of pi
        tip_tf = dynamic[-1].transforms[0]
        assert (tip_tf.header.frame_id, tip_tf.child_frame_id) == ("ctr_base", "ctr_tip")
        expected = tip_transform(sim.tubes, sim.rotation_rad, sim.extension_m)
        q = tips[-1].pose.orientation
        assert (q.x, q.y, q.z, q.w) == pytest.approx(quaternion_xyzw(expected), abs=1e-9)
        assert abs(q.w) < 0.999  # a bent robot: not the identity any more
        r = tip_tf.transform.rotation
        assert (r.x, r.y, r.z, r.w) == pytest.approx((q.x, q.y, q.z, q.w))
        p = tip_tf.transform.translation
        assert (p.x, p.y, p.z) == pytest.approx(tuple(sim.tip_m))
        tubes = [m for m in markers[-1].markers if m.ns == "tubes"]
        assert [m.id for m in tubes] == [1, 2, 3] and all(m.type == Marker.LINE_STRIP for m in tubes)
        assert len({(m.color.r, m.color.g, m.color.b) for m in tubes}) == 3
        assert tubes[0].scale.x < tubes[1].scale.x < tubes[2].scale.x
        end = tubes[0].points[-1]
        assert (end.x, end.y, end.z) == pytest.approx(tuple(sim.tip_m))
    finally:
        executor.shutdown()
        client.destroy_node()
        sim.destroy_node()


def test_get_parameters_returns_every_parameter(ros_context):
    sim, client, executor = _graph(ros_context, tubes="paper2")
    try:
        lister = client.create_client(ListParameters, "/sim_node/list_parameters")
        getter = client.create_client(GetParameters, "/sim_node/get_parameters")
        assert spin_until(executor, lambda: lister.service_is_ready() and getter.service_is_ready(), 10.0)
        names_future = lister.call_async(ListParameters.Request())
        assert spin_until(executor, names_future.done, 10.0)
        names = list(names_future.result().result.names)
        assert {"initial_rotation_rad", "initial_extension_m", "world_frame", "base_xyz_m", "state_qos"} <= set(names)
        values_future = getter.call_async(GetParameters.Request(names=names))
        assert spin_until(executor, values_future.done, 10.0)
        values = values_future.result().values
        assert len(values) == len(names)
        unset = [n for n, v in zip(names, values) if v.type == ParameterType.PARAMETER_NOT_SET]
        assert not unset, f"parameters without a value (ros2 param dump would fail): {unset}"
    finally:
        executor.shutdown()
        client.destroy_node()
        sim.destroy_node()


def test_bad_base_pose_is_refused_with_the_field_named(ros_context):
    with pytest.raises(ValueError, match="base_xyz_m"):
        SimNode(context=ros_context, parameter_overrides=[Parameter("base_xyz_m", value=[0.0, 1.0])])


@pytest.mark.parametrize("topic", ["tip_pose", "robot_state"])
def test_cli_echo_hears_a_best_effort_sim_node(ros_context, topic):
    """`python -m ctr_sim.driver.cli echo tip_pose` (or robot_state) matches sim_node's state_qos:=sensor_data (best effort)."""
    sim, client, executor = _graph(ros_context, state_qos="sensor_data")
    proc = subprocess.Popen([sys.executable, "-m", "ctr_sim.driver.cli", "--wait-s", "60", "echo", topic, "--count", "2"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=ros_env(ros_context.test_domain_id))
    try:
        spin_until(executor, lambda: proc.poll() is not None, 90.0)  # sim_node serves until the echo has its messages
        assert proc.poll() == 0, proc.stderr.read()
        out = proc.stdout.read()
        assert out.count("---") == 2 and "ctr_base" in out and "orientation" in out
    finally:
        if proc.poll() is None:
            proc.kill()
        executor.shutdown()
        client.destroy_node()
        sim.destroy_node()
