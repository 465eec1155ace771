"""Issue #32's benchmark of the one command: ``python -m ctr_policy.fit`` with default flags on tube sets x seeds.

    python benchmarks/fit_tube_sets.py [--sets paper2,paper3,paper4,experiments/tube_sets/random_*.yaml] [--seeds 1,2,3]
        [--out runs/fit_bench] [--table docs/results/fit_bench/table.md] [-- extra fit/training flags]

For each set and seed it runs the fit command (resumable: a finished cell is read, not rerun) into
``<out>/<set>-seed<seed>`` and collects its ``summary.json``: the first in-training evaluation at
>= 95 % and >= 99 % (environment steps: the figure that does not depend on the machine; and wall
seconds, which do), and on the 1000 held-out goals of seed 7 at 1 mm, for both goal samplers, the
policy alone (stop rule), ``policy+fine`` held to the end (the default controller) and the Jacobian
baseline. Paper presets are written to a YAML first (the fit command takes tube files). Writes a
CSV and a markdown table. The targets of #32: >= 99 % (policy, stop rule) and >= 99 % held
(default controller) within 5 minutes, >= 95 % within 50k steps.
"""

from __future__ import annotations

import argparse
import csv
import glob
import json
import subprocess
import sys
from pathlib import Path

import yaml

COLUMNS = ["set", "tubes", "seed", "recipe", "env_steps", "wall_s", "steps_to_95", "wall_s_to_95", "steps_to_99", "wall_s_to_99",
           "joint_policy_reached", "joint_fine_held", "joint_jacobian_held", "workspace_policy_reached", "workspace_fine_held",
           "workspace_jacobian_held"]


def tube_file(spec: str, folder: Path) -> Path:
    if Path(spec).is_file():
        return Path(spec)
    from ctr_sim.core.tubes import resolve_tubes

    path = folder / f"{spec}.yaml"
    folder.mkdir(parents=True, exist_ok=True)
    path.write_text(yaml.safe_dump(resolve_tubes(spec).to_dict(), sort_keys=False))
    return path


def row_of(name: str, seed: int, summary: dict) -> dict:
    t, h = summary["training"], summary["heldout"]
    hit = {lv: t["first_at"].get(lv) or {} for lv in ("95", "99")}
    return {"set": name, "tubes": len(summary["tubes"]["tubes"]), "seed": seed, "recipe": summary["recipe"],
            "env_steps": t["env_steps"], "wall_s": t["wall_s"],
            "steps_to_95": hit["95"].get("env_steps", ""), "wall_s_to_95": hit["95"].get("wall_s", ""),
            "steps_to_99": hit["99"].get("env_steps", ""), "wall_s_to_99": hit["99"].get("wall_s", ""),
            **{f"{s}_policy_reached": h[s]["policy"]["success_rate"] for s in ("joint", "workspace")},
            **{f"{s}_fine_held": h[s]["policy+fine"]["held_success_rate"] for s in ("joint", "workspace")},
            **{f"{s}_jacobian_held": h[s]["jacobian"]["held_success_rate"] for s in ("joint", "workspace")}}


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    extra = argv[argv.index("--") + 1:] if "--" in argv else []
    argv = argv[: argv.index("--")] if "--" in argv else argv
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sets", default="paper2,paper3,paper4,experiments/tube_sets/random_*.yaml")
    parser.add_argument("--seeds", default="1,2,3")
    parser.add_argument("--out", default="runs/fit_bench")
    parser.add_argument("--table", default="", help="markdown table to write (a CSV beside it)")
    args = parser.parse_args(argv)
    out = Path(args.out)
    sets = [p for spec in args.sets.split(",") for p in (sorted(glob.glob(spec)) if "*" in spec else [spec])]
    rows = []
    for spec in sets:
        path = tube_file(spec, out / "tubes")
        for seed in (int(s) for s in args.seeds.split(",")):
            cell = out / f"{path.stem}-seed{seed}"
            if not (cell / "summary.json").exists():
                cmd = [sys.executable, "-m", "ctr_policy.fit", str(path), "--out", str(cell), "--seed", str(seed), "--no-progress", *extra]
                print("running:", " ".join(cmd), flush=True)
                if subprocess.run(cmd).returncode != 0:
                    print(f"{cell}: the fit command failed", file=sys.stderr)
                    continue
            rows.append(row_of(path.stem, seed, json.loads((cell / "summary.json").read_text())))
            print(json.dumps(rows[-1]), flush=True)
    if args.table and rows:
        table = Path(args.table)
        table.parent.mkdir(parents=True, exist_ok=True)
        with open(table.with_suffix(".csv"), "w", newline="") as fh:
            writer = csv.DictWriter(fh, fieldnames=COLUMNS)
            writer.writeheader()
            writer.writerows(rows)
        pct = lambda v: f"{100 * v:.1f} %"  # noqa: E731
        lines = ["| set | tubes | seed | recipe | steps | wall s | first >= 95 % (steps / s) | first >= 99 % (steps / s) | "
                 "joint: policy reached / policy+fine held / Jacobian held | workspace: the same |", "|" + " --- |" * 10]
        for r in rows:
            lines.append(f"| {r['set']} | {r['tubes']} | {r['seed']} | {r['recipe']} | {r['env_steps']} | {r['wall_s']:.0f} | "
                         f"{r['steps_to_95'] or '-'} / {r['wall_s_to_95'] or '-'} | {r['steps_to_99'] or '-'} / {r['wall_s_to_99'] or '-'} | "
                         f"{pct(r['joint_policy_reached'])} / {pct(r['joint_fine_held'])} / {pct(r['joint_jacobian_held'])} | "
                         f"{pct(r['workspace_policy_reached'])} / {pct(r['workspace_fine_held'])} / {pct(r['workspace_jacobian_held'])} |")
        table.write_text("\n".join(lines) + "\n")
        print(f"table: {table}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
