"""``experiments report GRID.yaml``: every figure and table of the paper's study from a trained grid.

Writes PNG + CSV into ``--out`` (default ``results/``):

* ``fig3_goal_sampling``: 10,000 joint-uniform goals against 10,000 workspace-uniform ones (the
  sampling bias of Fig. 3), per tube set;
* ``fig4_workspace``: each robot at full extension with all rotations 0 and 180 degrees, over
  its workspace (Fig. 4);
* ``fig5_learning``: evaluation success rate and mean error against training steps per
  exploration type, mean and min-max band over seeds (Fig. 5);
* ``fig6_tolerance``: stop-at-first-success mean/std error and success rate against the
  evaluation tolerance 0.2-2 mm per type (Fig. 6);
* ``table3_tracking``: circle, square and triangle per tube set and type (mean over seeds; with
  waypoints reached and the error settled on the last waypoint) beside the paper's Table 3, and
  ``fig7_tracking``: the followed paths of every type (seed of the grid's first seed);
* ``fig8_q_values``: the critic's Q(s, mu(s), g) at achieved goals of the replay buffer, type 1
  against type 4, normalised to [0, 1] (Fig. 8);
* ``curriculum``: constant / linear / exponential tolerance schedules, learning curves and
  final figures with seeds;
* ``cells.csv``: one row per cell (final held-out figures, wall time), and ``summary.md``.
"""

from __future__ import annotations

import csv
import json
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

from ctr_policy.experiments.grid import Cell, Grid

