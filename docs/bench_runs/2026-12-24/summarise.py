"""One row per bench_control_loop.py JSON file: rate, gaps, latency and CPU per command.

    python docs/bench_runs/2026-12-24/summarise.py FILE.json [FILE.json ...]
"""
import json
import sys
from pathlib import Path

print("| run | rate (Hz) | gap p50 / p99 (ms) | latency state -> applied p50 / p99 / max (ms) | policy side p50 / p99 (ms) "
      "| CPU per command policy / sim (us) | stale / unmatched |")
print("| --- | --- | --- | --- | --- | --- | --- |")
for name in sys.argv[1:]:
    d = json.loads(Path(name).read_text())
    lat, pol, gap, cpu = d["latency_state_to_sim_ms"], d["latency_state_to_command_stamp_ms"], d["gap_ms"], d["cpu_per_command_us"]
    print(f"| {Path(name).stem} | {d['rate_hz']:.1f} | {gap['p50']:.2f} / {gap['p99']:.2f} | {lat['p50']:.2f} / {lat['p99']:.2f} / {lat['max']:.2f} "
          f"| {pol['p50']:.2f} / {pol['p99']:.2f} | {cpu['policy_node']:.0f} / {cpu['sim_node']:.0f} | {d['stale']} / {d['unmatched']} |")
