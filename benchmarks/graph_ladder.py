"""The sim-to-real ladder over the ROS graph (issue #31): the paper's shapes tracked by sim_node + policy_node.

    python benchmarks/graph_ladder.py [--tubes paper3] [--rungs 0,2,4] [--shapes circle,square,triangle]
        [--out runs/graph_ladder] [--plant-seed 1] [--noise-seed 1]

For each rung, controller and shape it runs ``scripts/demo_policy.py`` (installed sim_node and
policy_node as processes, ``follow_path`` of 100 waypoints at 1 mm, then a settle on the last one)
with the rung's plant as sim_node parameters: rung 0 dominant stiffness; rung 2 ``model:=cosserat``;
rung 3 the Cosserat robot "as built" (the tubes of ``ctr_policy.evaluation.ladder.rung_plant_tubes``,
+-5 % diameters, E, G and curvature, ``--plant-seed``) written to a YAML that only sim_node reads;
rung 4 rung 3 plus 0.8 mm tracker and 1 degree encoder noise on what sim_node publishes
(``tip_noise_m``, ``joint_noise_rad``). The scores are on the true tip (``true_tip_pose``) beside the
measured one. Writes ``runs.json`` (every run's result), ``table.md`` and ``graph_ladder.png``
(committed copies: results/graph_ladder/, docs/figures/cosserat/graph_ladder.png).
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
POLICIES = ROOT / "ros2_ws" / "src" / "ctr_policy" / "policies"
RUNG_NOISE = {"tip_noise_m": 0.0008, "joint_noise_rad": round(math.radians(1.0), 6)}


def controllers(tubes: str, rung: str, cosserat_policy: str = "") -> list[tuple[str, str, str, dict]]:
    """(label, controller, policy file, policy_node parameters) of each controller run on ``rung``; the Cosserat-trained
    policy is ``cosserat_policy``, else the shipped ``policies/<tubes>_cosserat.pt``."""
    dominant = POLICIES / f"{tubes}.pt"
    cosserat = Path(cosserat_policy) if cosserat_policy else POLICIES / f"{tubes}_cosserat.pt"
    rows = [("policy+fine (dominant-stiffness policy)", "policy+fine", str(dominant), {})]
    if rung != "0" and cosserat.exists():
        rows.append(("policy+fine (Cosserat-trained policy)", "policy+fine", str(cosserat), {}))
    if rung != "0":
        rows.append(("jacobian-cosserat", "jacobian-cosserat", "", {}))
    if rung == "4":  # the filter of rung 4 (docs/cosserat.md): hold still and average near the goal
        rows += [(f"{label} + hold-and-average 5", c, p, {"hold_and_average_window": 5}) for label, c, p, _ in rows]
    return rows


def sim_params(tubes: str, rung: str, folder: Path, plant_seed: int, noise_seed: int) -> dict:
    """sim_node's parameters for the rung's plant (a tube file of its own from rung 3 on)."""
    if rung == "0":
        return {}
    params = {"model": "cosserat"}
    if rung in ("3", "4"):
        from ctr_policy.evaluation.ladder import rung_plant_tubes, rungs
        from ctr_sim.core.tubes import resolve_tubes

        plant = rung_plant_tubes(rungs()["3"], resolve_tubes(tubes), plant_seed)
        path = folder / f"{tubes}_as_built_seed{plant_seed}.yaml"
        path.write_text(yaml.safe_dump(plant.to_dict(), sort_keys=False))
        params["tubes"] = str(path)
    if rung == "4":
        params.update(RUNG_NOISE, noise_seed=noise_seed)
    return params


def repo_relative(value):
    """``value`` with this checkout's root removed from paths, so that a committed runs.json names no machine's folders."""
    return value.replace(f"{ROOT}/", "") if isinstance(value, str) else value


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tubes", default="paper3")
    parser.add_argument("--rungs", default="0,2,4")
    parser.add_argument("--shapes", default="circle,square,triangle")
    parser.add_argument("--out", default=str(ROOT / "runs" / "graph_ladder"))
    parser.add_argument("--cosserat-policy", default="", help="the Cosserat-trained policy file (default: the shipped "
                        "policies/<tubes>_cosserat.pt; the figures of 2026-12-25 used policies/paper3_cosserat_2026-12-24.pt)")
    parser.add_argument("--plant-seed", type=int, default=1, help="seed of the rung-3 manufacturing draw (the ladder's default)")
    parser.add_argument("--noise-seed", type=int, default=1)
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    runs_path = out / "runs.json"
    runs = json.loads(runs_path.read_text()) if runs_path.exists() else []
    done = {(r["rung"], r["label"], r["shape"]) for r in runs}
    for rung in args.rungs.split(","):
        params = sim_params(args.tubes, rung, out, args.plant_seed, args.noise_seed)
        for label, controller, policy, policy_params in controllers(args.tubes, rung, args.cosserat_policy):
            for shape in args.shapes.split(","):
                if (rung, label, shape) in done:
                    continue
                run_dir = out / "runs" / f"rung{rung}-{controller}-{Path(policy).stem or 'none'}-{'ha' if policy_params else 'raw'}-{shape}"
                cmd = [sys.executable, str(ROOT / "scripts" / "demo_policy.py"), "--tubes", args.tubes, "--shape", shape,
                       "--controller", controller, "--out", str(run_dir), "--timeout-s", "400"]
                cmd += ["--policy", policy] if policy else []
                cmd += [a for k, v in params.items() for a in ("--sim-param", f"{k}={v}")]
                cmd += [a for k, v in policy_params.items() for a in ("--policy-param", f"{k}={v}")]
                print(f"rung {rung}, {label}, {shape}", flush=True)
                proc = subprocess.run(cmd, capture_output=True, text=True)
                result = json.loads((run_dir / "result.json").read_text()) if (run_dir / "result.json").exists() else {}
                keep = {k: result.get(k) for k in ("outcome", "waypoints", "followed", "elapsed_s", "mean_mm", "max_mm", "settled_error_mm",
                                                   "true_mean_mm", "true_median_mm", "true_max_mm", "true_within_tolerance",
                                                   "true_settled_error_mm")}
                runs.append({"rung": rung, "label": label, "shape": shape, "exit": proc.returncode,
                             "sim_params": {k: repo_relative(v) for k, v in params.items()},
                             "policy_params": policy_params, "command": repo_relative(" ".join(cmd[1:])), **keep})
                runs_path.write_text(json.dumps(runs, indent=1))
                print("  ", json.dumps(keep), flush=True)
    runs.sort(key=lambda r: r["rung"])  # stable: within a rung, in the order they ran
    (out / "table.md").write_text(table(runs, args))
    plot(runs, out / "graph_ladder.png", args.tubes)
    print((out / "table.md").read_text())
    return 0


def plot(runs: list[dict], path: Path, tubes: str) -> None:
    """Waypoints within 1 mm on the true tip, all shapes together, per rung and controller (a bar each)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rung_names = list(dict.fromkeys(r["rung"] for r in runs))
    labels = list(dict.fromkeys(r["label"] for r in runs))
    fig, ax = plt.subplots(figsize=(10, 4.2))
    width = 0.8 / len(labels)
    for j, label in enumerate(labels):
        xs, ys = [], []
        for i, rung in enumerate(rung_names):
            cell = [r for r in runs if r["rung"] == rung and r["label"] == label and r.get("true_within_tolerance") is not None]
            if cell:
                xs.append(i + (j - (len(labels) - 1) / 2) * width)
                ys.append(100.0 * sum(r["true_within_tolerance"] for r in cell) / sum(r["waypoints"] for r in cell))
        ax.bar(xs, ys, width, label=label)
    ax.set_xticks(range(len(rung_names)), [f"rung {r}" for r in rung_names])
    ax.set_ylabel("waypoints within 1 mm, true tip (%)")
    ax.set_ylim(0, 105)
    ax.set_title(f"{tubes}: the paper's circle, square and triangle over the ROS graph")
    ax.legend(fontsize=7, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _mm(v) -> str:
    return "-" if v is None else f"{v:.2f}"


def table(runs: list[dict], args) -> str:
    lines = [f"Over the ROS graph, {args.tubes}, 100 waypoints per shape at a 1 mm waypoint tolerance, then a settle on the last "
             f"one; true tip = sim_node's `true_tip_pose` (plant seed {args.plant_seed}, noise seed {args.noise_seed}).", "",
             "| rung | controller | shape | waypoints within 1 mm (true tip) | mean error true / measured (mm) | max true (mm) | "
             "settled true / measured (mm) |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in runs:
        within = "-" if r.get("true_within_tolerance") is None else f"{r['true_within_tolerance']} / {r['waypoints']}"
        lines.append(f"| {r['rung']} | {r['label']} | {r['shape']} | {within} | {_mm(r.get('true_mean_mm'))} / {_mm(r.get('mean_mm'))} | "
                     f"{_mm(r.get('true_max_mm'))} | {_mm(r.get('true_settled_error_mm'))} / {_mm(r.get('settled_error_mm'))} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    sys.exit(main())
