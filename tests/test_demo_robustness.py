"""scripts/demo.sh under a bad policy file and under SIGTERM: it reports the node's own error at
once (not after its 90 s wait) and never leaves sim_node / policy_node running."""

from __future__ import annotations

import json
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest

from ctr_sim.testing import ros_env, wait_until

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.timeout(180)


def start_demo(tmp_path: Path, domain_id: int, *args: str) -> subprocess.Popen:
    return subprocess.Popen(["bash", str(ROOT / "scripts" / "demo.sh"), "--out", str(tmp_path / "out"), *args],
                            env=ros_env(domain_id), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)


def test_a_policy_that_does_not_load_is_reported_at_once(tmp_path, domain_id):
    bad = tmp_path / "broken.pt"
    bad.write_bytes(b"not a torch file")
    started = time.monotonic()
    proc = start_demo(tmp_path, domain_id, "--policy", str(bad))
    output, _ = proc.communicate(timeout=120)
    assert proc.returncode != 0
    assert "policy_node exited with code 2" in output and "policy_path" in output, output
    assert time.monotonic() - started < 80  # the server wait alone was 90 s


def test_sigterm_stops_both_nodes(tmp_path, domain_id):
    proc = start_demo(tmp_path, domain_id, "--points", "400")
    try:
        for line in proc.stdout:  # the nodes are up once the demo starts following
            if "following" in line:
                break
        else:
            pytest.fail("demo ended before following the path")
        children = _node_processes_under(proc.pid)
        assert children, "no node processes found"
        proc.send_signal(signal.SIGTERM)
        proc.wait(timeout=60)
        wait_until(lambda: not any(_alive(p) for p in children), 30, "the nodes to exit after SIGTERM (orphaned?)", interval_s=0.2)
    finally:
        if proc.poll() is None:
            proc.kill()


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().split()[2]
    except OSError:
        return False
    return state != "Z"


def _node_processes_under(pid: int) -> list[int]:
    """Node processes started by ``pid``: the nodes run in sessions of their own, so they are found
    as processes whose parent is ``pid`` (or the re-executed Python under it)."""
    found = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            cmd = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        ppid = int(fields[1])
        if ("sim_node" in cmd or "policy_node" in cmd) and (ppid == pid or _is_descendant(ppid, pid)):
            found.append(int(entry.name))
    return found


def _is_descendant(child: int, ancestor: int) -> bool:
    for _ in range(10):
        if child == ancestor:
            return True
        if child <= 1:
            return False
        try:
            child = int(Path(f"/proc/{child}/stat").read_text().rsplit(")", 1)[1].split()[1])
        except OSError:
            return False
    return False


def test_a_custom_tube_file_runs_with_the_jacobian_controller_and_no_policy(tmp_path, domain_id):
    """--tubes FILE.yaml --controller jacobian: no policy is needed, and the plot is named by the file's stem."""
    tubes = tmp_path / "my_lab_tubes.yaml"
    tubes.write_text("tubes:\n  - {name: tube_1, length_m: 0.16, curvature_per_m: 15.0, straight_length_m: 0.0}\n"
                     "  - {name: tube_2, length_m: 0.1, curvature_per_m: 9.0, straight_length_m: 0.0}\n")
    proc = start_demo(tmp_path, domain_id, "--tubes", str(tubes), "--controller", "jacobian", "--points", "6", "--timeout-s", "150")
    output, _ = proc.communicate(timeout=170)
    assert "controller jacobian, policy (none)" in output, output
    assert (tmp_path / "out" / "circle_my_lab_tubes.png").is_file(), output
    assert proc.returncode == 0, output
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    # without measurement noise the true tip of each followed tip is that tip (scripts/demo_policy.py: TrueTipLog)
    assert result["true_mean_mm"] == pytest.approx(result["mean_mm"], abs=1e-9), result
    assert result["true_settled_error_mm"] == pytest.approx(result["settled_error_mm"], abs=1e-9), result
    assert "on the true tip" not in output, output  # the same figures: printed once


def test_with_measurement_noise_the_demo_scores_the_true_tip_beside_the_measured_one(tmp_path, domain_id):
    """--sim-param tip_noise_m: sim_node publishes noisy readings, the demo scores the true tip (true_tip_pose) too."""
    proc = start_demo(tmp_path, domain_id, "--controller", "jacobian", "--points", "8", "--timeout-s", "150",
                      "--sim-param", "tip_noise_m=0.002", "--sim-param", "noise_seed=5")
    output, _ = proc.communicate(timeout=170)
    assert proc.returncode == 0, output
    assert "on the true tip (true_tip_pose)" in output, output
    result = json.loads((tmp_path / "out" / "result.json").read_text())
    assert result["sim_params"] == {"tip_noise_m": 0.002, "noise_seed": 5}
    true_errors = np.array(result["true_errors_mm"])
    assert len(true_errors) == 8 and np.all(np.isfinite(true_errors))
    # the readings are 2 mm-noisy: measured and true scores differ, by about the noise (not by a path's length)
    assert result["true_mean_mm"] != pytest.approx(result["mean_mm"], abs=1e-6)
    assert abs(result["true_mean_mm"] - result["mean_mm"]) < 10.0
