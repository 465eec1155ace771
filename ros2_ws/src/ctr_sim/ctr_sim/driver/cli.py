"""The robot-side commands of the ``ros2`` stand-in where ROS 2 comes from wheels (no ros2cli).

``ctr`` (ctr_policy, on PATH after ``source scripts/env.sh``) has all of these and the policy side;
``python -m ctr_sim.driver.cli`` is the same robot side for an install of ctr_sim alone:

    python -m ctr_sim.driver.cli pub-delta --rotation 0.05,0,0 --extension 0.001,0,0 [--times N --rate-hz R]
    python -m ctr_sim.driver.cli echo joint_states|tip_pose|robot_state|backbone [--count N]
    python -m ctr_sim.driver.cli reset [--randomize]
    python -m ctr_sim.driver.cli set-joints --rotation=0,0,0 --extension=-0.05,-0.03,-0.01
    python -m ctr_sim.driver.cli sample-goal
    python -m ctr_sim.driver.cli param-set sim_node rate_hz 1000

Values: rotations in rad, extensions in m, innermost tube first; write a list that starts with a
minus sign as --extension=-0.05,... (argparse would take it for an option). Uses ROS_DOMAIN_ID from the
environment (``source scripts/env.sh`` sets one); discovery stays on this machine.
"""

from __future__ import annotations

import argparse
import sys
import time

import rclpy
import yaml
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


ROS_ARGS: list[str] = []  # what followed --ros-args on the command line (remaps, __ns:=/robot1), for rclpy.init


def split_ros_args(argv: list[str]) -> tuple[list[str], list[str]]:
    """``argv`` before ``--ros-args`` and rclpy's argument list for the rest (``[]`` without it).

    ``ctr goal 0.02 0 0.12 --ros-args -r __ns:=/robot1`` talks to the robot in /robot1, as
    ``ros2 action send_goal ... --ros-args -r __ns:=/robot1`` would.
    """
    if "--ros-args" not in argv:
        return list(argv), []
    i = argv.index("--ros-args")
    return list(argv[:i]), ["ctr", *argv[i:]]


def message_type(type_name: str):
    """The Python class of ``pkg/msg/Type`` (as the graph names types); ValueError naming it when it does not import."""
    import importlib

    parts = type_name.split("/")
    if len(parts) != 3:
        raise ValueError(f"type: expected pkg/msg/Type, got {type_name!r}")
    try:
        return getattr(importlib.import_module(f"{parts[0]}.{parts[1]}"), parts[2])
    except (ImportError, AttributeError) as exc:
        raise ValueError(f"type: {type_name} does not import here ({exc})") from exc


def _floats(text: str) -> list[float]:
    return [float(v) for v in text.split(",") if v.strip()] if text else []


def _wait(node: Node, predicate, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not predicate():
        rclpy.spin_once(node, timeout_sec=0.05)
    return predicate()


def _to_plain(value):
    """A message as nested dicts and lists (rosidl_runtime_py is not available as a wheel)."""
    if hasattr(value, "get_fields_and_field_types"):
        return {name: _to_plain(getattr(value, name)) for name in value.get_fields_and_field_types()}
    if isinstance(value, (list, tuple)) or type(value).__name__ == "ndarray" or type(value).__name__ == "array":
        return [_to_plain(v) for v in value]
    return value.item() if hasattr(value, "item") else value


def _print(msg) -> None:
    print(yaml.safe_dump(_to_plain(msg), sort_keys=False, default_flow_style=None).rstrip())
    print("---", flush=True)


def _pub_delta(node: Node, args) -> int:
    from ctr_interfaces.msg import JointDelta

    pub = node.create_publisher(JointDelta, "joint_delta", 10)
    if not _wait(node, lambda: pub.get_subscription_count() > 0, args.wait_s):
        print("no subscriber on joint_delta (is sim_node running on this ROS_DOMAIN_ID?)", file=sys.stderr)
        return 1
    for i in range(args.times):
        msg = JointDelta(rotation_delta_rad=_floats(args.rotation), extension_delta_m=_floats(args.extension))
        msg.header.stamp = node.get_clock().now().to_msg()
        pub.publish(msg)
        if i + 1 < args.times:
            time.sleep(1.0 / args.rate_hz)
    _wait(node, lambda: False, 0.2)  # let the reliable writer deliver before the process exits
    print(f"published {args.times} JointDelta on joint_delta")
    return 0


def _echo(node: Node, args) -> int:
    """Any topic (ros2 topic echo): its type from the graph, QoS that matches its publishers."""
    received = []
    name = node.resolve_topic_name(args.topic)
    types: dict = {}
    _wait(node, lambda: types.update(node.get_topic_names_and_types()) or name in types, args.wait_s)
    if name not in types:
        print(f"topic {name} not on the graph within {args.wait_s:g} s (ctr topic-list shows what is)", file=sys.stderr)
        return 1
    try:
        msg_class = message_type(types[name][0])
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    # Best effort matches reliable and best-effort publishers (a reliable subscriber hears nothing from a
    # best-effort one); transient local where a publisher latches (backbone, markers, /tf_static, current_goal).
    latched = any(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in node.get_publishers_info_by_topic(name))
    if latched:
        qos = QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    else:
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)

    def on_msg(msg):
        received.append(msg)
        _print(msg)

    node.create_subscription(msg_class, name, on_msg, qos)
    ok = _wait(node, lambda: len(received) >= args.count, args.wait_s)
    return 0 if ok else 1


