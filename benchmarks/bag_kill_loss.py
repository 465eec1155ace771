"""What a kill -9 of recorder_node loses, per flush period: the installed sim_node publishes joint_states
and tip_pose; recorder_node records them with ``flush_interval_s`` F and is killed with SIGKILL at a
random moment; the time from the last message that survived (after ``ctr bag reindex``) to the kill
is the loss window. Prints, per F, the loss windows of each kill, their maximum and its ratio to F.

    source scripts/env.sh && python benchmarks/bag_kill_loss.py --flush 0.1 1.0 --kills 3
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from ctr_policy import bags as bag_io
from ctr_policy.bags.reindex import reindex_bag


def installed(package: str, executable: str) -> Path:
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(package)) / "lib" / package / executable


def wait_for(predicate, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return False


def one_kill(env: dict, folder: Path, flush_s: float, record_s: float) -> float:
    bag = folder / "rec"
    log = folder / "rec.log"
    with open(log, "w") as fh:
        proc = subprocess.Popen([str(installed("ctr_policy", "recorder_node")), "--ros-args", "-p", f"output:={bag}",
                                 "-p", "topics:=['/joint_states', '/tip_pose']", "-p", f"flush_interval_s:={flush_s}"],
                                env=env, stdout=fh, stderr=subprocess.STDOUT)
    try:
        if not wait_for(lambda: log.read_text().count("recording /") >= 2, 60):
            raise RuntimeError(f"recorder did not subscribe: {log.read_text()}")
        time.sleep(record_s)  # the benchmark's own variable: how long it records before the kill
        kill_ns = time.time_ns()
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    reindex_bag(bag, keep_original=False)
    info = bag_io.bag_summary(bag)
    if not info["message_count"]:
        return record_s  # nothing survived: the whole recording
    return (kill_ns - info["end_ns"]) * 1e-9


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--flush", type=float, nargs="+", default=[0.1, 1.0], help="flush periods to measure (s)")
    parser.add_argument("--kills", type=int, default=3, help="kills per flush period")
    parser.add_argument("--rate-hz", type=float, default=200.0, help="sim_node state rate")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    env = dict(os.environ, ROS_DOMAIN_ID=str(200 + os.getpid() % 30), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               RCUTILS_LOGGING_BUFFERED_STREAM="0")
    rng = np.random.default_rng(args.seed)
    sim = subprocess.Popen([str(installed("ctr_sim", "sim_node")), "--ros-args", "-p", f"rate_hz:={args.rate_hz}"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for flush_s in args.flush:
            losses = []
            for _ in range(args.kills):
                with tempfile.TemporaryDirectory() as tmp:
                    losses.append(one_kill(env, Path(tmp), flush_s, float(rng.uniform(1.0, 2.5))))
            worst = max(losses)
            print(f"flush_interval_s {flush_s:.2f}: loss windows {', '.join(f'{x:.3f}' for x in losses)} s; "
                  f"worst {worst:.3f} s = {worst / flush_s:.2f} x flush_interval_s", flush=True)
    finally:
        sim.send_signal(signal.SIGINT)
        try:
            sim.wait(timeout=10)
        except subprocess.TimeoutExpired:
            sim.kill()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
