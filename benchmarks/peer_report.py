"""Table and figure of the peer benchmark from the JSON files of ``benchmarks/sample_efficiency.py``.

    python benchmarks/peer_report.py results/peer_benchmark/*.json [--out results/peer_benchmark/table.md]
        [--plot docs/figures/peer_benchmark.png]

One row per setup (learner, SB3 values, normalisation, ``--sb3`` overrides, our recipe): held-out success
at 1 mm (stop at the first success) at each budget, the mean over the seeds run and, beside it, the
lowest and highest seed. The figure draws every seed as a thin line and the mean as a thick one, so
the spread over seeds is visible beside the headline.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np


def setup_label(report: dict, learner: str) -> str:
    """A short name for what a row ran: ``ours (auto = td3-3x256-ws05, 100k-step run)``, ``sb3-td3 zoo+norm net_arch=128,128,128``...

    Ours names the run's length (its largest budget): our schedules follow the budget (the tolerance curriculum
    decays over 0.6 x total_steps), so a 50k-step run and the 50k point of a 100k-step run are different rows."""
    if learner == "ours":
        extra = " ".join(f"{k}={v}" for k, v in sorted(report.get("ours_overrides", {}).items()))
        length = f", {max(report['budgets']) // 1000}k-step run" if report.get("budgets") else ""
        recipe = report.get("ours_recipe", "base")
        if recipe == "auto" and report.get("ours_recipe_resolved"):
            recipe = f"auto = {report['ours_recipe_resolved']}"
        return f"ours ({recipe}{length})" + (f" {extra}" if extra else "")
    setup = report.get("sb3_setup", "table2")
    norm = "+norm" if report.get("sb3_normalize") else ""
    overrides = report.get("sb3_overrides", {})
    extra = " ".join(f"{k}={','.join(map(str, v)) if isinstance(v, list) else v}" for k, v in sorted(overrides.items()))
    return f"{learner} {setup}{norm}" + (f" {extra}" if extra else "")


def collect(paths) -> tuple[dict, str]:
    """``{label: {budget: {seed: success_rate}}}`` over the files, and the tube set they share."""
    cells: dict = defaultdict(lambda: defaultdict(dict))
    tubes = set()
    for path in paths:
        report = json.loads(Path(path).read_text())
        tubes.add(report["tubes"])
        for row in report["rows"]:
            cells[setup_label(report, row["learner"])][row["budget"]][row["seed"]] = row["success_rate"]
    if len(tubes) > 1:
        raise SystemExit(f"the files mix tube sets {sorted(tubes)}: give one tube set's files")
    return cells, tubes.pop() if tubes else "?"


def setups_in_order(cells: dict) -> list[str]:
    """Ours first, then the peers by name: the order of the table's rows and the figure's legend."""
    return sorted(cells, key=lambda k: (not k.startswith("ours"), k))


def seeds_of(per_budget: dict) -> list[int]:
    return sorted({s for by_seed in per_budget.values() for s in by_seed})


def table(cells: dict) -> str:
    budgets = sorted({b for per in cells.values() for b in per})
    lines = ["| setup | seeds | " + " | ".join(f"{b // 1000}k: mean (min-max)" for b in budgets) + " |",
             "| --- | --- |" + " --- |" * len(budgets)]
    for label in setups_in_order(cells):
        per = cells[label]
        seeds = seeds_of(per)
        row = []
        for b in budgets:
            values = [per[b][s] * 100 for s in sorted(per.get(b, {}))]
            row.append("-" if not values else f"{np.mean(values):.1f} % ({min(values):.1f}-{max(values):.1f})" if len(values) > 1
                       else f"{values[0]:.1f} %")
        lines.append(f"| {label} | {','.join(map(str, seeds))} | " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def plot(cells: dict, tubes: str, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, label in enumerate(setups_in_order(cells)):
        per = cells[label]
        color = f"C{i % 10}"
        budgets = sorted(per)
        seeds = seeds_of(per)
        for s in seeds:
            xs = [b for b in budgets if s in per[b]]
            ax.plot([x / 1000 for x in xs], [per[x][s] * 100 for x in xs], color=color, lw=0.8, alpha=0.5)
        ax.plot([b / 1000 for b in budgets], [np.mean(list(per[b].values())) * 100 for b in budgets], color=color, lw=2.2,
                marker="o", label=f"{label} ({len(seeds)} seed{'s' if len(seeds) > 1 else ''})")
    ax.set_xlabel("environment steps (thousands)")
    ax.set_ylabel("held-out goals reached within 1 mm (%)")
    ax.set_ylim(0, 102)
    ax.set_title(f"{tubes}: our default recipe against Stable-Baselines3 + HER (mean thick, seeds thin)")
    ax.legend(fontsize=7, loc="best")
    ax.grid(alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="+", help="JSON files written by sample_efficiency.py --json")
    parser.add_argument("--out", default="", help="markdown table to write (printed either way)")
    parser.add_argument("--plot", default="", help="PNG to draw")
    args = parser.parse_args(argv)
    cells, tubes = collect(args.files)
    text = table(cells)
    print(text, end="")
    if args.out:
        Path(args.out).write_text(text)
    if args.plot:
        plot(cells, tubes, Path(args.plot))
    return 0


if __name__ == "__main__":
    sys.exit(main())