TYPE_COLOURS = {"type1": "tab:blue", "type2": "tab:orange", "type3": "tab:purple", "type4": "tab:green"}
SCHEDULE_COLOURS = {"constant": "tab:red", "linear": "tab:olive", "exponential": "tab:green"}
# Table 3 of the paper: (mean, std) mm per tube count, type and shape.
PAPER_TABLE3 = {
    2: {"type1": {"circle": (2.29, 1.09), "square": (4.35, 1.14), "triangle": (3.10, 0.80)},
        "type2": {"circle": (0.82, 0.27), "square": (1.03, 0.48), "triangle": (1.10, 0.40)},
        "type3": {"circle": (0.60, 1.21), "square": (0.34, 0.07), "triangle": (1.19, 0.92)},
        "type4": {"circle": (0.68, 0.37), "square": (0.31, 0.11), "triangle": (0.99, 0.91)}},
    3: {"type1": {"circle": (4.21, 2.31), "square": (4.21, 3.42), "triangle": (4.21, 6.47)},
        "type2": {"circle": (0.59, 0.59), "square": (1.84, 0.52), "triangle": (0.85, 0.19)},
        "type3": {"circle": (2.55, 1.32), "square": (2.50, 1.26), "triangle": (0.37, 0.15)},
        "type4": {"circle": (0.33, 0.12), "square": (0.40, 0.17), "triangle": (0.59, 0.07)}},
    4: {"type1": {"circle": (2.27, 0.83), "square": (2.95, 0.86), "triangle": (1.72, 1.05)},
        "type2": {"circle": (1.57, 0.98), "square": (1.24, 0.62), "triangle": (1.22, 0.68)},
        "type3": {"circle": (0.54, 0.17), "square": (0.39, 0.06), "triangle": (0.66, 0.40)},
        "type4": {"circle": (0.32, 0.07), "square": (1.23, 0.69), "triangle": (0.69, 0.26)}},
}
# Fig. 5 of the paper, read from its text: final success rates per type.
PAPER_FIG5_TEXT = "type 1 about 60 % (2 and 3 tubes) and 70 % (4 tubes); type 2 95-99 %; types 3 and 4 >= 95 % (2 M steps, constant 1 mm)"
SHAPES = ("circle", "square", "triangle")


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _write_csv(path: Path, rows: list[dict]) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    fields: list[str] = []
    for r in rows:
        fields += [k for k in r if k not in fields]
    with open(path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    return path


def _save(plt, fig, png: Path, dpi: int = 90) -> Path:
    fig.tight_layout()
    fig.savefig(png, dpi=dpi)
    plt.close(fig)
    return png


def _progress(grid: Grid, cell: Cell) -> list[dict]:
    path = grid.cell_dir(cell) / "progress.csv"
    if not path.exists():
        return []
    with open(path) as fh:
        return list(csv.DictReader(fh))


# ----------------------------------------------------------------------------- Fig. 3 and 4
def fig3_goal_sampling(out: Path, tube_sets=("paper2", "paper3", "paper4"), count: int = 10_000, seed: int = 3) -> list[Path]:
    from ctr_policy.evaluation.goal_sampling import sample_goals

    plt = _plt()
    fig, axes = plt.subplots(len(tube_sets), 3, figsize=(13, 4 * len(tube_sets)), squeeze=False)
    rows = []
    for i, tubes in enumerate(tube_sets):
        joint = sample_goals("joint", tubes, count, np.random.default_rng([seed, i])) * 1e3
        workspace = sample_goals("workspace", tubes, count, np.random.default_rng([seed, i, 1])) * 1e3
        for j, (name, pts) in enumerate((("joint-uniform", joint), ("workspace-uniform", workspace))):
            ax = axes[i, j]
            ax.scatter(np.hypot(pts[:, 0], pts[:, 1]), pts[:, 2], s=1, alpha=0.25)
            ax.set(title=f"{tubes}: {count} {name} goals", xlabel="radial distance from the axis (mm)", ylabel="z (mm)")
            radius = np.hypot(pts[:, 0], pts[:, 1])
            rows.append({"tubes": tubes, "sampler": name, "goals": count, "median_radius_mm": float(np.median(radius)),
                         "median_z_mm": float(np.median(pts[:, 2])), "share_within_10mm_of_axis": float(np.mean(radius < 10.0))})
        ax = axes[i, 2]
        bins = np.linspace(0, max(np.hypot(joint[:, 0], joint[:, 1]).max(), 1.0), 40)
        ax.hist(np.hypot(joint[:, 0], joint[:, 1]), bins=bins, alpha=0.6, label="joint-uniform")
        ax.hist(np.hypot(workspace[:, 0], workspace[:, 1]), bins=bins, alpha=0.6, label="workspace-uniform")
        ax.set(title=f"{tubes}: radial distribution", xlabel="radial distance (mm)", ylabel="goals")
        ax.legend()
    png = _save(plt, fig, out / "fig3_goal_sampling.png")
    return [png, _write_csv(out / "fig3_goal_sampling.csv", rows)]


def fig4_workspace(out: Path, tube_sets=("paper2", "paper3", "paper4"), seed: int = 4) -> list[Path]:
    from ctr_sim.core.kinematics import backbone_points, sample_joints, tip_positions
    from ctr_sim.core.tubes import resolve_tubes

    plt = _plt()
    fig, axes = plt.subplots(1, len(tube_sets), figsize=(5 * len(tube_sets), 5), squeeze=False)
    rows = []
    for i, name in enumerate(tube_sets):
        tubes = resolve_tubes(name)
        n = tubes.n_tubes
        alpha, beta = sample_joints(tubes, np.random.default_rng([seed, i]), 20_000)
        tips = tip_positions(tubes, alpha, beta) * 1e3
        ax = axes[0, i]
        ax.scatter(tips[:, 0], tips[:, 2], s=1, alpha=0.08, color="grey", label="workspace (tips of 20k joint draws)")
        for rotation_deg, colour in ((0.0, "tab:blue"), (180.0, "tab:red")):
            pts = backbone_points(tubes, np.full(n, np.deg2rad(rotation_deg)), np.zeros(n)) * 1e3
            ax.plot(pts[:, 0], pts[:, 2], color=colour, lw=2.5, label=f"full extension, rotations {rotation_deg:.0f} deg")
        ax.set(title=f"{name}: {n} tubes", xlabel="x (mm)", ylabel="z (mm)", aspect="equal")
        ax.legend(fontsize=7, loc="lower left")
        rows.append({"tubes": name, "tip_x_range_mm": float(np.ptp(tips[:, 0])), "tip_z_max_mm": float(tips[:, 2].max()),
                     "tip_z_min_mm": float(tips[:, 2].min())})
    png = _save(plt, fig, out / "fig4_workspace.png")
    return [png, _write_csv(out / "fig4_workspace.csv", rows)]


# ----------------------------------------------------------------------------- learning curves
def _curves(grid: Grid, cells: list[Cell], group_field: str) -> dict:
    """{(tubes, group value): [(steps array, success array, error array), ...per seed]}."""
    out = defaultdict(list)
    for cell in cells:
        rows = _progress(grid, cell)
        if not rows:
            continue
        steps = np.array([float(r["env_steps"]) for r in rows])
        out[(cell.value("tubes"), cell.value(group_field))].append(
            (steps, np.array([float(r["eval_success_rate"]) for r in rows]), np.array([float(r["eval_mean_error_mm"]) for r in rows]), cell))
    return out


def _band(ax, runs, index: int, colour: str, label: str, style: str = "-"):
    length = min(len(r[0]) for r in runs)
    steps = runs[0][0][:length]
    values = np.stack([r[index][:length] for r in runs])
    ax.plot(steps, values.mean(0), style, color=colour, label=f"{label} (n={len(runs)})")
    if len(runs) > 1:
        ax.fill_between(steps, values.min(0), values.max(0), color=colour, alpha=0.15)


def fig5_learning(grid: Grid, cells: list[Cell], out: Path, group_field: str = "noise_type", colours=TYPE_COLOURS, stem: str = "fig5_learning") -> list[Path]:
    plt = _plt()
    curves = _curves(grid, cells, group_field)
    tube_sets = sorted({k[0] for k in curves})
    fig, axes = plt.subplots(2, len(tube_sets), figsize=(max(5 * len(tube_sets), 8), 8), squeeze=False)
    rows = []
    for j, tubes in enumerate(tube_sets):
        for group, colour in colours.items():
            runs = curves.get((tubes, group))
            if not runs:
                continue
            _band(axes[0, j], runs, 1, colour, group)
            _band(axes[1, j], runs, 2, colour, group, "--")
            for steps, success, error, cell in runs:
                for s, a, e in zip(steps, success, error):
                    rows.append({"tubes": tubes, group_field: group, "seed": cell.value("seed"), "env_steps": int(s),
                                 "eval_success_rate": a, "eval_mean_error_mm": e})
        axes[0, j].set(title=f"{tubes}: evaluation success at 1 mm", xlabel="training steps", ylabel="success rate", ylim=(0, 1))
        axes[1, j].set(title=f"{tubes}: evaluation mean error", xlabel="training steps", ylabel="mean final error (mm)", yscale="log")
        axes[0, j].legend(fontsize=8)
    fig.suptitle("mean over seeds, band = min-max over seeds (held-out evaluation set of each run)")
    png = _save(plt, fig, out / f"{stem}.png")
    return [png, _write_csv(out / f"{stem}.csv", rows)]


# ----------------------------------------------------------------------------- final evaluations
def evaluations(grid: Grid, cells: list[Cell], tolerances_mm, goals: int, seed: int) -> dict[str, dict]:
    from tqdm import tqdm

    from ctr_policy.experiments.cell_eval import evaluate_cell

    done = [c for c in cells if grid.is_done(c)]
    result = {}
    for cell in tqdm(done, desc="final evaluations", unit="cell", file=sys.stderr):
        result[cell.key] = evaluate_cell(grid.cell_dir(cell), tolerances_mm, goals, seed)
    return result


def _group(cells: list[Cell], field: str) -> dict:
    groups = defaultdict(list)
    for cell in cells:
        groups[(cell.value("tubes"), cell.value(field))].append(cell)
    return groups


def fig6_tolerance(cells: list[Cell], evals: dict, out: Path) -> list[Path]:
    plt = _plt()
    groups = _group([c for c in cells if c.key in evals], "noise_type")
    tube_sets = sorted({k[0] for k in groups})
    fig, axes = plt.subplots(2, len(tube_sets), figsize=(max(5 * len(tube_sets), 8), 8), squeeze=False)
    rows = []
    for j, tubes in enumerate(tube_sets):
        for noise, colour in TYPE_COLOURS.items():
            members = groups.get((tubes, noise))
            if not members:
                continue
            per = [evals[c.key]["joint"]["per_tolerance"] for c in members]
            tol = np.array([r["tolerance_mm"] for r in per[0]])
            mean = np.array([[r["mean_error_mm"] for r in p] for p in per])
            std = np.array([[r["std_error_mm"] for r in p] for p in per])
            success = np.array([[r["success_rate"] for r in p] for p in per])
            m, sd = mean.mean(0), std.mean(0)  # the lower bar stops at 0 mm (errors are >= 0)
            axes[0, j].errorbar(tol, m, yerr=[np.minimum(m, sd), sd], color=colour, marker="o", ms=3, capsize=2, label=f"{noise} (n={len(per)})")
            axes[1, j].plot(tol, success.mean(0), color=colour, marker="o", ms=3, label=noise)
            for k, t in enumerate(tol):
                rows.append({"tubes": tubes, "noise_type": noise, "seeds": len(per), "tolerance_mm": float(t),
                             "mean_error_mm": float(mean[:, k].mean()), "std_error_mm": float(std[:, k].mean()),
                             "mean_error_seed_spread_mm": float(np.ptp(mean[:, k])), "success_rate": float(success[:, k].mean()),
                             "success_rate_min": float(success[:, k].min()), "success_rate_max": float(success[:, k].max())})
        axes[0, j].set(title=f"{tubes}: final error vs evaluation tolerance", xlabel="evaluation tolerance (mm)", ylabel="mean +- std final error (mm)")
        axes[1, j].set(title=f"{tubes}: success vs evaluation tolerance", xlabel="evaluation tolerance (mm)", ylabel="success rate", ylim=(0, 1.02))
        axes[0, j].legend(fontsize=8)
    fig.suptitle("stop at first success (the paper's rule); mean over seeds")
    png = _save(plt, fig, out / "fig6_tolerance.png")
    return [png, _write_csv(out / "fig6_tolerance.csv", rows)]


def table3_tracking(cells: list[Cell], evals: dict, out: Path) -> tuple[list[Path], list[dict]]:
    groups = _group([c for c in cells if c.key in evals], "noise_type")
    rows = []
    for (tubes, noise), members in sorted(groups.items()):
        n = int(str(tubes)[-1])
        for shape in SHAPES:
            shape_rows = [next(r for r in evals[c.key]["shapes"] if r["shape"] == shape) for c in members]
            means = np.array([r["mean_mm"] for r in shape_rows])
            paper = PAPER_TABLE3.get(n, {}).get(noise, {}).get(shape, (float("nan"), float("nan")))
            rows.append({"tubes": tubes, "noise_type": noise, "shape": shape, "seeds": len(members),
                         "mean_mm": float(means.mean()), "mean_mm_min": float(means.min()), "mean_mm_max": float(means.max()),
                         "std_mm": float(np.mean([r["std_mm"] for r in shape_rows])),
                         "reached": float(np.mean([r["reached"] for r in shape_rows])), "waypoints": shape_rows[0]["waypoints"],
                         "settled_error_mm": float(np.mean([r["settled_error_mm"] for r in shape_rows])),
                         "paper_mean_mm": paper[0], "paper_std_mm": paper[1]})
    md = ["| tubes | type | shape | ours: mean (min-max over seeds) mm | ours: std mm | waypoints reached (of) | settled mm | paper mean / std mm |",
          "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        md.append(f"| {r['tubes']} | {r['noise_type']} | {r['shape']} | {r['mean_mm']:.2f} ({r['mean_mm_min']:.2f}-{r['mean_mm_max']:.2f}) | "
                  f"{r['std_mm']:.2f} | {r['reached']:.1f} ({r['waypoints']}) | {r['settled_error_mm']:.3f} | {r['paper_mean_mm']:.2f} / {r['paper_std_mm']:.2f} |")
    (out / "table3_tracking.md").write_text("\n".join(md) + "\n")
    return [_write_csv(out / "table3_tracking.csv", rows), out / "table3_tracking.md"], rows


def table3_best(rows: list[dict], baselines: dict, out: Path) -> list[Path]:
    """Per tube set and shape: the paper's best type against our best grid type (mean over seeds),
    the shipped policy and the Jacobian baseline; 'beaten' needs a lower mean error and every
    waypoint reached."""
    table, md = [], ["| tubes | shape | paper best: type, mean mm | ours, best grid type: mean (min-max) mm, reached, settled mm | beaten | "
                     "shipped policy: mean mm, reached, settled mm | beaten | Jacobian: mean mm, reached, settled mm |",
                     "|---|---|---|---|---|---|---|---|"]
    for tubes in sorted({r["tubes"] for r in rows}):
        n = int(str(tubes)[-1])
        for shape in SHAPES:
            paper_type, (paper_mean, _) = min(((t, v[shape]) for t, v in PAPER_TABLE3[n].items()), key=lambda kv: kv[1][0])
            ours = min((r for r in rows if r["tubes"] == tubes and r["shape"] == shape), key=lambda r: r["mean_mm"])
            shipped = next(x for x in baselines["rows"][f"shipped:{tubes}"]["shapes"] if x["shape"] == shape)
            jac = next(x for x in baselines["rows"][f"jacobian:{tubes}"]["shapes"] if x["shape"] == shape)
            ours_beats = ours["mean_mm"] < paper_mean and ours["reached"] == ours["waypoints"]
            shipped_beats = shipped["mean_mm"] < paper_mean and shipped["reached"] == shipped["waypoints"]
            table.append({"tubes": tubes, "shape": shape, "paper_best_type": paper_type, "paper_best_mean_mm": paper_mean,
                          "grid_best_type": ours["noise_type"], "grid_best_mean_mm": ours["mean_mm"], "grid_best_reached": ours["reached"],
                          "grid_best_settled_mm": ours["settled_error_mm"], "grid_beats_paper": ours_beats,
                          "shipped_mean_mm": shipped["mean_mm"], "shipped_reached": shipped["reached"], "shipped_settled_mm": shipped["settled_error_mm"],
                          "shipped_beats_paper": shipped_beats, "jacobian_mean_mm": jac["mean_mm"], "jacobian_reached": jac["reached"],
                          "jacobian_settled_mm": jac["settled_error_mm"], "waypoints": shipped["waypoints"]})
            md.append(f"| {tubes} | {shape} | {paper_type}, {paper_mean:.2f} | {ours['noise_type']}: {ours['mean_mm']:.2f} ({ours['mean_mm_min']:.2f}-"
                      f"{ours['mean_mm_max']:.2f}), {ours['reached']:.1f}/{ours['waypoints']}, {ours['settled_error_mm']:.3f} | {'yes' if ours_beats else 'no'} | "
                      f"{shipped['mean_mm']:.2f}, {shipped['reached']}/{shipped['waypoints']}, {shipped['settled_error_mm']:.3f} | "
                      f"{'yes' if shipped_beats else 'no'} | {jac['mean_mm']:.2f}, {jac['reached']}/{jac['waypoints']}, {jac['settled_error_mm']:.3f} |")
    (out / "table3_best.md").write_text("\n".join(md) + "\n")
    return [_write_csv(out / "table3_best.csv", table), out / "table3_best.md"]


def baseline_summary(baselines: dict) -> list[str]:
    md = ["| tubes | controller | held-out success at 1 mm | mean error mm | settled success at 1 mm | settled mean / median mm | "
          "workspace goals: success / settled mean mm |", "|---|---|---|---|---|---|---|"]
    for row in baselines["rows"].values():
        one = next(r for r in row["joint"]["per_tolerance"] if abs(r["tolerance_mm"] - 1.0) < 1e-9)
        md.append(f"| {row['tubes']} | {row['controller']} | {100 * one['success_rate']:.1f} % | {one['mean_error_mm']:.2f} | "
                  f"{100 * row['joint']['settled_success_rate_1mm']:.1f} % | {row['joint']['settled_mean_error_mm']:.2f} / "
                  f"{row['joint']['settled_median_error_mm']:.2f} | {100 * row['workspace']['per_tolerance'][0]['success_rate']:.1f} % / "
                  f"{row['workspace']['settled_mean_error_mm']:.2f} |")
    return md


def fig7_tracking(cells: list[Cell], evals: dict, out: Path) -> list[Path]:
    plt = _plt()
    groups = _group([c for c in cells if c.key in evals], "noise_type")
    tube_sets = sorted({k[0] for k in groups})
    pngs = []
    for tubes in tube_sets:
        fig, axes = plt.subplots(len(SHAPES), 4, figsize=(16, 4 * len(SHAPES)), squeeze=False)
        for j, noise in enumerate(TYPE_COLOURS):
            members = sorted(groups.get((tubes, noise), []), key=lambda c: c.value("seed"))
            if not members:
                continue
            cell = members[0]
            for i, shape in enumerate(SHAPES):
                r = next(r for r in evals[cell.key]["shapes"] if r["shape"] == shape)
                target, followed = np.asarray(r["target_m"]) * 1e3, np.asarray(r["followed_m"]) * 1e3
                ax = axes[i, j]
                ax.plot(*np.vstack([target, target[:1]])[:, :2].T, color="tab:green", lw=1.5, label="desired")
                if len(followed):
                    ax.plot(followed[:, 0], followed[:, 1], color="tab:red", lw=1, marker=".", ms=2, label="followed")
                ax.set(title=f"{noise} seed {cell.value('seed')}: {shape}, mean {r['mean_mm']:.2f} mm, {r['reached']}/{r['waypoints']}",
                       xlabel="x (mm)", ylabel="y (mm)", aspect="equal")
                ax.title.set_fontsize(8)
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"{tubes}: trajectories per exploration type (Fig. 7)")
        pngs.append(_save(plt, fig, out / f"fig7_tracking_{tubes}.png", dpi=80))
    return pngs


