"""The catch_up_periods A/B of docs/benchmarks.md as a markdown table, from the JSON of run_loop_catch_up.sh (runs 1-8).

    python docs/bench_runs/2026-12-22/loop_catch_up_table.py   (from the repository root)
"""

import json
import statistics
from pathlib import Path

OUT = Path("docs/bench_runs/2026-12-22")


def main() -> None:
    print("| run | catch_up_periods | achieved rate | stale | latency p50 / p99 / max (ms) | CPU per command policy / sim (us) |")
    print("|---|---|---|---|---|---|")
    by = {1: [], 20: []}
    for i in range(1, 9):
        for cu in (1, 20):
            d = json.loads((OUT / f"loop_catch_up{cu}_{i}.json").read_text())
            lat, cpu = d["latency_state_to_sim_ms"], d["cpu_per_command_us"]
            by[cu].append((d["rate_hz"], cpu["sim_node"]))
            print(f"| {i} | {cu} | {d['rate_hz']:.1f} Hz | {d['stale']} | {lat['p50']:.3f} / {lat['p99']:.3f} / {lat['max']:.2f} | "
                  f"{cpu['policy_node']:.0f} / {cpu['sim_node']:.0f} |")
    print()
    for cu, rows in by.items():
        rates = [r for r, _ in rows]
        fast = [r for r, sim in rows if sim <= 550]
        print(f"- catch_up_periods {cu}: median {statistics.median(rates):.1f} Hz (range {min(rates):.1f}-{max(rates):.1f}); "
              f"in the runs with sim_node <= 550 us per command ({len(fast)}): {', '.join(f'{r:.1f}' for r in fast)} Hz")


if __name__ == "__main__":
    main()
