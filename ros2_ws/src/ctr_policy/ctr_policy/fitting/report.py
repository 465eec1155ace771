"""The one-page report of ``python -m ctr_policy.fit``: ``report.md`` and its three figures.

* ``learning_curve.png``: success on training's validation set (stop rule and held to the end) and mean error against
  environment steps, from the run's ``progress.csv``, with the 95 % and 99 % lines;
* ``error_distribution.png``: the distribution (empirical CDF) of the settled final error per
  controller, for both goal samplers, with the evaluation tolerance marked;
* ``workspace_coverage.png``: the workspace-uniform held-out goals seen from above and from the side,
  each coloured by whether the default controller held it within the tolerance.
"""

from __future__ import annotations

import csv
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

FIGURES = ("learning_curve.png", "error_distribution.png", "workspace_coverage.png")


def read_progress(path: Path) -> list[dict]:
    """``progress.csv`` as rows of floats (empty cells as NaN)."""
    with open(path, newline="") as fh:
        return [{k: (float(v) if v not in ("", None) else float("nan")) for k, v in row.items()} for row in csv.DictReader(fh)]


def first_reaching(rows: list[dict], level: float, column: str = "eval_success_rate") -> dict | None:
    """The first evaluation row at or above ``level`` (``env_steps``, ``wall_s``, the rate), or None."""
    for row in rows:
        if row.get(column, float("nan")) >= level:
            return {"env_steps": int(row["env_steps"]), "wall_s": float(row["wall_s"]), "rate": float(row[column])}
    return None


