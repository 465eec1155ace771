"""``ctr``: what the missing ``ros2`` command would do for this system, from Python wheels.

Subcommands (``ctr <subcommand> --help`` for options)::

    ctr goal X Y Z            reach_goal action: send a goal (m, frame ctr_base), print feedback and result
    ctr follow circle         follow_path action with a paper trajectory (circle|square|triangle)
    ctr sample-goal           sim_node's sample_goal service: a reachable goal (optionally reach it)
    ctr echo joint_states     print N messages of joint_states, tip_pose, robot_state or backbone (-n N)
    ctr pub-delta / reset / set-joints / param-set   robot side (ctr_sim.driver.cli): a JointDelta, sim_node's services, a parameter
    ctr goal-pose X Y Z       publish a PoseStamped on goal_pose (RViz's 2D Goal Pose) and wait until the tip is there
    ctr clicked-point X Y Z   the same on clicked_point (RViz's Publish Point); both say why policy_node refused a goal
    ctr topic-list / node-list / param-list NODE / param-get NODE NAME   what ros2 topic/node/param list/get print
    ctr tf ctr_base ctr_tip   print the transform between two frames from /tf and /tf_static (tf2_echo)
    ctr bag-info PATH         summary of an MCAP bag (what ``ros2 bag info`` prints)
    ctr bag reindex PATH      repair a bag cut off by kill -9 (what ``ros2 bag reindex`` does)

Every subcommand takes ``--ros-args ...`` at the end, passed to rclpy as ``ros2`` does: ``ctr goal 0.02 0
0.12 --frame world --ros-args -r __ns:=/robot1`` sends the goal to the robot in /robot1.
Full-ROS equivalents are listed in docs/ros_graph.md. Every subcommand keeps DDS discovery on
this machine (``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` unless set) and uses ``ROS_DOMAIN_ID``.
The client side of every subcommand is :class:`ctr_policy.nodes.graph_client.GraphClient` (also the demo's,
the benchmarks' and the tests').
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from ctr_policy.nodes.graph_client import GraphClient


# --- subcommands -------------------------------------------------------------------------------
def _print_reach_feedback(fb) -> None:
    print(f"  feedback: error {fb.error_m * 1e3:8.3f} mm  tip ({fb.tip.x * 1e3:7.2f}, {fb.tip.y * 1e3:7.2f}, "
          f"{fb.tip.z * 1e3:7.2f}) mm  steps {fb.steps}", flush=True)


def cmd_goal(args) -> int:
    xyz = np.asarray([args.x, args.y, args.z], dtype=float) * (1e-3 if args.mm else 1.0)
    client = GraphClient()
    try:
        last = [0.0]

        def feedback(fb):
            now = time.monotonic()
            if args.verbose or now - last[0] >= 0.25:
                last[0] = now
                _print_reach_feedback(fb)

        status, result = client.reach(xyz, args.frame, args.tolerance_mm * 1e-3, args.timeout_s, feedback)
    except TimeoutError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        client.close()
    if result is None:
        print(f"goal {status}")
        return 1
    print(f"result: {status}, success {result.success}, final error {result.final_error_m * 1e3:.3f} mm, "
          f"{result.steps} commands: {result.message}")
    return 0 if result.success else 1


def cmd_follow(args) -> int:
    from ctr_policy.control.trajectories import plot_tracking, waypoints_from_args

    try:
        points = waypoints_from_args(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    client = GraphClient()
    try:
        def feedback(fb):
            if args.verbose:
                print(f"  waypoint {fb.waypoint_index:4d}: error {fb.error_m * 1e3:7.3f} mm", flush=True)

        status, result = client.follow(points, args.tolerance_mm * 1e-3, args.timeout_s, feedback)
    except TimeoutError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        client.close()
    if result is None:
        print(f"path {status}")
        return 1
    print(f"result: {status}: {result.message}")
    print(f"{args.shape}: mean {result.mean_error_m * 1e3:.3f} mm, std {result.std_error_m * 1e3:.3f} mm, "
          f"max {result.max_error_m * 1e3:.3f} mm over {len(result.followed_tips)} waypoints")
    if args.plot:
        followed = np.array([[p.x, p.y, p.z] for p in result.followed_tips]).reshape(-1, 3)
        print(f"plot: {plot_tracking(points, followed, args.plot, f'{args.shape} ({args.tubes})')}")
    return 0 if status == "succeeded" or len(result.followed_tips) == len(points) else 1


def cmd_sample_goal(args) -> int:
    client = GraphClient()
    try:
        response = client.sample_goal()
        p = response.goal.point
        print(f"sampled goal: ({p.x:.6f}, {p.y:.6f}, {p.z:.6f}) m  [{response.message}]")
        if not args.reach:
            return 0
        status, result = client.reach((p.x, p.y, p.z), response.goal.header.frame_id, args.tolerance_mm * 1e-3, 0.0, _print_reach_feedback)
    except TimeoutError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    finally:
        client.close()
    print(f"result: {status}, final error {result.final_error_m * 1e3:.3f} mm: {result.message}")
    return 0 if result.success else 1


def cmd_goal_pose(args) -> int:
    """Publish one goal_pose / clicked_point (``ros2 topic pub --once``), then watch the tip reach it.

    The goal may be in any frame policy_node can transform (``--frame world``); the tip is compared
    with what policy_node took as its goal (``current_goal``, in the robot's base frame). A refusal
    is read from policy_node's status on /diagnostics and printed with its reason.
    """
    from diagnostic_msgs.msg import DiagnosticArray
    from geometry_msgs.msg import PointStamped, PoseStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, qos_profile_sensor_data

    from ctr_sim.ros_common.ros_conversions import stamp_to_s

    topic = getattr(args, "topic", "goal_pose")
    xyz = np.asarray([args.x, args.y, args.z], dtype=float)
    client = GraphClient("ctr_goal_pose")
    outcome = "not reached"
    try:
        node = client.node
        msg_type = PoseStamped if topic == "goal_pose" else PointStamped
        pub = node.create_publisher(msg_type, topic, QoSProfile(depth=10))
        if not client.spin_until(lambda: pub.get_subscription_count() > 0, args.timeout_s):
            print(f"error: nobody subscribes to {node.resolve_topic_name(topic)!r} (is policy_node running?)", file=sys.stderr)
            return 1
        tips, goals, statuses = [], [], []
        node.create_subscription(PoseStamped, "tip_pose", tips.append, qos_profile_sensor_data)
        node.create_subscription(PointStamped, "current_goal", goals.append, QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        policy_name = node.get_namespace().rstrip("/") + "/policy_node"
        node.create_subscription(DiagnosticArray, "/diagnostics",
                                 lambda m: statuses.extend(st for st in m.status if st.name == policy_name), QoSProfile(depth=10))
        client.spin_until(lambda: statuses, 2.5)  # the refusal count before this goal (1 Hz)
        refusals_before = _status_value(statuses[-1], "refusals") if statuses else None
        msg = msg_type()
        msg.header.frame_id = args.frame
        msg.header.stamp = node.get_clock().now().to_msg()
        sent_s = stamp_to_s(msg.header.stamp)
        target = msg.pose.position if topic == "goal_pose" else msg.point
        target.x, target.y, target.z = (float(v) for v in xyz)
        if topic == "goal_pose":
            msg.pose.orientation.w = 1.0
        pub.publish(msg)
        print(f"published {topic} ({xyz[0]:.4f}, {xyz[1]:.4f}, {xyz[2]:.4f}) m in {args.frame or '(empty: the base frame)'}", flush=True)

        def taken():  # policy_node's goal in its base frame, once it took this one
            return next((g for g in reversed(goals) if stamp_to_s(g.header.stamp) >= sent_s), None)

        def refusal():
            if refusals_before is None or not statuses or _status_value(statuses[-1], "refusals") <= refusals_before:
                return ""
            return next((kv.value for kv in statuses[-1].values if kv.key == "last_refusal"), "")

        def error_m() -> float:
            goal = taken()
            if not tips or goal is None:
                return math.inf
            p, g = tips[-1].pose.position, goal.point
            return float(math.dist((p.x, p.y, p.z), (g.x, g.y, g.z)))

        done = client.spin_until(lambda: error_m() <= args.tolerance_mm * 1e-3 or refusal(), args.timeout_s)
        if refusal():
            print(f"refused by {policy_name}: {refusal()}", file=sys.stderr)
            return 1
        goal = taken()
        if goal is not None:
            g = goal.point
            print(f"goal in {goal.header.frame_id}: ({g.x:.4f}, {g.y:.4f}, {g.z:.4f}) m")
        outcome = "reached" if done else f"not within {args.tolerance_mm} mm after {args.timeout_s} s"
        print(f"tip error {error_m() * 1e3:.3f} mm: {outcome}")
    finally:
        client.close()
    return 0 if outcome == "reached" else 1


def _status_value(status, key: str) -> int:
    return int(next((kv.value for kv in status.values if kv.key == key), "0"))


GRAPH_SETTLE_S = 1.0  # the graph view must stay the same this long before a list is printed


def _listen_until_graph_settles(client: GraphClient, wait_s: float, settle_s: float = GRAPH_SETTLE_S) -> bool:
    """Spin until discovery shows another node and the node and topic view has not changed for ``settle_s``,
    at most ``wait_s``; True when it settled. Discovery's pace depends on the machine's load, so a fixed
    listening time either wastes seconds on an idle machine or lists nothing on a loaded one."""
    node, own = client.node, client.node.get_fully_qualified_name()
    seen = {"view": None, "since": time.monotonic()}

    def settled() -> bool:
        nodes = frozenset(f"{ns.rstrip('/')}/{n}" for n, ns in node.get_node_names_and_namespaces()) - {own}
        view = (nodes, frozenset((name, tuple(types)) for name, types in node.get_topic_names_and_types()))
        now = time.monotonic()
        if view != seen["view"]:
            seen.update(view=view, since=now)
        return bool(nodes) and now - seen["since"] >= settle_s

    return client.spin_until(settled, wait_s)


def cmd_graph_list(args) -> int:
    """Topic (with types) or node names on the graph (ros2 topic list -t / ros2 node list)."""
    client = GraphClient("ctr_list")
    try:
        _listen_until_graph_settles(client, args.wait_s)
        if args.command == "topic-list":
            for name, types in sorted(client.node.get_topic_names_and_types()):
                print(f"{name} [{', '.join(types)}]")
        else:
            names = {f"{ns.rstrip('/')}/{n}" for n, ns in client.node.get_node_names_and_namespaces()}
            for name in sorted(names - {client.node.get_fully_qualified_name()}):
                print(name)
    finally:
        client.close()
    return 0


def cmd_param(args) -> int:
    """A node's parameter names (ros2 param list) or values (ros2 param get)."""
    from rcl_interfaces.srv import GetParameters, ListParameters
    from rclpy.parameter import parameter_value_to_python

    node_name = "/" + args.node.strip("/")
    client = GraphClient("ctr_param")
    try:
        service, srv_type = ("list_parameters", ListParameters) if args.command == "param-list" else ("get_parameters", GetParameters)
        cli = client.node.create_client(srv_type, f"{node_name}/{service}")
        if not client.spin_until(cli.service_is_ready, args.wait_s):
            print(f"error: node {node_name} offers no {service} service (ctr node-list shows the nodes)", file=sys.stderr)
            return 1
        request = ListParameters.Request() if args.command == "param-list" else GetParameters.Request(names=[args.name])
        future = cli.call_async(request)
        if not client.spin_until(future.done, args.wait_s):
            print(f"error: {node_name}/{service}: no answer", file=sys.stderr)
            return 1
        if args.command == "param-list":
            for name in sorted(future.result().result.names):
                print(name)
            return 0
        values = future.result().values  # empty, or one NOT_SET value, for a name the node does not have
        value = parameter_value_to_python(values[0]) if values else None
        if value is None:
            print(f"error: {node_name} has no parameter {args.name!r}", file=sys.stderr)
            return 1
        print(f"{args.name}: {value!r}")
        return 0
    finally:
        client.close()


def cmd_tf(args) -> int:
    """The transform parent -> child from /tf and /tf_static (one level or a chain through their frames)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile
    from tf2_msgs.msg import TFMessage

    edges: dict = {}

    def on_tf(msg):
        for tr in msg.transforms:
            edges[(tr.header.frame_id, tr.child_frame_id)] = tr

    client = GraphClient("ctr_tf")
    try:
        client.node.create_subscription(TFMessage, "/tf", on_tf, QoSProfile(depth=100))
        client.node.create_subscription(TFMessage, "/tf_static", on_tf, QoSProfile(depth=100, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        found = client.spin_until(lambda: (args.parent, args.child) in edges, args.timeout_s)
    finally:
        client.close()
    if not found:
        known = ", ".join(f"{p} -> {c}" for p, c in sorted(edges)) or "none"
        print(f"error: no transform {args.parent} -> {args.child} within {args.timeout_s} s (heard: {known})", file=sys.stderr)
        return 1
    tr = edges[(args.parent, args.child)]
    t, q = tr.transform.translation, tr.transform.rotation
    print(f"{args.parent} -> {args.child}: translation ({t.x:.6f}, {t.y:.6f}, {t.z:.6f}) m, "
          f"rotation xyzw ({q.x:.6f}, {q.y:.6f}, {q.z:.6f}, {q.w:.6f})")
    return 0


def cmd_bag_info(args) -> int:
    from ctr_policy import bags

    try:
        summary = bags.bag_summary(args.path)
    except (OSError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(bags.format_summary(summary))
    return 0


def cmd_bag_reindex(args) -> int:
    from ctr_policy.bags.reindex import main as reindex_main

    return reindex_main([args.path] + (["--discard-original"] if args.discard_original else []))


def build_parser() -> argparse.ArgumentParser:
    from ctr_policy.control.trajectories import add_shape_arguments

    parser = argparse.ArgumentParser(prog="ctr", description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("goal", help="send a goal through the reach_goal action")
    for axis in "xyz":
        p.add_argument(axis, type=float, help=f"goal {axis} in metres (mm with --mm)")
    p.add_argument("--mm", action="store_true", help="X Y Z are in millimetres")
    p.add_argument("--frame", default="", help="frame_id of the goal (empty: the robot's base frame): any frame with a transform to the robot's base (world, ...)")
    p.add_argument("--tolerance-mm", type=float, default=0.0, help="goal tolerance in mm (0: the node's goal_tolerance_m)")
    p.add_argument("--timeout-s", type=float, default=0.0, help="time limit in s (0: the node's goal_timeout_s)")
    p.add_argument("-v", "--verbose", action="store_true", help="print every feedback message")
    p.set_defaults(func=cmd_goal)

    p = sub.add_parser("follow", help="follow a paper trajectory through the follow_path action")
    add_shape_arguments(p)
    p.add_argument("--tolerance-mm", type=float, default=0.0, help="waypoint tolerance in mm (0: the node's goal_tolerance_m)")
    p.add_argument("--timeout-s", type=float, default=0.0, help="time limit of the whole path in s (0: the node's)")
    p.add_argument("--plot", default="", help="write a PNG of target vs followed path here")
    p.add_argument("-v", "--verbose", action="store_true", help="print the feedback of every waypoint")
    p.set_defaults(func=cmd_follow)

    p = sub.add_parser("sample-goal", help="ask sim_node for a reachable goal (sample_goal service)")
    p.add_argument("--reach", action="store_true", help="then send it through reach_goal")
    p.add_argument("--tolerance-mm", type=float, default=0.0, help="goal tolerance in mm (0: the node's)")
    p.set_defaults(func=cmd_sample_goal)

    from ctr_sim.driver.cli import add_sim_commands

    add_sim_commands(sub, skip=("sample-goal",))  # robot side: pub-delta, echo, reset, set-joints, param-set

    for verb, topic, tool in (("goal-pose", "goal_pose", "2D Goal Pose"), ("clicked-point", "clicked_point", "Publish Point")):
        p = sub.add_parser(verb, help=f"publish a goal on {topic} (RViz's {tool}) and wait for the tip (or the refusal)")
        for axis in "xyz":
            p.add_argument(axis, type=float, help=f"goal {axis} in metres")
        p.add_argument("--frame", default="", help="frame_id (empty: the robot's base frame): any frame with a transform to the robot's base (world, ctr_goal_plane, ...)")
        p.add_argument("--tolerance-mm", type=float, default=1.0, help="success when the tip is this close (mm)")
        p.add_argument("--timeout-s", type=float, default=30.0, help="give up after this long (s)")
        p.set_defaults(func=cmd_goal_pose, topic=topic)

    for verb, text in (("topic-list", "topics and their types (ros2 topic list -t)"), ("node-list", "nodes (ros2 node list)")):
        p = sub.add_parser(verb, help=text)
        p.add_argument("--wait-s", type=float, default=10.0,
                       help=f"the longest to listen to discovery (s); it lists once the graph has not changed for {GRAPH_SETTLE_S:g} s")
        p.set_defaults(func=cmd_graph_list)
    p = sub.add_parser("param-list", help="parameter names of a node (ros2 param list)")
    p.add_argument("node", help="node name, e.g. policy_node or robot1/policy_node")
    p.add_argument("--wait-s", type=float, default=10.0)
    p.set_defaults(func=cmd_param)
    p = sub.add_parser("param-get", help="a parameter's value (ros2 param get)")
    p.add_argument("node", help="node name, e.g. policy_node or robot1/policy_node")
    p.add_argument("name")
    p.add_argument("--wait-s", type=float, default=10.0)
    p.set_defaults(func=cmd_param)

    p = sub.add_parser("tf", help="print a transform from /tf and /tf_static (tf2_echo)")
    p.add_argument("parent", help="parent frame (world, ctr_base)")
    p.add_argument("child", help="child frame (ctr_base, ctr_tip)")
    p.add_argument("--timeout-s", type=float, default=10.0, help="give up after this long (s)")
    p.set_defaults(func=cmd_tf)

    p = sub.add_parser("bag-info", help="summary of an MCAP bag (ros2 bag info)")
    p.add_argument("path", help="bag folder or .mcap file")
    p.set_defaults(func=cmd_bag_info)

    p = sub.add_parser("bag", help="bag tools: 'bag reindex PATH' repairs a bag cut off by kill -9 (ros2 bag reindex)")
    bag_sub = p.add_subparsers(dest="bag_command", required=True)
    p = bag_sub.add_parser("reindex", help="rebuild the summary/index and metadata.yaml of a bag whose writer was killed")
    p.add_argument("path", help="bag folder or .mcap file")
    p.add_argument("--discard-original", action="store_true", help="do not keep a rewritten file as <file>.mcap.orig")
    p.set_defaults(func=cmd_bag_reindex)
    return parser


def main(argv=None) -> int:
    from ctr_sim.ros_common.dds_defaults import apply_dds_defaults

    apply_dds_defaults()
    from ctr_policy.nodes import graph_client
    from ctr_sim.driver import cli as sim_cli

    argv, ros_args = sim_cli.split_ros_args(sys.argv[1:] if argv is None else list(argv))
    graph_client.ROS_ARGS[:] = sim_cli.ROS_ARGS[:] = ros_args
    args = build_parser().parse_args(argv)
    if getattr(args, "tolerance_mm", 0.0) and not (math.isfinite(args.tolerance_mm) and args.tolerance_mm > 0):
        print("error: --tolerance-mm must be a finite number > 0", file=sys.stderr)
        return 2
    return args.func(args)


if __name__ == "__main__":
    sys.exit(main())
