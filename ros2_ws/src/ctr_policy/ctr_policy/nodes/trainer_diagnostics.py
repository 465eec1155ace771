"""trainer_node's status on ``/diagnostics`` (:mod:`ctr_sim.ros_common.diagnostics`): training through the graph at a glance.

Values: ``commands_per_s`` (joint_delta sent in the last second: the training's step rate),
``states_per_s`` (joint_states received), ``goals`` (episodes started: goals on trainer/goal),
``commands``, ``state_problem`` (the last malformed state), ``tubes``, ``step_preset``. WARN when
commands went out in the last second but no state came back (a stale or missing driver), or a
state was malformed.
"""

from __future__ import annotations

from ctr_sim.ros_common.diagnostics import OK, WARN, NodeDiagnostics, RateMeter


def trainer_diagnostics(node) -> NodeDiagnostics:
    """A :class:`NodeDiagnostics` for a :class:`ctr_policy.nodes.trainer_node.TrainerNode`."""
    commands, states = RateMeter(), RateMeter()

    def collect():
        commands.count, states.count = node.published["/joint_delta"], node.received["/joint_states"]
        command_rate, state_rate = commands.rate_hz(), states.rate_hz()
        problem = getattr(node, "_state_problem", "")
        problems = []
        if command_rate > 0 and state_rate == 0:
            problems.append("commands sent but no joint_states received in the last second (is the driver running?)")
        if problem:
            problems.append(f"last state ignored: {problem}")
        values = {"commands_per_s": command_rate, "states_per_s": state_rate, "goals": node.published["/trainer/goal"],
                  "commands": node.published["/joint_delta"], "state_problem": problem,
                  "tubes": node.get_parameter("tubes").value, "step_preset": node.get_parameter("step_preset").value}
        return (WARN, "; ".join(problems), values) if problems else (OK, "ok", values)

    return NodeDiagnostics(node, collect)
