"""Table of fine_eval/ (written by fine_eval.sh): per block and tube set, seeds 1-3 and their mean.

python docs/results/workspace_goals_100k/table.py
A cell's config.json is looked up where it was evaluated, then in this folder's cells/ and in
docs/results/budget100k/cells/ (the 4-tube comparison cells).
"""

import json
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]


def cell_info(policy_path: str) -> tuple[str, str, int]:
    """(training goals and width, tube set, seed) of a cell, from its config.json."""
    name = Path(policy_path).parent.name
    folders = [REPO / Path(policy_path).parent, HERE / "cells" / name, REPO / "docs/results/budget100k/cells" / name]
    config = json.loads(next(f / "config.json" for f in folders if (f / "config.json").is_file()).read_text())
    fraction = float(config.get("workspace_goal_fraction", 0.0))
    goals = f"{fraction:g} workspace-uniform" if fraction > 0 else "joint-uniform (paper)"
    return f"{goals}, {config['hidden_sizes'].replace(',', ' x ')}", config["tubes"], int(config["seed"])


def pct(x: float) -> str:
    return f"{100 * x:.1f}"


rows: dict[tuple, dict] = {}
for path in sorted((HERE / "fine_eval").glob("*.json")):
    data = json.loads(path.read_text())
    block, tubes, seed = cell_info(data["policy"])
    key = (data["controller"], f"tol{data['tolerance_mm']:g}")
    rows.setdefault((tubes, data["goal_sampler"], block), {}).setdefault(seed, {})[key] = data

print("| tubes | goals | training goals | seed | policy: reached / held @1 mm, held median (mm) | policy+fine: reached @1 / @0.5 mm, held @1 / @0.1 mm |")
print("|---|---|---|---|---|---|")
for (tubes, sampler, block), seeds in sorted(rows.items()):
    label = block
    for seed in sorted(seeds) + ["mean"]:
        runs = [seeds[s] for s in sorted(seeds)] if seed == "mean" else [seeds[seed]]

        def m(key, field, sub=None):
            vals = [r[key][field] if sub is None else r[key][field][sub] for r in runs if key in r]
            return sum(vals) / len(vals) if vals else float("nan")
        p, f, f05 = ("policy", "tol1"), ("policy+fine", "tol1"), ("policy+fine", "tol0.5")
        cells = (f"{pct(m(p, 'success_rate'))} / {pct(m(p, 'held_success_rate'))} %, {m(p, 'held_median_error_mm'):.3f}",
                 f"{pct(m(f, 'success_rate'))} / {pct(m(f05, 'success_rate'))} %, {pct(m(f, 'held_success_rate'))} / "
                 f"{pct(m(f, 'held_success_rate_at_mm', '0.1'))} %")
        bold = "**" if seed == "mean" else ""
        print(f"| {tubes} | {sampler} | {label} | {bold}{seed}{bold} | {cells[0]} | {cells[1]} |")