def fig8_q_values(grid: Grid, cells: list[Cell], out: Path, types=("type1", "type4"), tubes: str = "paper2", points: int = 20_000) -> list[Path]:
    """Q(s, mu(s), g) of each type's first-seed critic at achieved goals of its own replay buffer."""
    import torch

    from ctr_policy.learning.train import Trainer

    plt = _plt()
    chosen = []
    for noise in types:
        members = sorted([c for c in cells if c.value("noise_type") == noise and c.value("tubes") == tubes and grid.is_done(c)],
                         key=lambda c: c.value("seed"))
        if members:
            chosen.append(members[0])
    if not chosen:
        return []
    fig = plt.figure(figsize=(6 * len(chosen), 5))
    rows = []
    for k, cell in enumerate(chosen):
        stored = json.loads((grid.cell_dir(cell) / "config.json").read_text())
        trainer = Trainer(type(cell.config)(**{**stored, "out_dir": str(grid.cell_dir(cell)), "resume": True, "progress": False}))
        if not trainer.load_checkpoint():
            continue
        batch = trainer.buffer.sample(points, trainer.tolerance_m)
        with torch.no_grad():
            x = trainer.agent.features(torch.from_numpy(batch.obs), torch.from_numpy(batch.goal))
            q = trainer.agent.critic(x, trainer.agent.actor(x)).numpy().reshape(-1)
        q01 = (q - q.min()) / max(float(np.ptp(q)), 1e-12)
        tips = batch.achieved * 1e3 if hasattr(batch, "achieved") else batch.obs[:, -3:] * 1e3
        ax = fig.add_subplot(1, len(chosen), k + 1, projection="3d")
        sc = ax.scatter(tips[:, 0], tips[:, 1], tips[:, 2], c=q01, cmap="viridis", s=1)
        ax.set(title=f"{tubes} {cell.value('noise_type')} seed {cell.value('seed')}: Q normalised", xlabel="x (mm)", ylabel="y (mm)", zlabel="z (mm)")
        fig.colorbar(sc, ax=ax, shrink=0.6)
        rows.append({"cell": cell.key, "noise_type": cell.value("noise_type"), "points": points, "q_min": float(q.min()), "q_max": float(q.max()),
                     "q_std": float(q.std()), "q01_std": float(q01.std()), "explored_radius_max_mm": float(np.hypot(tips[:, 0], tips[:, 1]).max()),
                     "explored_z_max_mm": float(tips[:, 2].max())})
    png = _save(plt, fig, out / "fig8_q_values.png")
    return [png, _write_csv(out / "fig8_q_values.csv", rows)]


