"""One table per node of its parameters: default, description, unit, the rule on values, the descriptor.

Each node (sim_node, policy_node, trainer_node) declares its parameters from a table of
:class:`NodeParameter` with :func:`declare` and checks values (at start-up and on every
``set_parameters``) with :func:`problem`, so the declared descriptor, the ``--help`` text and
the check are one definition. Numeric bounds become rclpy range descriptors
(``FloatingPointRange`` / ``IntegerRange``), which tools like rqt_reconfigure and Foxglove show
and rclpy enforces; the type is checked here (the descriptors are dynamically typed, so a wrong type
gets a message naming the parameter instead of rclpy's nameless "Wrong parameter type"); an open bound (e.g. ``> 0``) is checked here as well, since rclpy's ranges
are closed. ROS-free except :meth:`NodeParameter.descriptor` (rcl_interfaces, imported there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping


def _is_number(value) -> bool:  # bool is an int in Python; False must not pass as 0
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


def at_least_a_hundredth_hz(value) -> str | None:
    """A ``check`` for a timer's rate: from 0.01 Hz (a slower timer's period overflows rclpy's timer;
    3e-159 Hz passed a '> 0' bound, was applied and then raised in create_timer)."""
    return None if value >= 0.01 else f"must be at least 0.01 Hz, got {value!r}"


@dataclass(frozen=True)
class NodeParameter:
    """One parameter. ``kind``: ``"float"`` (int or float accepted), ``"int"``, ``"str"``, ``"bool"`` or ``"any"``.

    ``low`` / ``high`` bound numbers (inclusive unless ``low_open`` / ``high_open``); ``choices`` the
    strings allowed; ``check(value) -> str | None`` any further rule (its text follows the name).
    """

    default: object
    description: str
    kind: str = "float"
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    choices: tuple = ()
    read_only: bool = False
    note: str = ""  # appended to a range error, e.g. "(0 = no stale check)"
    check: Callable[[object], str | None] | None = field(default=None, compare=False)

    def range_text(self) -> str:
        low = "-inf" if self.low is None else f"{self.low:g}"
        high = "inf" if self.high is None else f"{self.high:g}"
        return f"{'(' if self.low_open or self.low is None else '['}{low}, {high}{')' if self.high_open or self.high is None else ']'}"

    def problem(self, name: str, value) -> str | None:
        """Why ``value`` is not acceptable for this parameter (the message starts with ``name``), or None."""
        unit = f" {self.unit}" if self.unit else ""
        note = f" {self.note}" if self.note else ""
        if self.kind in ("float", "int"):
            integer = self.kind == "int"
            typed = _is_number(value) and (not integer or isinstance(value, int))
            if not typed or ((self.low is not None and (value <= self.low if self.low_open else value < self.low))
                             or (self.high is not None and (value >= self.high if self.high_open else value > self.high))):
                what = "an integer" if integer else "a finite number"
                return f"{name}: must be {what} in {self.range_text()}{unit}{note}, got {value!r}"
        elif self.kind == "str" and not isinstance(value, str):
            return f"{name}: must be a string, got {value!r}"
        elif self.kind == "bool" and not isinstance(value, bool):
            return f"{name}: must be true or false, got {value!r}"
        if self.choices and value not in self.choices:
            return f"{name}: must be one of {list(self.choices)}, got {value!r}"
        if self.check is not None:
            text = self.check(value)
            if text:
                return f"{name}: {text}"
        return None

    def descriptor(self, name: str):
        """The rclpy ``ParameterDescriptor``: description (with unit and rule), read-only, range."""
        from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor

        text = self.description
        if self.kind in ("float", "int") and (self.low is not None or self.high is not None):
            text += f" [{self.range_text()}{(' ' + self.unit) if self.unit else ''}]"
        if self.choices:
            text += f" (one of {', '.join(map(str, self.choices))})"
        # Dynamically typed, every kind: rclpy's own type check answers "Wrong parameter type,
        # expected 'Type.INTEGER' got 'Type.DOUBLE'" without the parameter's name, and it runs
        # before the node's callback; :meth:`problem` checks the type itself, naming the parameter.
        d = ParameterDescriptor(name=name, description=text, read_only=self.read_only, dynamic_typing=True)
        if self.low is not None and self.high is not None:
            if self.kind == "float":
                d.floating_point_range = [FloatingPointRange(from_value=float(self.low), to_value=float(self.high), step=0.0)]
            elif self.kind == "int":
                d.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=1)]
        return d


def declare(node, table: Mapping[str, NodeParameter]) -> None:
    """Declare every parameter of ``table`` on ``node`` with its default and descriptor."""
    for name, spec in table.items():
        node.declare_parameter(name, spec.default, spec.descriptor(name))


def problem(table: Mapping[str, NodeParameter], name: str, value) -> str | None:
    """The problem of ``value`` for ``name`` by ``table``'s rule (None for names the table does not hold)."""
    spec = table.get(name)
    return None if spec is None else spec.problem(name, value)