def _call(node: Node, srv_type, name: str, request, wait_s: float) -> int:
    client = node.create_client(srv_type, name)
    if not client.wait_for_service(timeout_sec=wait_s):
        print(f"service {name} not available", file=sys.stderr)
        return 1
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=wait_s)
    if not future.done():
        print(f"service {name} did not answer", file=sys.stderr)
        return 1
    result = future.result()
    _print(result)
    if hasattr(result, "results"):  # SetParameters
        return 0 if all(r.successful for r in result.results) else 1
    return 0 if getattr(result, "success", True) else 1


def _reset(node: Node, args) -> int:
    from ctr_interfaces.srv import ResetRobot

    return _call(node, ResetRobot, "reset_robot", ResetRobot.Request(randomize=args.randomize), args.wait_s)


def _set_joints(node: Node, args) -> int:
    from ctr_interfaces.srv import SetJoints

    request = SetJoints.Request(rotation_rad=_floats(args.rotation), extension_m=_floats(args.extension))
    return _call(node, SetJoints, "set_joints", request, args.wait_s)


def _sample_goal(node: Node, args) -> int:
    from ctr_interfaces.srv import SampleGoal

    return _call(node, SampleGoal, "sample_goal", SampleGoal.Request(), args.wait_s)


def _param_set(node: Node, args) -> int:
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import Parameter

    value = yaml.safe_load(args.value)
    request = SetParameters.Request(parameters=[Parameter(args.name, value=value).to_parameter_msg()])
    return _call(node, SetParameters, f"/{args.node.lstrip('/')}/set_parameters", request, args.wait_s)


def _run(handler):
    """``handler(node, args)`` on a node of its own (rclpy set up and shut down around it)."""
    def run(args) -> int:
        from ctr_sim.ros_common.dds_defaults import apply_dds_defaults

        apply_dds_defaults()
        rclpy.init(args=ROS_ARGS or None)
        node = Node("ctr_cli")
        try:
            return handler(node, args)
        except (KeyboardInterrupt, ExternalShutdownException):
            return 130
        finally:
            node.destroy_node()
            rclpy.try_shutdown()
    return run


def add_sim_commands(sub, skip: tuple[str, ...] = ()) -> None:
    """Register the robot-side commands on an argparse ``sub``-parsers object (``ctr`` registers them
    too, so each command has one implementation). Each sets ``func(args)``; ``--wait-s`` is theirs."""
    def parser(name: str, help_text: str):
        p = sub.add_parser(name, help=help_text)
        p.add_argument("--wait-s", type=float, default=10.0, help="how long to wait for the graph (s)")
        return p

    p = parser("pub-delta", "publish JointDelta on joint_delta (ros2 topic pub)")
    p.add_argument("--rotation", default="", help="rotation increments (rad), comma-separated; empty = none")
    p.add_argument("--extension", default="", help="extension increments (m), comma-separated; empty = none")
    p.add_argument("--times", type=int, default=1, help="publish this many times")
    p.add_argument("--rate-hz", type=float, default=10.0, help="publication rate with --times (Hz)")
    p.set_defaults(func=_run(_pub_delta))
    p = parser("echo", "print messages of any topic (ros2 topic echo): joint_states, tip_pose, goal_markers, /tf, /diagnostics, ...")
    p.add_argument("topic", help="topic name, relative to the namespace (--ros-args -r __ns:=/robot1) or absolute")
    p.add_argument("-n", "--count", type=int, default=1, help="stop after this many messages")
    p.set_defaults(func=_run(_echo))
    p = parser("reset", "call reset_robot (ros2 service call)")
    p.add_argument("--randomize", action="store_true", help="random feasible joints instead of the initial ones")
    p.set_defaults(func=_run(_reset))
    p = parser("set-joints", "call set_joints (ros2 service call)")
    p.add_argument("--rotation", required=True, help="rotations (rad), comma-separated")
    p.add_argument("--extension", required=True, help="extensions (m), comma-separated")
    p.set_defaults(func=_run(_set_joints))
    if "sample-goal" not in skip:
        parser("sample-goal", "call sample_goal (ros2 service call)").set_defaults(func=_run(_sample_goal))
    p = parser("param-set", "set a parameter of a node (ros2 param set)")
    p.add_argument("node")
    p.add_argument("name")
    p.add_argument("value", help="YAML value: 1000, 0.5, clip, [0.1, 0.2]")
    p.set_defaults(func=_run(_param_set))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ctr_sim.driver.cli", description=__doc__.splitlines()[0])
    parser.add_argument("--wait-s", type=float, default=None, dest="global_wait_s", help="how long to wait for the graph (s)")
    add_sim_commands(parser.add_subparsers(dest="command", required=True))
    argv, ROS_ARGS[:] = split_ros_args(sys.argv[1:] if argv is None else list(argv))
    args = parser.parse_args(argv)
    if args.global_wait_s is not None:  # `python -m ctr_sim.driver.cli --wait-s 60 echo ...` as before
        args.wait_s = args.global_wait_s
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
