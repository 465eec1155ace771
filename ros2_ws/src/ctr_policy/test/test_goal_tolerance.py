"""Goal-tolerance schedules of curriculum training (ctr_policy.learning.goal_tolerance).

Moved from ctr_sim: a curriculum is training, not the simulator."""

import numpy as np
import pytest

from ctr_policy.learning.goal_tolerance import GoalToleranceSchedule


@pytest.mark.parametrize("kind", ["constant", "linear", "exponential"])
def test_goal_tolerance_schedules(kind):
    s = GoalToleranceSchedule(kind, 0.01, 0.001, 1000)
    assert s.tolerance_m(0) == pytest.approx(0.01)
    end = 0.01 if kind == "constant" else 0.001
    assert s.tolerance_m(1000) == pytest.approx(end)
    assert s.tolerance_m(10_000) == pytest.approx(end)
    values = [s.tolerance_m(k) for k in range(0, 1001, 100)]
    assert all(a >= b for a, b in zip(values, values[1:]))
    if kind == "exponential":
        assert s.tolerance_m(500) == pytest.approx(np.sqrt(0.01 * 0.001))
    if kind == "linear":
        assert s.tolerance_m(500) == pytest.approx(0.0055)


def test_goal_tolerance_schedule_rejects_bad_values():
    with pytest.raises(ValueError, match="kind"):
        GoalToleranceSchedule("cosine")
    with pytest.raises(ValueError, match="final_m"):
        GoalToleranceSchedule("linear", 0.01, -1.0, 10)