# ----------------------------------------------------------------------------- tables
def cell_rows(grid: Grid, cells: list[Cell], evals: dict) -> list[dict]:
    rows = []
    for cell in cells:
        summary = grid.summary(cell) if grid.is_done(cell) else {}
        e = evals.get(cell.key)
        one = next((r for r in e["joint"]["per_tolerance"] if abs(r["tolerance_mm"] - 1.0) < 1e-9), {}) if e else {}
        rows.append({"cell": cell.key, "blocks": "+".join(cell.blocks), "tubes": cell.value("tubes"), "noise_type": cell.value("noise_type"),
                     "tolerance_schedule": cell.value("tolerance_schedule"), "seed": cell.value("seed"), "env_steps": summary.get("env_steps", ""),
                     "wall_s": summary.get("wall_s", ""), "train_eval_success_rate": summary.get("success_rate", ""),
                     "heldout_success_rate_1mm": one.get("success_rate", ""), "heldout_mean_error_mm": one.get("mean_error_mm", ""),
                     "settled_success_rate_1mm": e["joint"]["settled_success_rate_1mm"] if e else "",
                     "settled_mean_error_mm": e["joint"]["settled_mean_error_mm"] if e else "",
                     "settled_median_error_mm": e["joint"]["settled_median_error_mm"] if e else "",
                     "workspace_success_rate_1mm": e["workspace"]["per_tolerance"][0]["success_rate"] if e else "",
                     "workspace_settled_mean_error_mm": e["workspace"]["settled_mean_error_mm"] if e else ""})
    return rows


