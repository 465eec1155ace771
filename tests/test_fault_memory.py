"""Issue #34, class 5: refused oversized follow_path goals do not pile up in policy_node's memory.

Before: each refused goal of 130 000 poses added about 80 MB to policy_node (the request kept for the
result lifetime): +444 MB after six, +280 MB still held 10 s later (benchmarks/oversized_goal_memory.py,
docs/faults.md). After: the growth is about one goal's transient deserialisation, not one per goal.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from ctr_sim.testing import allocate_domain_id, import_script

pytest.importorskip("rclpy")
pytestmark = pytest.mark.timeout(300)
ROOT = Path(__file__).resolve().parents[1]


def test_refused_oversized_paths_leave_policy_node_s_memory_bounded():
    bench = import_script(ROOT / "benchmarks" / "oversized_goal_memory.py")
    with allocate_domain_id() as domain:
        figures = bench.measure(goals=3, poses=130_000, settle_s=1.0, domain_id=domain.value)
    assert "more than the limit" in figures["result_message"], figures
    after = figures["rss_after_each_mb"]
    # before the fix: ~+85 MB per goal (+260 MB after three); now the first goal's transient, then ~nothing
    assert figures["growth_mb"] < 80.0, figures
    assert after[-1] - after[0] < 25.0, figures