def help_rows(table: Mapping[str, NodeParameter]) -> list[tuple[str, object, str]]:
    """``(name, default, description)`` rows for :func:`ctr_sim.ros_common.node_help.exit_if_help`."""
    return [(name, spec.default, spec.description) for name, spec in table.items()]


# --- the robot driver's per-step limits ---------------------------------------------------------
# (name, what it is, the driver's note): sim_node applies them; policy_node and trainer_node are told
# them so that their step sizes are checked against the robot's (ctr_sim.core.limits.StepLimits).
_STEP_LIMITS = (
    ("max_rotation_step_rad", "per-command rotation limit per tube (rad)", "paper: 5 deg", "rad", math.pi),
    ("max_extension_step_m", "per-command extension limit per tube (m)", "paper text 0.1 mm, released envs 1 mm", "m", 0.1),
)
STEP_LIMITS_SOURCE = "robot: parameters max_rotation_step_rad / max_extension_step_m"  # how a mismatch names them


def step_limit_parameters(consumer_rule: str = "") -> dict[str, NodeParameter]:
    """The one declaration of ``max_rotation_step_rad`` / ``max_extension_step_m``: default
    :data:`ctr_sim.core.limits.DEFAULT_LIMITS`, bounds (0, pi] rad and (0, 0.1] m.

    Without ``consumer_rule``: the robot driver's own parameters (sim_node, changeable). With it: a
    node that must command with the robot's limits (policy_node, trainer_node), read-only, the
    description saying they are the driver's setting and ``consumer_rule`` what must agree with them.
    """
    from ctr_sim.core.limits import DEFAULT_LIMITS

    defaults = {"max_rotation_step_rad": DEFAULT_LIMITS.rotation_rad, "max_extension_step_m": DEFAULT_LIMITS.extension_m}
    return {
        name: NodeParameter(defaults[name], f"the robot's {what}, as set on the driver; {consumer_rule}" if consumer_rule else f"{what}; {note}",
                            unit=unit, low=0.0, high=high, low_open=True, read_only=bool(consumer_rule))
        for name, what, note, unit, high in _STEP_LIMITS
    }


def step_limits_from(value: Callable[[str], object]):
    """The :class:`ctr_sim.core.limits.StepLimits` the two parameters set (``value(name)``: a parameter's value)."""
    from ctr_sim.core.limits import StepLimits

    return StepLimits(float(value("max_rotation_step_rad")), float(value("max_extension_step_m")))


def renamed_problem(given: Iterable[str], renamed: Mapping[str, tuple[str, str]]) -> str | None:
    """A refusal naming the new parameter when one of ``given`` (the names set on the node) is a former name.

    ``renamed``: former name -> (new name, what it is). rclpy silently ignores an override of an
    undeclared parameter, so without this check a setting under the old name would be lost.
    """
    for old in sorted(set(given) & set(renamed)):
        new, what = renamed[old]
        return f"{old}: renamed to {new} ({what}); set {new} instead"
    return None