def summary_table(rows: list[dict], field: str, block_rows: list[dict]) -> list[str]:
    groups = defaultdict(list)
    for r in block_rows:
        if r["heldout_success_rate_1mm"] != "":
            groups[(r["tubes"], r[field])].append(r)
    md = [f"| tubes | {field} | seeds | held-out success at 1 mm, mean (min-max) | mean error mm | settled success at 1 mm "
          "| settled mean / median mm | workspace goals: success / settled mean mm | wall s per run |",
          "|---|---|---|---|---|---|---|---|---|"]
    for (tubes, value), members in sorted(groups.items()):
        def stat(key):
            return np.array([float(m[key]) for m in members])
        s = stat("heldout_success_rate_1mm")
        md.append(f"| {tubes} | {value} | {len(members)} | {100 * s.mean():.1f} % ({100 * s.min():.1f}-{100 * s.max():.1f}) | "
                  f"{stat('heldout_mean_error_mm').mean():.2f} | {100 * stat('settled_success_rate_1mm').mean():.1f} % | "
                  f"{stat('settled_mean_error_mm').mean():.2f} / {stat('settled_median_error_mm').mean():.2f} | "
                  f"{100 * stat('workspace_success_rate_1mm').mean():.1f} % / {stat('workspace_settled_mean_error_mm').mean():.2f} | "
                  f"{stat('wall_s').mean():.0f} |")
    return md


