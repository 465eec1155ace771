"""policy_node's status on ``/diagnostics`` (:mod:`ctr_sim.ros_common.diagnostics`).

Values: ``controller``, ``policy_file``, ``command_interface``, ``control_rate_hz`` (the cap) and
``commands_per_s`` (achieved in the last second), ``task`` (idle / reach / path), ``state_age_s``
and ``state_timeout_s``, ``refusals`` (total and in the last second), ``last_refusal``,
``states_ignored``, ``last_outcome``, ``base_frame``, ``goals_transformed`` (goals that came in
another frame). WARN when the state is stale (no robot state within ``state_timeout_s``), when
goals were refused in the last second, or when a goal is active and fewer than half of
``control_rate_hz`` commands went out (a missed rate; the loop waits for the robot's answer, so a
slow robot shows here too).
"""

from __future__ import annotations

import math
import time

from ctr_sim.ros_common.diagnostics import OK, WARN, CounterDelta, NodeDiagnostics, RateMeter

MISSED_RATE_FRACTION = 0.5


def policy_diagnostics(node, policy_file: str) -> NodeDiagnostics:
    """A :class:`NodeDiagnostics` for a :class:`ctr_policy.nodes.policy_node.PolicyNode`."""
    commands, grown = RateMeter(), CounterDelta()
    was_active = [False]

    def collect():
        commands.count = node.commands_sent
        rate = commands.rate_hz()
        target = float(node.get_parameter("control_rate_hz").value)
        age = node.gate.state_age_s(time.monotonic())
        refused = grown("refusals", node.refusals)
        active = node.task is not None
        problems = []
        if not math.isfinite(age) or age > node.gate.state_timeout_s:
            problems.append("no robot state yet" if not math.isfinite(age) else f"state stale: {age:.2f} s old")
        if refused:
            problems.append(f"{refused} goals refused in the last second: {node.last_refusal}")
        if active and was_active[0] and rate < MISSED_RATE_FRACTION * target:
            problems.append(f"{rate:.1f} commands/s while driving, control_rate_hz {target:g}")
        was_active[0] = active
        values = {"controller": node.get_parameter("controller").value, "policy_file": policy_file,
                  "command_interface": node.command_output.interface, "control_rate_hz": target, "commands_per_s": rate,
                  "task": node.task.kind if active else "idle", "state_age_s": age, "state_timeout_s": node.gate.state_timeout_s,
                  "refusals": node.refusals, "last_refusal": node.last_refusal, "states_ignored": node.states_ignored,
                  "last_outcome": node.last_outcome, "base_frame": node.goal_frames.base_frame,
                  "goals_transformed": node.goal_frames.transformed}
        return (WARN, "; ".join(problems), values) if problems else (OK, "ok", values)

    return NodeDiagnostics(node, collect, hardware_id=node.goal_frames.base_frame)
