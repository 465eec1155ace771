"""The Python work of one control cycle of sim_node and policy_node, in one process, without DDS.

Both nodes are built in-process and their callbacks are called directly, in the order the
closed loop calls them: policy_node's ``_on_joint_states`` and ``_on_tip_pose`` (which computes
and publishes a command) on sim_node's state messages (``--state-topic robot_state``: its
``_on_robot_state`` on the one RobotState message), then sim_node's ``_on_joint_delta`` on that
command (which applies it and publishes the new state), with policy_node's rate schedule
cleared before each cycle. The figure is the time of each half per
cycle; what it leaves out is rclpy's executor and DDS (take, deserialise, wake-up), which
``bench_control_loop.py`` measures together with this between processes.

    source scripts/env.sh && python benchmarks/bench_node_callbacks.py --tubes paper3 --cycles 5000
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper3")
    parser.add_argument("--cycles", type=int, default=5000, help="control cycles per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats; the median is printed")
    parser.add_argument("--state-topic", choices=("joint_states", "robot_state"), default="joint_states",
                        help="policy_node's state_topic: its two state callbacks, or the one of robot_state")
    args = parser.parse_args()
    os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 100 + 1))

    import rclpy
    from rclpy.parameter import Parameter

    from ctr_policy.nodes.policy_node import PolicyNode
    from ctr_sim.driver.sim_node import SimNode

    rclpy.init()
    params = [Parameter("tubes", value=args.tubes)]
    sim = SimNode(parameter_overrides=params + [Parameter("rate_hz", value=1.0)])
    policy = PolicyNode(parameter_overrides=params + [
        Parameter("control_rate_hz", value=2000.0), Parameter("goal_tolerance_m", value=1e-9),
        Parameter("goal_timeout_s", value=3600.0), Parameter("state_topic", value=args.state_topic)])
    commands = []
    publish = policy.command_output._pub.publish

    def capture(msg):  # the command goes out on DDS as usual and is kept for sim_node's callback
        publish(msg)
        commands.append(msg)

    policy.command_output._pub.publish = capture
    try:
        from geometry_msgs.msg import Point

        goal = sim.tip_m + [0.0, 0.0, -0.01]
        from std_msgs.msg import Header

        policy._on_goal_point(Point(x=float(goal[0]), y=float(goal[1]), z=float(goal[2])), Header(frame_id="ctr_base"), "goal")
        if policy.task is None:
            print(f"bench_node_callbacks: goal refused: {policy.last_refusal}", file=sys.stderr)
            return 1
        policy_us, sim_us = [], []
        one_message = args.state_topic == "robot_state"
        for _ in range(args.repeats):
            t_policy = t_sim = 0.0
            for _ in range(args.cycles):
                policy._schedule.restart()  # no pacing: the cycle runs as fast as the callbacks allow
                t0 = time.perf_counter()
                if one_message:
                    policy._on_robot_state(sim._robot_state_msg)
                else:
                    policy._on_joint_states(sim._joint_msg)
                    policy._on_tip_pose(sim._tip_msg)
                t1 = time.perf_counter()
                if not commands:
                    print(f"bench_node_callbacks: policy_node sent no command ({policy.commands_sent} sent, gate {policy.gate.ready(time.monotonic())})", file=sys.stderr)
                    return 1
                sim._on_joint_delta(commands.pop())
                t2 = time.perf_counter()
                t_policy += t1 - t0
                t_sim += t2 - t1
            policy_us.append(t_policy / args.cycles * 1e6)
            sim_us.append(t_sim / args.cycles * 1e6)
    finally:
        policy.destroy_node()
        sim.destroy_node()
        rclpy.shutdown()
    p, s = statistics.median(policy_us), statistics.median(sim_us)
    print(f"one control cycle ({args.tubes}, {args.cycles} cycles x {args.repeats}, median of repeats), load average {os.getloadavg()[0]:.2f}:")
    print(f"  policy_node: {'robot_state callback' if one_message else 'joint_states + tip_pose callbacks'} with the command: {p:.1f} us")
    print(f"  sim_node: joint_delta callback with the new state: {s:.1f} us")
    print(f"  both: {p + s:.1f} us per cycle")
    return 0


if __name__ == "__main__":
    sys.exit(main())
