"""sim_node with ``model:=cosserat``: the published tip is the Cosserat tip, warm-started step to
step; a tube file without mechanics is refused at start-up naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from nav_msgs.msg import Path as PathMsg
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile

from ctr_sim.core import kinematics
from ctr_sim.core.cosserat import CosseratModel
from ctr_sim.ros_common.ros_conversions import joints_from_joint_state
from ctr_sim.driver.sim_node import SimNode
from ctr_sim.testing import spin_until

from test_sim_node import Harness  # the same harness as the dominant-stiffness tests


@pytest.fixture
def cosserat_harness(ros_context):
    h = Harness(ros_context, tubes="paper3", model="cosserat")
    yield h
    h.close()


def _tip(msg):
    return np.array([msg.pose.position.x, msg.pose.position.y, msg.pose.position.z])


def test_the_published_tip_is_the_cosserat_tip_and_follows_commands(cosserat_harness):
    h = cosserat_harness
    model = CosseratModel(kinematics.paper_tubes(3))
    for _ in range(5):
        h.send(rotation=[math.radians(4.0), -math.radians(3.0), math.radians(2.0)], extension=[0.001, 0.0005, 0.0])
    assert spin_until(h.executor, lambda: h.joint_states and h.tips and h.sim.commands_applied == 5)
    rotation, extension = joints_from_joint_state(h.joint_states[-1], 3)
    expected = model.tip_positions(rotation, extension)
    np.testing.assert_allclose(_tip(h.tips[-1]), expected, atol=1e-9)
    dominant = kinematics.tip_positions(kinematics.paper_tubes(3), rotation, extension)
    assert np.linalg.norm(expected - dominant) > 1e-4  # a different robot than the training model


def test_cosserat_backbone_ends_at_the_tip(cosserat_harness):
    paths = []
    cosserat_harness.client.create_subscription(PathMsg, "backbone", paths.append, QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
    assert spin_until(cosserat_harness.executor, lambda: paths)
    last = paths[-1].poses[-1].pose.position
    np.testing.assert_allclose([last.x, last.y, last.z], cosserat_harness.sim.tip_m, atol=1e-9)


def test_cosserat_needs_mechanics(ros_context, tmp_path):
    path = tmp_path / "tubes.yaml"
    path.write_text("tubes:\n  - {length_m: 0.15, curvature_per_m: 16.0}\n  - {length_m: 0.07, curvature_per_m: 4.0}\n")
    with pytest.raises(ValueError, match=r"model: tubes\[0\].*cosserat model needs"):
        SimNode(context=ros_context, parameter_overrides=[Parameter("tubes", value=str(path)), Parameter("model", value="cosserat")])
    with pytest.raises(ValueError, match="model"):
        SimNode(context=ros_context, parameter_overrides=[Parameter("model", value="rigid")])