def report(grid: Grid, out_dir: str, goals: int = 500, only=None) -> int:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    settings = grid.report
    tolerances = settings.get("tolerances_mm", [0.2, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0])
    seed = int(settings.get("eval_seed", 7))
    exploration = grid.block_cells(settings.get("exploration_block", next(iter(grid.blocks))))
    curriculum = [c for b in settings.get("curriculum_blocks", []) for c in grid.block_cells(b)]
    cells = grid.cells()
    want = set(only or ["fig3", "fig4", "fig5", "fig6", "table3", "fig7", "fig8", "curriculum", "cells"])
    written: list[Path] = []
    if "fig3" in want:
        written += fig3_goal_sampling(out)
    if "fig4" in want:
        written += fig4_workspace(out)
    if "fig5" in want:
        written += fig5_learning(grid, exploration, out)
    evals = evaluations(grid, cells, tolerances, goals, seed) if want & {"fig6", "table3", "fig7", "curriculum", "cells"} else {}
    if "fig6" in want:
        written += fig6_tolerance(exploration, evals, out)
    baselines = {}
    if want & {"table3", "cells"}:
        from ctr_policy.experiments.cell_eval import evaluate_baselines

        beside = exploration if "exploration_block" in settings else cells  # a grid without an exploration study: all its tube sets
        tube_sets = sorted({c.value("tubes") for c in beside if str(c.value("tubes")).startswith("paper")})
        baselines = evaluate_baselines(out / "baselines_eval.json", tube_sets, tolerances, goals, seed)
    if "table3" in want:
        paths, table_rows = table3_tracking(exploration, evals, out)
        written += paths + (table3_best(table_rows, baselines, out) if table_rows else [])
    if "fig7" in want:
        written += fig7_tracking(exploration, evals, out)
    if "fig8" in want:
        written += fig8_q_values(grid, exploration, out, tuple(settings.get("q_value_types", ("type1", "type4"))))
    rows = cell_rows(grid, cells, evals) if evals else []
    if "curriculum" in want and curriculum:
        unique = list({c.key: c for c in curriculum}.values())
        written += fig5_learning(grid, unique, out, "tolerance_schedule", SCHEDULE_COLOURS, "curriculum_learning")
        keys = {c.key for c in unique}
        md = summary_table(rows, "tolerance_schedule", [r for r in rows if r["cell"] in keys])
        (out / "curriculum.md").write_text("\n".join(md) + "\n")
        written.append(out / "curriculum.md")
    if "cells" in want and rows:
        written.append(_write_csv(out / "cells.csv", rows))
        keys = {c.key for c in exploration}
        md = [f"# {grid.name}: held-out evaluation of every finished cell", "",
              f"Held-out set: seed {seed}, {goals} goals; success at 1 mm with the paper's stop-at-first-success rule, "
              "settled = the policy acts for the whole episode and the error after the last step counts; workspace goals: uniform over "
              "the reachable volume (ctr_policy.evaluation.goal_sampling).", ""]
        if "exploration_block" in settings:  # an exploration study: its block by type, beside the paper's text
            md += ["## Exploration types", ""] + summary_table(rows, "noise_type", [r for r in rows if r["cell"] in keys])
            md += ["", f"Paper (Fig. 5 text): {PAPER_FIG5_TEXT}."]
        else:  # a screening grid (one option per block): every block by its seeds
            md += ["## By block", ""] + summary_table(rows, "blocks", rows)
        md += ["", "## Baselines on the same goals", ""]
        md += baseline_summary(baselines) if baselines else ["(not evaluated)"]
        (out / "summary.md").write_text("\n".join(md) + "\n")
        written.append(out / "summary.md")
    for path in written:
        print(path)
    return 0
