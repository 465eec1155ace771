"""``python -m ctr_policy.robustness``: controllers under model mismatch, tip noise, delay and dropped commands.

For every case the *plant* (the simulated robot that the goals are drawn from and that moves) is
changed, while every controller keeps the nominal model: the policy was trained on the nominal
tubes, the Jacobian baseline differentiates the nominal kinematics, the model-free fine stage has
no model at all. Cases (each on the same held-out start joints of ``--seed``):

* ``nominal``;
* ``curvature xS``: every tube's curvature times S, for S in ``--curvature-scales``;
* ``tube i curvature xS``: one tube at a time, for S in ``--one-tube-scales``;
* ``lengths +-D mm``: every tube D mm longer / shorter (``--length-offsets-mm``);
* ``tip noise S mm``: Gaussian noise of S mm per axis on the tip the controller sees;
* ``delay K``: commands reach the robot K steps late;
* ``drop P``: each command lost with probability P (the robot holds still).

Goals are joint-uniform tips of each case's plant, or with ``--goal-sampler workspace`` uniform over
that plant's reachable volume (:mod:`ctr_policy.evaluation.goal_sampling`; files ``robustness_<tubes>_workspace.*``).

Writes ``robustness_<tubes>.json``, ``robustness_<tubes>.md`` (a table with the command that made
it) and ``robustness_<tubes>.png`` (held success at the tolerance per case and controller) into
``--out``. Example (docs/robustness.md)::

    python -m ctr_policy.robustness --tubes paper2 --controllers policy jacobian policy+fine --goals 200 --seed 11
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import replace
from pathlib import Path

from ctr_policy.evaluation.goal_sampling import GOAL_SAMPLERS
from ctr_policy.evaluation.rollout import Disturbance, StopRule, evaluate_actions
from ctr_sim.core.tubes import TubeSet, resolve_tubes, scaled_tubes


def robustness_cases(tubes: TubeSet, curvature_scales, one_tube_scales, length_offsets_mm, noise_mm, delays, drop_rates) -> list[dict]:
    """The list of cases: ``name``, the plant tube set and the disturbance (seed filled in later)."""
    cases = [{"name": "nominal", "plant": tubes, "disturbance": Disturbance()}]
    cases += [{"name": f"curvature x{s:g}", "plant": scaled_tubes(tubes, s), "disturbance": Disturbance()} for s in curvature_scales]
    for i in range(tubes.n_tubes):
        cases += [{"name": f"tube {i + 1} curvature x{s:g}", "plant": scaled_tubes(tubes, s, only_tube=i), "disturbance": Disturbance()}
                  for s in one_tube_scales]
    cases += [{"name": f"lengths {d:+g} mm", "plant": scaled_tubes(tubes, length_offset_m=d * 1e-3), "disturbance": Disturbance()}
              for d in length_offsets_mm]
    cases += [{"name": f"tip noise {s:g} mm", "plant": tubes, "disturbance": Disturbance(tip_noise_m=s * 1e-3)} for s in noise_mm]
    cases += [{"name": f"delay {k}", "plant": tubes, "disturbance": Disturbance(command_delay_steps=k)} for k in delays]
    cases += [{"name": f"drop {p:g}", "plant": tubes, "disturbance": Disturbance(drop_rate=p)} for p in drop_rates]
    return cases


def markdown(rows: list[dict], controllers: list[str], title: str, tolerance_mm: float, command: str) -> str:
    head = "| case | " + " | ".join(f"{c}: reached / held / held median (mm)" for c in controllers) + " |"
    lines = [f"### {title}", "", head, "|---|" + "---|" * len(controllers)]
    for row in rows:
        cells = []
        for c in controllers:
            r = row["results"][c]
            cells.append(f"{100 * r['success_rate']:.1f} % / {100 * r['held_success_rate']:.1f} % / {r['held_median_error_mm']:.3f}")
        lines.append(f"| {row['case']} | " + " | ".join(cells) + " |")
    lines += ["", f"Reached: stop-at-success at {tolerance_mm:g} mm (true tip); held: within {tolerance_mm:g} mm after the last step "
              f"of an episode in which the controller kept acting. Command: `{command}`"]
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], controllers: list[str], path: Path, title: str) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    x = np.arange(len(rows))
    width = 0.8 / len(controllers)
    fig, ax = plt.subplots(figsize=(max(8, 0.55 * len(rows)), 4.5))
    for k, c in enumerate(controllers):
        held = [100 * r["results"][c]["held_success_rate"] for r in rows]
        ax.bar(x + (k - (len(controllers) - 1) / 2) * width, held, width, label=c)
    ax.set_xticks(x)
    ax.set_xticklabels([r["case"] for r in rows], rotation=60, ha="right", fontsize=8)
    ax.set_ylabel("held within tolerance (%)")
    ax.set_ylim(min(50.0, ax.get_ylim()[0]), 100.5)
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="lower left")
    ax.grid(axis="y", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    from ctr_policy.control.controllers import CONTROLLERS, NEEDS_POLICY, make_controller
    from ctr_policy.deploy.policy_io import PolicyFileError, load_policy
    from ctr_policy.deploy.policy_paths import default_policy_for
    from ctr_sim.core.limits import StepLimits
    from ctr_sim.core.tubes import TubeSetError, tubes_from_dict

    parser = argparse.ArgumentParser(description="Robustness table: controllers with the nominal model on perturbed plants.")
    parser.add_argument("--tubes", default="paper3", help="nominal tube set (preset or YAML)")
    parser.add_argument("--policy", default="", help="policy file (default: the shipped policy of --tubes)")
    parser.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=["policy", "jacobian"])
    parser.add_argument("--goals", type=int, default=200, help="held-out goals per case")
    parser.add_argument("--seed", type=int, default=11, help="seed of the held-out set (and of noise and drops)")
    parser.add_argument("--tolerance-mm", type=float, default=1.0)
    parser.add_argument("--goal-sampler", choices=GOAL_SAMPLERS, default="joint",
                        help="held-out goals: joint-uniform, or uniform over each case's plant's reachable volume (files get a suffix)")
    parser.add_argument("--curvature-scales", type=float, nargs="*", default=[0.8, 0.9, 1.1, 1.2])
    parser.add_argument("--one-tube-scales", type=float, nargs="*", default=[0.8, 1.2])
    parser.add_argument("--length-offsets-mm", type=float, nargs="*", default=[-2.0, 2.0])
    parser.add_argument("--tip-noise-mm", type=float, nargs="*", default=[0.1, 0.25, 0.5])
    parser.add_argument("--delays", type=int, nargs="*", default=[1, 2])
    parser.add_argument("--drop-rates", type=float, nargs="*", default=[0.1])
    parser.add_argument("--stop-window", type=int, default=1, help="stop rule: mean of this many measured tips")
    parser.add_argument("--dwell-steps", type=int, default=1, help="stop rule: consecutive steps within tolerance")
    parser.add_argument("--out", default="results/robustness", help="folder for the JSON, markdown and PNG")
    args = parser.parse_args(argv)
    try:
        tubes = resolve_tubes(args.tubes)
        policy = None
        if any(c in NEEDS_POLICY for c in args.controllers):
            path = args.policy or str(default_policy_for(args.tubes))
            policy = load_policy(path)
            if tubes_from_dict(policy.tubes).kinematic_dict() != tubes.kinematic_dict():
                raise ValueError(f"--policy: {path} was trained on other tubes than --tubes {args.tubes}")
        preset = (policy.env or {}).get("step_preset", "release") if policy else "release"
        limits = StepLimits.preset(preset)
        stop_rule = StopRule(args.stop_window, args.dwell_steps)
        cases = robustness_cases(tubes, args.curvature_scales, args.one_tube_scales, args.length_offsets_mm, args.tip_noise_mm,
                                 args.delays, args.drop_rates)
    except (PolicyFileError, TubeSetError, ValueError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    label = args.tubes if not args.tubes.endswith((".yaml", ".yml")) else Path(args.tubes).stem
    label += "" if args.goal_sampler == "joint" else f"_{args.goal_sampler}"
    episode_steps = (policy.env or {}).get("episode_steps") if policy else None
    rows = []
    for case in cases:
        row = {"case": case["name"], "results": {}}
        for name in args.controllers:
            started = time.perf_counter()
            controller = make_controller(name, tubes, limits, policy)
            result = evaluate_actions(controller, case["plant"], goals=args.goals, seed=args.seed, tolerance_m=args.tolerance_mm * 1e-3,
                                      step_preset=preset, episode_steps=episode_steps, goal_sampler=args.goal_sampler,
                                      disturbance=replace(case["disturbance"], seed=args.seed), stop_rule=stop_rule)
            row["results"][name] = result
            print(f"{case['name']:24s} {name:12s} reached {100 * result['success_rate']:5.1f} %  held {100 * result['held_success_rate']:5.1f} %  "
                  f"held median {result['held_median_error_mm']:.3f} mm  ({time.perf_counter() - started:.0f} s)", flush=True)
        rows.append(row)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = "python -m ctr_policy.robustness " + " ".join(argv if argv is not None else sys.argv[1:])
    title = f"{label}: {args.goals} {args.goal_sampler}-uniform goals of seed {args.seed}, tolerance {args.tolerance_mm:g} mm, stop rule window {args.stop_window} / dwell {args.dwell_steps}"
    (out / f"robustness_{label}.json").write_text(json.dumps({"command": command, "controllers": args.controllers, "rows": rows}, indent=1))
    (out / f"robustness_{label}.md").write_text(markdown(rows, args.controllers, title, args.tolerance_mm, command))
    png = plot(rows, args.controllers, out / f"robustness_{label}.png", title)
    print(f"table: {out / f'robustness_{label}.md'}  plot: {png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
