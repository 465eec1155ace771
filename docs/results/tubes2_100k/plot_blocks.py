"""Held-out success at 1 mm of every block of a grid, one dot per seed, from the report's cells.csv.

    python docs/results/tubes2_100k/plot_blocks.py docs/results/tubes2_100k/cells.csv docs/results/tubes2_100k/blocks.png
"""

from __future__ import annotations

import csv
import sys
from collections import defaultdict


def main(cells_csv: str, out_png: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [r for r in csv.DictReader(open(cells_csv)) if r["heldout_success_rate_1mm"]]
    by_block: dict[str, list[tuple[int, float, float]]] = defaultdict(list)
    for r in rows:
        by_block[r["blocks"]].append((int(r["seed"]), 100 * float(r["heldout_success_rate_1mm"]), 100 * float(r["settled_success_rate_1mm"])))
    order = sorted(by_block, key=lambda b: (b != "recipe", -sum(v for _, v, _ in by_block[b]) / len(by_block[b])))
    fig, ax = plt.subplots(figsize=(8, 4), dpi=110)
    for x, block in enumerate(order):
        for seed, reached, settled in by_block[block]:
            ax.scatter(x - 0.12, reached, color=f"C{seed}", marker="o", zorder=3)
            ax.scatter(x + 0.12, settled, color=f"C{seed}", marker="x", zorder=3)
    for seed in sorted({s for rows_ in by_block.values() for s, _, _ in rows_}):
        ax.scatter([], [], color=f"C{seed}", label=f"seed {seed}")
    ax.scatter([], [], color="k", marker="o", label="reached (stop at first success)")
    ax.scatter([], [], color="k", marker="x", label="settled (held to the end)")
    ax.axhline(99, color="k", ls="--", lw=0.8)
    ax.set_xticks(range(len(order)), order, rotation=30)
    ax.set_ylabel("held-out goals within 1 mm (%)")
    ax.set_title("2 tubes: one option of the recipe per block, 100k steps unless named 50k (seed 7, 1000 goals)", fontsize=9)
    ax.legend(fontsize=7, loc="lower left")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out_png)


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
