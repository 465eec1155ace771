"""``python -m ctr_policy.ladder``: the sim-to-real ladder, controllers on plants ever less like their model.

Rungs (each a plant and what stands between it and the controller; docs/cosserat.md):

0. dominant stiffness, the model the policy was trained on;
1. dominant stiffness with every curvature x0.9 and x1.1 (the robustness cases, two rows);
2. the Cosserat plant (bending and torsion) with the nominal tube mechanics;
3. the Cosserat plant of one robot as built: diameters, E, G and curvature each off by up to +-5 %
   (``--manufacturing-error``, one draw per ``--plant-seed``);
4. rung 3 with 0.8 mm tracker noise on the measured tip and 1 deg encoder noise on the rotations;
5. rung 4 with an actuator dead band (5 % of the step limit) and a one-step command delay.

For every rung: the model gap (distance in mm from the plant's tip to the dominant-stiffness tip of
the nominal tubes at the same joints, over ``--gap-samples`` joint-uniform joints) and, per
controller, :func:`ctr_policy.evaluation.rollout.evaluate_actions` on held-out goals of the plant
(scores on the true tip). Each row is one ``python -m ctr_policy.evaluate`` command, printed in the
markdown. Writes ``ladder_<tubes>.json``, ``.md`` and ``.png`` into ``--out``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

RUNGS = ("0", "1a", "1b", "2", "3", "4", "5")


@dataclass(frozen=True)
class Rung:
    """One rung: the plant, its manufacturing error and the disturbance flags of ``evaluate``."""

    name: str
    label: str
    plant: str = "dominant_stiffness"
    curvature_scale: float = 1.0
    manufacturing_error: float = 0.0
    tip_noise_mm: float = 0.0
    joint_noise_deg: float = 0.0
    deadband: float = 0.0
    command_delay_steps: int = 0

    @property
    def noisy(self) -> bool:
        return self.tip_noise_mm > 0.0


def rungs(manufacturing_error: float = 0.05) -> dict[str, Rung]:
    """The ladder's rungs by name (see the module docstring)."""
    r3 = dict(plant="cosserat", manufacturing_error=manufacturing_error)
    r4 = dict(r3, tip_noise_mm=0.8, joint_noise_deg=1.0)
    return {
        "0": Rung("0", "dominant stiffness (the training model)"),
        "1a": Rung("1a", "dominant stiffness, curvature x0.9", curvature_scale=0.9),
        "1b": Rung("1b", "dominant stiffness, curvature x1.1", curvature_scale=1.1),
        "2": Rung("2", "Cosserat, nominal mechanics", plant="cosserat"),
        "3": Rung("3", f"Cosserat, as built (+-{manufacturing_error:.0%} diameters, E, G, curvature)", **r3),
        "4": Rung("4", "rung 3 + 0.8 mm tracker, 1 deg encoder noise", **r4),
        "5": Rung("5", "rung 4 + 5 % dead band, 1-step delay", **dict(r4, deadband=0.05, command_delay_steps=1)),
    }


def rung_plant_tubes(rung: Rung, nominal, plant_seed: int):
    """The tube set of the rung's plant."""
    from ctr_sim.core.plants import manufactured_tubes, with_preset_mechanics
    from ctr_sim.core.tubes import scaled_tubes

    tubes = with_preset_mechanics(nominal)
    if rung.curvature_scale != 1.0:
        tubes = scaled_tubes(tubes, rung.curvature_scale)
    if rung.manufacturing_error:
        tubes = manufactured_tubes(tubes, rung.manufacturing_error, plant_seed)
    return tubes


def model_gap_mm(rung: Rung, nominal, plant_seed: int, samples: int, seed: int) -> dict:
    """Tip distance (mm) of the rung's plant to the nominal dominant-stiffness model at the same joints."""
    from ctr_sim.core.kinematics import sample_joints, tip_positions
    from ctr_sim.core.plants import make_plant

    plant_tubes = rung_plant_tubes(rung, nominal, plant_seed)
    alpha, beta = sample_joints(plant_tubes, np.random.default_rng([seed, 31]), samples)
    gap = np.linalg.norm(make_plant(plant_tubes, rung.plant).tip_positions(alpha, beta) - tip_positions(nominal, alpha, beta), axis=1) * 1e3
    return {"mean_mm": float(gap.mean()), "median_mm": float(np.median(gap)), "p95_mm": float(np.percentile(gap, 95)),
            "max_mm": float(gap.max()), "samples": int(samples)}


