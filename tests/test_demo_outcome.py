"""The demo's last line and exit status say what happened (scripts/demo_policy.py: outcome)."""

from __future__ import annotations

from pathlib import Path

from ctr_sim.testing import import_script

ROOT = Path(__file__).resolve().parents[1]


def _demo():
    return import_script(ROOT / "scripts" / "demo_policy.py")


def test_every_waypoint_within_tolerance_is_success():
    code, text = _demo().outcome("succeeded", 3, [0.0004, 0.0009, 0.001], 0.001)
    assert code == 0 and text.startswith("within tolerance")


def test_a_completed_path_with_waypoints_beyond_tolerance_says_so():
    # The case of issue #33: a path followed to the end a few tenths over tolerance (follow_path succeeds, success false).
    code, text = _demo().outcome("succeeded", 4, [0.0005, 0.0013, 0.0009, 0.0011], 0.001)
    assert code == 0
    assert text.startswith("completed, some waypoints beyond tolerance")
    assert "all 4 waypoints followed, 2 left beyond 1 mm" in text and "worst 1.300 mm" in text and "success false" in text
    assert _demo().outcome("succeeded", 4, [0.0005, 0.0013, 0.0009, 0.0011], 0.001, require_tolerance=True)[0] == 3


def test_an_unfinished_path_fails():
    code, text = _demo().outcome("aborted", 5, [0.0005, 0.0013], 0.001)
    assert code == 1 and text.startswith("incomplete: 2 of 5")


def test_the_demo_records_the_whole_graph_from_the_start():
    recorded = _demo().RECORDED
    assert {"/backbone", "/current_goal", "/current_path", "/tf", "/robot_markers", "/joint_states", "/tip_pose",
            "/joint_delta"} <= set(recorded)


def test_node_parameter_flags_take_yaml_values_and_name_a_malformed_one():
    demo = _demo()
    assert demo.node_params(["tip_noise_m=0.0008", "model=cosserat", "task_services=false"], "--sim-param") == {
        "tip_noise_m": 0.0008, "model": "cosserat", "task_services": False}
    for bad in ("tip_noise_m", "=3"):
        try:
            demo.node_params([bad], "--sim-param")
        except ValueError as exc:
            assert "--sim-param" in str(exc) and repr(bad) in str(exc)
        else:
            raise AssertionError(f"{bad!r} was accepted")
