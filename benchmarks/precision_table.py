"""Markdown tables of docs/precision.md from the evaluation JSONs in results/precision/ (written by
benchmarks/precision_runs.sh). Usage: python benchmarks/precision_table.py [SEED] [FOLDER]
(FOLDER: another OUT of precision_runs.sh, e.g. results/precision/release_2026-12-22)."""

import json
import sys
from pathlib import Path

FOLDER = Path(__file__).resolve().parents[1] / "docs" / "precision"
CONTROLLERS = ("policy", "jacobian", "policy_fine")


def main() -> int:
    seed = sys.argv[1] if len(sys.argv) > 1 else "11"
    folder = Path(sys.argv[2]) if len(sys.argv) > 2 else FOLDER
    print("| tubes | goals | controller | reached @1 mm | reached @0.5 mm | held @1 mm | held @0.5 mm | held @0.25 mm | held @0.1 mm | held median (mm) | held p95 (mm) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for tubes in ("paper2", "paper3", "paper4"):
        for sampler in ("joint", "workspace"):
            for controller in CONTROLLERS:
                files = sorted(folder.glob(f"{tubes}_seed{seed}_*_{sampler}_{controller}.json"))
                if not files:
                    continue
                r = json.loads(files[0].read_text())
                at = r["held_success_rate_at_mm"]
                tight = files[0].with_name(files[0].stem + "_tol0.5.json")  # the same episodes, stop at 0.5 mm
                reached_05 = f"{100 * json.loads(tight.read_text())['success_rate']:.1f} %" if tight.exists() else "-"
                print(f"| {tubes} | {r['goals']} {sampler} | {controller.replace('_', '+')} | {100 * r['success_rate']:.1f} % | {reached_05} | "
                      f"{100 * r['held_success_rate']:.1f} % | {100 * at['0.5']:.1f} % | {100 * at['0.25']:.1f} % | {100 * at['0.1']:.1f} % | "
                      f"{r['held_median_error_mm']:.4f} | {r['held_p95_error_mm']:.3f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
