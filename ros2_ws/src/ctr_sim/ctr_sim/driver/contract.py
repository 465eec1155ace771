"""The robot driver contract, written down once: what any driver of a concentric tube robot offers
on the ROS graph (sim_node does; a hardware driver must) and what the controllers rely on.

Every name is relative to the robot's namespace (``/robot1/joint_states``); frames carry the
driver's ``frame_prefix``. Units are SI: rotations in rad, wrapped to (-pi, pi]; extensions in m,
feasible per Eqs. 4-5 (-L_i <= beta_i <= 0, bases and tips ordered); positions in m in frame
``<prefix>ctr_base``; index/joint 1 is the innermost tube.

The training task's ``sample_goal`` and ``reset_robot`` are not part of it (:mod:`ctr_sim.task`:
task_node serves them beside any driver). :func:`driver_problems` checks a running driver against
:data:`DRIVER_CONTRACT` on the live graph.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Endpoint:
    """One topic or service of the contract, seen from the driver."""

    name: str  # relative to the robot's namespace ("/diagnostics": absolute)
    role: str  # "publishes", "subscribes" or "serves"
    type: str  # ROS type, e.g. "sensor_msgs/msg/JointState"
    required: bool  # False: optional (a driver may leave it out; the named clients then cannot use it)
    qos: str
    meaning: str  # units and behaviour


DRIVER_CONTRACT: tuple[Endpoint, ...] = (
    Endpoint("joint_states", "publishes", "sensor_msgs/msg/JointState", True,
             "reliable, keep-last 10 (best effort allowed: state_qos)",
             "position of tube_<i>_rotation (rad) and tube_<i>_extension (m); after every applied command, "
             "and at a steady rate without commands; never latched"),
    Endpoint("tip_pose", "publishes", "geometry_msgs/msg/PoseStamped", True, "as joint_states",
             "the tip (m) in <prefix>ctr_base, with the joints' stamp; the measured tip on hardware"),
    Endpoint("robot_state", "publishes", "ctr_interfaces/msg/RobotState", False, "as joint_states",
             "joints and tip in one message under one stamp (policy_node state_topic:=robot_state)"),
    Endpoint("joint_delta", "subscribes", "ctr_interfaces/msg/JointDelta", True, "reliable, keep-last 10",
             "one increment per tube (rad, m), applied once on receipt: over the per-step limits clipped or "
             "rejected, non-finite or wrong-sized rejected naming the field, stamps older than the command "
             "timeout dropped; the new state published at once"),
    Endpoint("joint_commands", "subscribes", "sensor_msgs/msg/JointState", False, "reliable, keep-last 10",
             "absolute position targets by joint name (topic_based_ros2_control), each taken as the "
             "increment towards it, with joint_delta's checks"),
    Endpoint("set_joints", "serves", "ctr_interfaces/srv/SetJoints", True, "requests queued, a burst answered",
             "absolute move; answers success, a message naming the field on refusal, the joints applied and the tip"),
    Endpoint("/diagnostics", "publishes", "diagnostic_msgs/msg/DiagnosticArray", False, "default",
             "1 Hz: state rate, commands applied / rejected / stale, the last problem"),
)

# Parameters a driver may declare (optional: without them the named check is skipped), (name, type, meaning).
DRIVER_PARAMETERS: tuple[tuple[str, str, str], ...] = (
    ("tubes", "string", "the robot's tube set (a preset name or a tube file): policy_node compares its geometry with its "
     "own and refuses a robot with other tubes (ctr_policy.nodes.driver_tubes)"),
)

FAILURE_BEHAVIOUR: tuple[str, ...] = (
    "the robot moves only on a command (joint_delta, joint_commands, set_joints): a silent controller leaves it still",
    "a refused command changes nothing and is logged with the field it broke; the driver keeps running",
    "joints reported are always feasible (Eqs. 4-5) and rotations wrapped to (-pi, pi]",
    "a second driver of the same namespace or state topics is reported as an error",
)


def driver_problems(node, driver_name: str, namespace: str = "/", required_only: bool = False) -> list[str]:
    """What the running node ``driver_name`` in ``namespace`` lacks of :data:`DRIVER_CONTRACT`, as
    seen by ``node`` (an rclpy Node on the same graph): one line per missing or mistyped endpoint,
    empty when the driver keeps the contract. Optional endpoints count unless ``required_only``."""
    if (driver_name, namespace) not in node.get_node_names_and_namespaces():
        return [f"no node {namespace.rstrip('/')}/{driver_name} on the graph"]
    offered = {
        "publishes": dict(node.get_publisher_names_and_types_by_node(driver_name, namespace)),
        "subscribes": dict(node.get_subscriber_names_and_types_by_node(driver_name, namespace)),
        "serves": dict(node.get_service_names_and_types_by_node(driver_name, namespace)),
    }
    problems = []
    for endpoint in DRIVER_CONTRACT:
        if required_only and not endpoint.required:
            continue
        full = endpoint.name if endpoint.name.startswith("/") else f"{namespace.rstrip('/')}/{endpoint.name}"
        types = offered[endpoint.role].get(full)
        if types is None:
            missing = {"publishes": "not published", "subscribes": "not subscribed", "serves": "not served"}[endpoint.role]
            problems.append(f"{full}: {missing} ({endpoint.type}{'' if endpoint.required else ', optional'})")
        elif endpoint.type not in types:
            problems.append(f"{full}: type {', '.join(types)}, the contract says {endpoint.type}")
    return problems