def evaluate_command(rung: Rung, tubes_spec: str, policy: str, controller: str, goals: int, seed: int, plant_seed: int,
                     goal_sampler: str) -> str:
    """The ``python -m ctr_policy.evaluate`` command that gives one row (for the markdown)."""
    parts = ["python -m ctr_policy.evaluate", f"--tubes {tubes_spec}", f"--controller {controller}", f"--goals {goals}", f"--seed {seed}",
             f"--goal-sampler {goal_sampler}"]
    if policy:
        parts.append(f"--policy {policy}")
    if rung.plant != "dominant_stiffness":
        parts.append(f"--plant {rung.plant}")
    if rung.manufacturing_error:
        parts += [f"--manufacturing-error {rung.manufacturing_error:g}", f"--plant-seed {plant_seed}"]
    if rung.tip_noise_mm:
        parts += [f"--tip-noise-mm {rung.tip_noise_mm:g}", "--stop-window 5 --dwell-steps 3"]
    if rung.joint_noise_deg:
        parts.append(f"--joint-noise-deg {rung.joint_noise_deg:g}")
    if rung.deadband:
        parts.append(f"--deadband {rung.deadband:g}")
    if rung.command_delay_steps:
        parts.append(f"--command-delay-steps {rung.command_delay_steps}")
    if rung.curvature_scale != 1.0:
        parts.append(f"(tubes: curvature x{rung.curvature_scale:g}, ctr_sim.core.tubes.scaled_tubes)")
    return " ".join(parts)


def run_rung(rung: Rung, nominal, policy, controller_name: str, goals: int, seed: int, plant_seed: int, goal_sampler: str) -> dict:
    from ctr_policy.control.controllers import make_controller
    from ctr_policy.evaluation.rollout import Disturbance, StopRule, evaluate_actions
    from ctr_sim.core.limits import StepLimits
    from ctr_sim.core.plants import with_preset_mechanics

    limits = StepLimits.preset(limits_name(policy))
    controller = make_controller(controller_name, with_preset_mechanics(nominal), limits, policy)
    disturbance = Disturbance(rung.tip_noise_mm * 1e-3, rung.command_delay_steps, seed=seed,
                              joint_noise_rad=float(np.radians(rung.joint_noise_deg)), deadband=rung.deadband)
    stop_rule = StopRule(5, 3) if rung.noisy else StopRule()
    return evaluate_actions(controller, rung_plant_tubes(rung, nominal, plant_seed), goals=goals, seed=seed,
                            step_preset=limits_name(policy), episode_steps=policy.env.get("episode_steps") if policy else None,
                            goal_sampler=goal_sampler, disturbance=disturbance, stop_rule=stop_rule, plant=rung.plant)


def limits_name(policy) -> str:
    """The step preset a policy was trained with (release without a policy)."""
    return policy.env.get("step_preset", "release") if policy else "release"


