"""Side-by-side table of docs/robustness/dr_budget100k/{nominal,dr}/robustness_<tubes>.json (markdown to stdout).

    python docs/robustness/dr_budget100k/table.py
"""
import json
from pathlib import Path

HERE = Path(__file__).parent
for tubes in ("paper2", "paper3"):
    runs = {w: json.loads((HERE / w / f"robustness_{tubes}.json").read_text()) for w in ("nominal", "dr")}
    print(f"\n#### {tubes}: 100 goals of seed 11, stop rule window 5 / dwell 3: reached / held @ 1 mm / held median (mm)\n")
    print("| case | no randomisation (recipe, seed 1, 100k) | randomised (block dr, seed 1, 100k) |")
    print("|---|---|---|")
    for a, b in zip(runs["nominal"]["rows"], runs["dr"]["rows"]):
        assert a["case"] == b["case"]
        cells = [f"{100 * r['success_rate']:.0f} % / {100 * r['held_success_rate']:.0f} % / {r['held_median_error_mm']:.2f}"
                 for r in (a["results"]["policy"], b["results"]["policy"])]
        print(f"| {a['case']} | {cells[0]} | {cells[1]} |")
