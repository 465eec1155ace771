"""Side-by-side table of docs/robustness/dr_budget100k/{nominal,dr}/robustness_<tubes>.json (markdown to stdout).

    python docs/robustness/dr_budget100k/table.py
"""
import json
from pathlib import Path

HERE = Path(__file__).parent
for tubes in ("paper2", "paper3"):
    runs = {w: json.loads((HERE / w / f"robustness_{tubes}.json").read_text()) for w in ("nominal", "dr", "dr_model")
            if (HERE / w / f"robustness_{tubes}.json").exists()}
    print(f"\n#### {tubes}: 100 goals of seed 11, stop rule window 5 / dwell 3: reached / held @ 1 mm / held median (mm)\n")
    titles = {"nominal": "no randomisation (recipe, seed 1, 100k)", "dr": "full randomisation (block dr)",
              "dr_model": "tube parameters only (block dr_model)"}
    print("| case | " + " | ".join(titles[w] for w in runs) + " |")
    print("|---" * (len(runs) + 1) + "|")
    for rows in zip(*(runs[w]["rows"] for w in runs)):
        assert len({r["case"] for r in rows}) == 1
        cells = [f"{100 * r['results']['policy']['success_rate']:.0f} % / {100 * r['results']['policy']['held_success_rate']:.0f} % / "
                 f"{r['results']['policy']['held_median_error_mm']:.2f}" for r in rows]
        print(f"| {rows[0]['case']} | " + " | ".join(cells) + " |")
