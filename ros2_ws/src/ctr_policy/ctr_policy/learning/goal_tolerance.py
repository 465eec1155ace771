"""Goal-tolerance schedules (the delta of Eq. 9) for curriculum training.

The paper trains at a constant 1 mm and suggests (Discussion of Fig. 6) decaying the tolerance
during training. A schedule maps training progress (environment steps taken so far) to a
tolerance in metres. All three kinds start at ``initial_m`` and end at ``final_m`` after
``decay_steps`` steps; ``constant`` ignores ``final_m``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

SCHEDULE_KINDS = ("constant", "linear", "exponential")


@dataclass(frozen=True)
class GoalToleranceSchedule:
    """A goal tolerance in metres as a function of the number of environment steps taken.

    Attributes:
        kind: ``"constant"``, ``"linear"`` (straight line from initial to final) or
            ``"exponential"`` (geometric decay from initial to final).
        initial_m: tolerance at step 0, in metres.
        final_m: tolerance reached at ``decay_steps`` and kept afterwards, in metres.
        decay_steps: number of environment steps over which the tolerance decays.
    """

    kind: str = "constant"
    initial_m: float = 0.001
    final_m: float = 0.001
    decay_steps: int = 1

    def __post_init__(self) -> None:
        if self.kind not in SCHEDULE_KINDS:
            raise ValueError(f"kind: must be one of {SCHEDULE_KINDS}, got {self.kind!r}")
        for field in ("initial_m", "final_m"):
            value = getattr(self, field)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0.0):
                raise ValueError(f"{field}: must be a finite tolerance > 0 m, got {value!r}")
        if not (isinstance(self.decay_steps, int) and self.decay_steps >= 1):
            raise ValueError(f"decay_steps: must be an integer >= 1, got {self.decay_steps!r}")

    def tolerance_m(self, step: int) -> float:
        """Tolerance (m) after ``step`` environment steps."""
        if self.kind == "constant":
            return float(self.initial_m)
        fraction = min(max(step, 0) / self.decay_steps, 1.0)
        if self.kind == "linear":
            return float(self.initial_m + fraction * (self.final_m - self.initial_m))
        return float(self.initial_m * (self.final_m / self.initial_m) ** fraction)
