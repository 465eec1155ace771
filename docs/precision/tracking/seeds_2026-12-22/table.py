"""Waypoints within 1 mm per seed of the shipped recipe (docs/precision.md, "Paper shapes"): seed 1 (shipped, ../release_2026-12-22/)
and seeds 2-3 (run.sh here), both controllers.

    python docs/precision/tracking/seeds_2026-12-22/table.py   (from the repository root)
"""

import json
from pathlib import Path

HERE = Path("docs/precision/tracking/seeds_2026-12-22")
FOLDERS = {1: Path("docs/precision/tracking/release_2026-12-22"), 2: HERE / "seed2", 3: HERE / "seed3"}


def main() -> None:
    print("| tubes | controller | seed 1 (shipped): circle / square / triangle | seed 2 | seed 3 | seeds with every waypoint |")
    print("|---|---|---|---|---|---|")
    for n in (2, 3, 4):
        for controller, suffix in (("policy", ""), ("policy+fine", "_policy_fine")):
            cells, complete = [], 0
            for seed, folder in FOLDERS.items():
                rows = json.loads((folder / f"tracking_paper{n}{suffix}.json").read_text())["rows"]
                cells.append(" / ".join(str(r["within_1mm"]) for r in rows))
                complete += all(r["within_1mm"] == r["waypoints"] for r in rows)
            print(f"| {n} | {controller} | " + " | ".join(cells) + f" | {complete} of 3 |")


if __name__ == "__main__":
    main()
