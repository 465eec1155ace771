"""sim_node's status on ``/diagnostics`` (:mod:`ctr_sim.ros_common.diagnostics`): rates, command counters, problems.

Values: ``state_rate_hz`` (states published per second: at least ``rate_hz`` while the clock runs,
more while commands arrive faster), ``rate_hz`` (the target), ``commands_per_s``, the counters
``commands_applied`` / ``commands_rejected`` / ``commands_stale``, ``last_problem``, ``tubes``,
``base_frame``. WARN when commands were rejected or dropped as stale in the last second (a refusal
storm), when fewer than 80 % of ``rate_hz`` states went out (a missed rate), or when the clock stalls.
"""

from __future__ import annotations

from ctr_sim.ros_common.diagnostics import OK, WARN, CounterDelta, NodeDiagnostics, RateMeter

MISSED_RATE_FRACTION = 0.8


def sim_diagnostics(node) -> NodeDiagnostics:
    """A :class:`NodeDiagnostics` for a :class:`ctr_sim.driver.sim_node.SimNode`."""
    states, commands, grown = RateMeter(), RateMeter(), CounterDelta()

    def collect():
        states.count, commands.count = node.states_published, node.commands_applied
        state_rate, command_rate = states.rate_hz(), commands.rate_hz()
        target = float(node.get_parameter("rate_hz").value)
        rejected = grown("rejected", node.commands_rejected)
        stale = grown("stale", node.commands_stale)
        problems = []
        if rejected or stale:
            problems.append(f"{rejected} commands rejected, {stale} stale in the last second: {node.last_problem}")
        if getattr(node, "clock_stalled", False):
            problems.append("use_sim_time is on and the clock stands still")
        elif states.periods > 1 and state_rate < MISSED_RATE_FRACTION * target:  # (the first window holds the start-up)
            problems.append(f"state rate {state_rate:.1f} Hz below rate_hz {target:g} Hz")
        values = {"state_rate_hz": state_rate, "rate_hz": target, "commands_per_s": command_rate,
                  "commands_applied": node.commands_applied, "commands_rejected": node.commands_rejected,
                  "commands_stale": node.commands_stale, "last_problem": node.last_problem,
                  "tubes": node.get_parameter("tubes").value, "base_frame": node.base_frame}
        return (WARN, "; ".join(problems), values) if problems else (OK, "ok", values)

    return NodeDiagnostics(node, collect, hardware_id=node.base_frame)