def markdown(rows: list[dict], gaps: dict, title: str) -> str:
    lines = [f"# {title}", "", "Model gap: tip distance (mm) to the nominal dominant-stiffness model at the same joints.", "",
             "| rung | plant | gap mean / p95 / max (mm) |", "| --- | --- | --- |"]
    for name, gap in gaps.items():
        lines.append(f"| {name} | {gap['label']} | {gap['mean_mm']:.2f} / {gap['p95_mm']:.2f} / {gap['max_mm']:.2f} |")
    lines += ["", "Controllers (true tip; reached = first success at 1 mm, held = error after the whole episode):", "",
              "| rung | controller | goals | reached 1 mm | held 1 mm | held 0.5 mm | settled median (mm) | settled p95 (mm) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for r in rows:
        m = r["result"]
        lines.append(f"| {r['rung']} | {r['controller']} | {m['goals']} | {m['success_rate']:.1%} | {m['held_success_rate']:.1%} | "
                     f"{m['held_success_rate_at_mm']['0.5']:.1%} | {m['held_median_error_mm']:.3f} | {m['held_p95_error_mm']:.2f} |")
    lines += ["", "Commands (one row each):", ""] + [f"- rung {r['rung']}, {r['controller']}: `{r['command']}`" for r in rows]
    return "\n".join(lines) + "\n"


def plot(rows: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = sorted({r["controller"] for r in rows}, key=[r["controller"] for r in rows].index)
    rung_names = sorted({r["rung"] for r in rows}, key=RUNGS.index)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4))
    for c in controllers:
        xs = [rung_names.index(r["rung"]) for r in rows if r["controller"] == c]
        axes[0].plot(xs, [100 * r["result"]["held_success_rate"] for r in rows if r["controller"] == c], "o-", label=c)
        axes[1].semilogy(xs, [max(r["result"]["held_median_error_mm"], 1e-4) for r in rows if r["controller"] == c], "o-", label=c)
    for ax in axes:
        ax.set_xticks(range(len(rung_names)), rung_names)
        ax.set_xlabel("rung")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("held within 1 mm (%)")
    axes[1].set_ylabel("settled median error (mm, true tip; floor 1e-4)")
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description="The sim-to-real ladder: controllers on plants ever less like their model.")
    parser.add_argument("--tubes", default="paper3", help="nominal tube set (preset or YAML with mechanics)")
    parser.add_argument("--policy", default="", help="policy file (default: the shipped policy of --tubes)")
    parser.add_argument("--controllers", nargs="+", default=["policy", "policy+fine", "jacobian", "jacobian-cosserat"])
    parser.add_argument("--rungs", nargs="+", choices=RUNGS, default=list(RUNGS))
    parser.add_argument("--goals", type=int, default=300, help="held-out goals per rung and controller")
    parser.add_argument("--cosserat-jacobian-goals", type=int, default=100,
                        help="goals for jacobian-cosserat (2n + 1 Cosserat solves per robot and step)")
    parser.add_argument("--seed", type=int, default=13, help="seed of the held-out set (a hidden seed: not a training seed)")
    parser.add_argument("--plant-seed", type=int, default=1, help="seed of the rung-3 manufacturing draw")
    parser.add_argument("--manufacturing-error", type=float, default=0.05)
    parser.add_argument("--goal-sampler", choices=("joint", "workspace"), default="joint")
    parser.add_argument("--gap-samples", type=int, default=2000)
    parser.add_argument("--out", default="results/cosserat_ladder", help="folder of the JSON, markdown and PNG (docs/cosserat.md shows copies of the PNGs)")
    args = parser.parse_args(argv)

    from ctr_policy.deploy.policy_io import load_policy
    from ctr_policy.deploy.policy_paths import default_policy_for
    from ctr_sim.core.tubes import resolve_tubes

    nominal = resolve_tubes(args.tubes)
    policy_path = args.policy or str(default_policy_for(args.tubes))
    policy = load_policy(policy_path)
    all_rungs = rungs(args.manufacturing_error)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = f"ladder_{Path(args.tubes).stem}_{args.goal_sampler}"
    gaps = {}
    for name in args.rungs:
        gaps[name] = dict(model_gap_mm(all_rungs[name], nominal, args.plant_seed, args.gap_samples, args.seed), label=all_rungs[name].label)
    rows = []
    for name in args.rungs:
        for controller in args.controllers:
            if controller == "jacobian-cosserat" and all_rungs[name].plant != "cosserat":
                continue
            goals = args.cosserat_jacobian_goals if controller == "jacobian-cosserat" else args.goals
            start = time.perf_counter()
            result = run_rung(all_rungs[name], nominal, policy, controller, goals, args.seed, args.plant_seed, args.goal_sampler)
            rows.append({"rung": name, "controller": controller, "result": result, "seconds": time.perf_counter() - start,
                         "command": evaluate_command(all_rungs[name], args.tubes, policy_path, controller, goals, args.seed,
                                                     args.plant_seed, args.goal_sampler)})
            print(f"rung {name} {controller}: reached {result['success_rate']:.3f} held {result['held_success_rate']:.3f} "
                  f"settled median {result['held_median_error_mm']:.3f} mm ({rows[-1]['seconds']:.0f} s)", flush=True)
            (out / f"{stem}.json").write_text(json.dumps({"tubes": args.tubes, "policy": policy_path, "gaps": gaps, "rows": rows,
                                                         "argv": sys.argv[1:] if argv is None else list(argv)}, indent=1))
    title = f"Sim-to-real ladder, {args.tubes}, {args.goal_sampler} goals, seed {args.seed}"
    (out / f"{stem}.md").write_text(markdown(rows, gaps, title))
    plot(rows, out / f"{stem}.png", title)
    print(f"wrote {out / stem}.json, .md, .png")
    return 0


if __name__ == "__main__":
    sys.exit(main())
