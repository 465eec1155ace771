"""Learning-curve plots (PNG, matplotlib's Agg backend: no display needed)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def plot_learning_curve(rows: list[dict], path: str | Path, title: str = "") -> None:
    """Success rate (solid, left axis) and mean final error in mm (dashed, right axis) against steps, as Fig. 5."""
    steps = [r["env_steps"] for r in rows]
    # A line through one point draws nothing: with fewer than two evaluations every series gets markers.
    mark = {"marker": "o", "markersize": 6} if len(rows) < 2 else {}
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    ax.plot(steps, [r["eval_success_rate"] for r in rows], "-", color="tab:orange", label="eval success (1 mm, reached)", **mark)
    if rows and "eval_held_success_rate" in rows[0]:
        ax.plot(steps, [r["eval_held_success_rate"] for r in rows], "-", color="tab:green", label="eval success (1 mm, held to the end)", **mark)
    online = [(r["env_steps"], float(r["eval_online_success_rate"])) for r in rows if r.get("eval_online_success_rate") not in (None, "")]
    if online:  # weight averaging on: the plotted eval is the average, this the actor it averages
        ax.plot(*zip(*online), ":", color="tab:red", label="eval success (online actor, not saved)", **mark)
    ax.plot(steps, [r["train_success_rate"] for r in rows], "-", color="tab:blue", alpha=0.5, label="train success", **mark)
    ax.set_xlabel("environment steps")
    ax.set_ylabel("success rate")
    ax.set_ylim(0, 1.02)
    ax.grid(alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(steps, [r["eval_mean_error_mm"] for r in rows], "--", color="tab:purple", label="eval mean error", **mark)
    ax2.set_ylabel("mean final error (mm)")
    ax2.set_yscale("log")
    lines = ax.get_legend_handles_labels()[0] + ax2.get_legend_handles_labels()[0]
    labels = ax.get_legend_handles_labels()[1] + ax2.get_legend_handles_labels()[1]
    ax.legend(lines, labels, loc="center right", fontsize=8)
    ax.set_title(title)
    fig.tight_layout()
    tmp = Path(str(path) + ".tmp.png")
    fig.savefig(tmp)
    plt.close(fig)
    tmp.replace(path)