def plot_learning_curve(rows: list[dict], path: Path, title: str) -> None:
    steps = np.array([r["env_steps"] for r in rows]) / 1e3
    mark = {"marker": "o"} if len(rows) < 3 else {}
    fig, ax = plt.subplots(figsize=(7, 4), dpi=110)
    ax.plot(steps, [100 * r["eval_success_rate"] for r in rows], color="tab:blue", label="reached (stop rule)", **mark)
    ax.plot(steps, [100 * r["eval_held_success_rate"] for r in rows], color="tab:green", label="held to the end", **mark)
    for level in (95, 99):
        ax.axhline(level, color="grey", lw=0.8, ls=":")
    ax.set_xlabel("environment steps (thousands)")
    ax.set_ylabel("validation goals within tolerance (%)")
    ax.set_ylim(0, 101)
    ax2 = ax.twinx()
    ax2.plot(steps, [r["eval_mean_error_mm"] for r in rows], color="tab:red", ls="--", label="mean error (mm)", **mark)
    ax2.set_ylabel("mean final error (mm)")
    ax2.set_yscale("log")
    lines = ax.get_lines()[:2] + ax2.get_lines()
    ax.legend(lines, [line.get_label() for line in lines], loc="center right", fontsize=8)
    ax.set_title(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_error_distribution(results: dict, tolerance_mm: float, path: Path) -> None:
    """``results[sampler][controller]`` holds ``per_goal.held_error_mm``."""
    samplers = list(results)
    fig, axes = plt.subplots(1, len(samplers), figsize=(5 * len(samplers), 3.8), dpi=110, squeeze=False)
    for ax, sampler in zip(axes[0], samplers):
        for controller, result in results[sampler].items():
            errors = np.sort(np.maximum(np.asarray(result["per_goal"]["held_error_mm"]), 1e-4))
            share = np.arange(1, len(errors) + 1) / len(errors) * 100
            ax.step(errors, share, where="post", label=f"{controller} (held {100 * result['held_success_rate']:.1f} %)")
        ax.axvline(tolerance_mm, color="grey", ls=":", lw=1)
        ax.set_xscale("log")
        ax.set_xlabel("settled final error (mm; 1e-4 = exact)")
        ax.set_ylabel("goals with a smaller error (%)")
        ax.set_ylim(0, 101)
        ax.set_title(f"{sampler} goals", fontsize=10)
        ax.legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def plot_workspace_coverage(result: dict, tolerance_mm: float, path: Path, title: str) -> None:
    goals = np.asarray(result["per_goal"]["goal_m"]) * 1e3
    held = np.asarray(result["per_goal"]["held_error_mm"]) <= tolerance_mm
    fig, axes = plt.subplots(1, 2, figsize=(9, 4), dpi=110)
    for ax, (i, j, xl, yl) in zip(axes, ((0, 1, "x (mm)", "y (mm)"), (0, 2, "x (mm)", "z (mm)"))):
        ax.scatter(goals[held, i], goals[held, j], s=4, c="tab:green", label=f"held within {tolerance_mm:g} mm ({held.sum()})")
        ax.scatter(goals[~held, i], goals[~held, j], s=14, c="tab:red", marker="x", label=f"missed ({(~held).sum()})")
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
        ax.set_aspect("equal", adjustable="datalim")
        ax.legend(fontsize=7, loc="upper right")
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _pct(value: float) -> str:
    return f"{100 * value:.1f} %"


def write_report(out: Path, summary: dict, rows: list[dict], results: dict) -> Path:
    """Figures and ``report.md`` in ``out``; the path of the markdown."""
    tol = summary["tolerance_mm"]
    default = summary["default_controller"]
    plot_learning_curve(rows, out / FIGURES[0], f"{Path(summary['tubes_file']).name}: {summary['recipe']} (training's validation set)")
    plot_error_distribution(results, tol, out / FIGURES[1])
    plot_workspace_coverage(results["workspace"][default], tol, out / FIGURES[2],
                            f"workspace-uniform held-out goals, {default}")
    lines = [
        f"# Fit report: {summary['tubes_file']}",
        "",
        f"Made by `{summary['command']}` on {summary['finished_utc']}.",
        "",
        "## Tubes",
        "",
        "| tube | length (mm) | curvature (1/m) | straight (mm) |",
        "| --- | --- | --- | --- |",
    ]
    for i, t in enumerate(summary["tubes"]["tubes"]):
        lines.append(f"| {i + 1} {t.get('name', '')} | {t['length_m'] * 1e3:.1f} | {t['curvature_per_m']:.2f} | {t.get('straight_length_m', 0.0) * 1e3:.1f} |")
    lines += [""] + [f"- {w}" for w in summary["tube_warnings"]] + ["", "## Training", ""]
    t = summary["training"]
    lines += [
        f"- {summary['recipe_note']}",
        f"- {t['env_steps']} environment steps, {t['updates']} updates, {t['wall_s']:.0f} s of wall time "
        f"({t['threads']} torch thread(s); the wall time depends on the machine and its load)",
    ]
    for level in ("95", "99"):
        hit = t["first_at"].get(level)
        lines.append(f"- first evaluation >= {level} % (stop rule, {t['eval_goals']} goals of the validation seed): "
                     + (f"{hit['env_steps']} steps, {hit['wall_s']:.0f} s" if hit else "not reached"))
    lines += ["", f"![learning curve]({FIGURES[0]})", "",
              f"## Held-out goals (seed {summary['eval_seed']}, {summary['eval_goals']} goals per sampler, tolerance {tol:g} mm)", "",
              "Reached: the first step within tolerance ends the episode (stop rule). Held: the controller keeps acting for "
              "the whole episode and the final error counts (settled).", "",
              "| goals | controller | reached | held | settled median (mm) | settled p95 (mm) |", "| --- | --- | --- | --- | --- | --- |"]
    for sampler, per in results.items():
        for controller, r in per.items():
            name = f"**{controller}** (default)" if controller == default else controller
            lines.append(f"| {sampler} | {name} | {_pct(r['success_rate'])} | {_pct(r['held_success_rate'])} | "
                         f"{r['held_median_error_mm']:.3f} | {r['held_p95_error_mm']:.3f} |")
    lines += ["", f"![error distribution]({FIGURES[1]})", "", f"![workspace coverage]({FIGURES[2]})", "",
              "## Run it", "", "The policy: `" + summary["policy"] + "`", "", "```bash", *summary["run_commands"], "```", ""]
    path = out / "report.md"
    path.write_text("\n".join(lines))
    return path
