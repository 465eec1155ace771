"""ctr_sim.ros_common.diagnostics: rates over the report period, counter growth (ROS-free parts, with a fake clock)."""

from __future__ import annotations

import pytest

from ctr_sim.ros_common.diagnostics import CounterDelta, RateMeter


def test_rate_meter_reports_events_per_second_of_each_window():
    now = [100.0]
    meter = RateMeter(clock=lambda: now[0])
    now[0] += 3.0  # start-up: a long first window
    meter.tick(30)
    assert meter.rate_hz() == pytest.approx(10.0) and meter.periods == 1
    now[0] += 1.0
    meter.count += 100  # nodes set the count from their own counters
    assert meter.rate_hz() == pytest.approx(100.0) and meter.periods == 2
    now[0] += 1.0
    assert meter.rate_hz() == 0.0


def test_counter_delta_is_the_growth_since_the_last_call():
    grown = CounterDelta()
    assert grown("refusals", 5) == 0  # the first call sets the baseline
    assert grown("refusals", 8) == 3
    assert grown("refusals", 8) == 0
    assert grown("stale", 2) == 0
