"""The tolerance sweep of Table 3 as markdown (docs/RESULTS.md): every cell at 0.1 / 0.25 / 0.5 / 1 mm for the policy alone
and policy+fine, the paper's best per cell beside it, and which settings beat which cells.

A cell is beaten when the mean error is below the paper's best of that cell and every waypoint ends within 1 mm.
    python docs/results/table3_fine/release_2026-12-22/tolerance_sweep/table.py   (from the repository root)
"""

import json
from pathlib import Path

RELEASE = Path("docs/results/table3_fine/release_2026-12-22")
FOLDERS = {0.1: RELEASE, 0.25: RELEASE / "tolerance_sweep/tol0.25", 0.5: RELEASE / "tolerance_sweep/tol0.5",
           1.0: Path("docs/precision/tracking/release_2026-12-22")}
PAPER_BEST_MM = {(2, "circle"): 0.60, (2, "square"): 0.31, (2, "triangle"): 0.99, (3, "circle"): 0.33, (3, "square"): 0.40,
                 (3, "triangle"): 0.37, (4, "circle"): 0.32, (4, "square"): 0.39, (4, "triangle"): 0.66}
CONTROLLERS = {"policy": "", "policy+fine": "_policy_fine"}


def rows(tolerance_mm: float, controller: str, n_tubes: int) -> dict:
    data = json.loads((FOLDERS[tolerance_mm] / f"tracking_paper{n_tubes}{CONTROLLERS[controller]}.json").read_text())
    return {r["shape"]: r for r in data["rows"]}


def beaten(row: dict, n_tubes: int) -> bool:
    return row["mean_mm"] < PAPER_BEST_MM[(n_tubes, row["shape"])] and row["within_1mm"] == row["waypoints"]


def main() -> None:
    settings = [(c, t) for c in CONTROLLERS for t in FOLDERS]
    print("| tubes | shape | paper's best | " + " | ".join(f"{c} @ {t:g} mm" for c, t in settings) + " |")
    print("|---|---|---|" + "---|" * len(settings))
    wins = {s: [] for s in settings}
    for n in (2, 3, 4):
        for shape in ("circle", "square", "triangle"):
            cells = []
            for c, t in settings:
                r = rows(t, c, n)[shape]
                text = f"{r['mean_mm']:.2f} / {r['max_mm']:.2f}, {r['within_1mm']}"
                if beaten(r, n):
                    wins[(c, t)].append((n, shape))
                    text = f"**{text}**"
                cells.append(text)
            print(f"| {n} | {shape} | {PAPER_BEST_MM[(n, shape)]:.2f} | " + " | ".join(cells) + " |")
    print()
    for (c, t), cells in wins.items():
        rows_all = [n for n in (2, 3, 4) if sum(1 for m, _ in cells if m == n) == 3]
        print(f"- {c} @ {t:g} mm: {len(cells)} of 9 cells beaten; whole rows: {rows_all or 'none'}")
    union = {cell for cells in wins.values() for cell in cells}
    print(f"- with the setting chosen per cell: {len(union)} of 9 beaten; missed: {sorted(set(PAPER_BEST_MM) - union) or 'none'}")
    for n in (2, 3, 4):
        best = [f"{c} @ {t:g} mm" for (c, t), cells in wins.items() if sum(1 for m, _ in cells if m == n) == 3]
        print(f"- {n} tubes, one setting for the whole row: {', '.join(best) or 'none beats every cell'}")


if __name__ == "__main__":
    main()
