"""``python -m ctr_policy.fit TUBES.yaml --out DIR``: from a tube file to a policy, a report and the command that runs it.

1. checks the tube file (:mod:`ctr_policy.fitting.tube_check`: errors name the field; warnings go on);
2. trains with the default recipe for the tube count (:mod:`ctr_policy.learning.recipes`, printed),
   a progress bar with the time left, into ``DIR/train`` (``progress.csv``, TensorBoard events,
   checkpoints). Ctrl-C writes a checkpoint; the same command again resumes from it (``--fresh``
   starts over). Training flags of ``python -m ctr_policy.train`` may follow (``--total-steps 50000``);
3. evaluates the final policy on held-out goals of another seed than training's validation set,
   with both goal samplers (joint-uniform, as in training, and workspace-uniform), for the policy
   alone, ``policy+fine`` (the default controller) and the Jacobian baseline;
4. writes ``DIR/policy.pt``, ``DIR/evaluation.json``, ``DIR/summary.json`` and the one-page
   ``DIR/report.md`` with its figures (:mod:`ctr_policy.fitting.report`);
5. prints the command lines that run sim_node and policy_node with the tubes and the policy.

Exit status: 0 done, 2 a bad tube file or option (the message names it), 130 interrupted (resumable).
"""

from __future__ import annotations

import argparse
import datetime
import json
import shlex
import shutil
import sys
import time
from pathlib import Path

from ctr_policy.control.controllers import DEFAULT_CONTROLLER

TEMPLATE = Path(__file__).resolve().parent / "template_tubes.yaml"
CONTROLLERS = ("policy", DEFAULT_CONTROLLER, "jacobian")
SAMPLERS = ("joint", "workspace")
# Training options the command sets itself.
OWN_TRAIN_FLAGS = ("--tubes", "--out-dir", "--resume", "--no-resume")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m ctr_policy.fit", usage="%(prog)s TUBES.yaml [--out DIR] [fit options] [training options of ctr_policy.train]",
        description="From a tube file to a trained, evaluated policy, a one-page report, and the command that runs it "
                    "(sim_node + policy_node). Ctrl-C is safe: the same command resumes.",
        epilog="examples:\n  python -m ctr_policy.fit --template > my_tubes.yaml\n  python -m ctr_policy.fit my_tubes.yaml --out runs/fit/my_tubes\n"
               "  python -m ctr_policy.fit my_tubes.yaml --out runs/fit/quick --total-steps 30000 --goals 200\n"
               "training options (any flag of python -m ctr_policy.train but --tubes / --out-dir / --resume): python -m ctr_policy.train --help",
        formatter_class=argparse.RawDescriptionHelpFormatter, allow_abbrev=False)
    parser.add_argument("tubes", nargs="?", help="tube file (YAML; --template prints a commented one)")
    parser.add_argument("--template", action="store_true", help="print the commented template tube file and exit")
    parser.add_argument("--out", default="", help="output folder (default runs/fit/<tube file name>)")
    parser.add_argument("--goals", type=int, default=1000, help="held-out goals per goal sampler (default 1000)")
    parser.add_argument("--heldout-seed", type=int, default=7,
                        help="seed of the held-out goals (default 7; training's --eval-seed, its validation set, is another)")
    parser.add_argument("--tolerance-mm", type=float, default=1.0, help="success tolerance of the held-out evaluation (mm, default 1)")
    parser.add_argument("--fresh", action="store_true", help="delete DIR/train and train from the start instead of resuming")
    return parser


def _fail(message: str) -> int:
    print(f"fit: error: {message}", file=sys.stderr)
    return 2


def run_commands(tubes_file: Path, policy: Path) -> list[str]:
    """The command lines that run the robot with the fitted policy (two terminals, or one launch)."""
    tubes, pol = shlex.quote(str(tubes_file)), shlex.quote(str(policy))
    return [
        "# terminal 1: the simulated robot",
        f"ros2 run ctr_sim sim_node --ros-args -p tubes:={tubes}",
        "# terminal 2: the controller",
        f"ros2 run ctr_policy policy_node --ros-args -p tubes:={tubes} -p policy_path:={pol} -p controller:={DEFAULT_CONTROLLER}",
        "# or both at once",
        f"ros2 launch ctr_bringup sim_policy.launch.py tubes:={tubes} policy_path:={pol}",
        "# then send a goal (metres, frame ctr_base), e.g. a reachable one sampled by the node",
        "ctr sample-goal --reach",
    ]


def main(argv=None) -> int:
    try:
        return _main(argv)
    except KeyboardInterrupt:  # before or after training (training itself checkpoints first, in Trainer)
        print("fit: interrupted. Resume: the same command again", file=sys.stderr)
        return 130


def _main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser()
    args, train_argv = parser.parse_known_args(argv)
    if args.template:
        sys.stdout.write(TEMPLATE.read_text())
        return 0
    if not args.tubes:
        parser.error("the tube file is required (python -m ctr_policy.fit --template > my_tubes.yaml writes one)")
    own = [a for a in train_argv if a.split("=")[0] in OWN_TRAIN_FLAGS]
    if own:
        return _fail(f"{own[0]}: set by fit itself (the tube file, --out and resuming)")
    if args.goals < 1 or not args.tolerance_mm > 0:
        return _fail("--goals must be >= 1 and --tolerance-mm > 0")

    from ctr_policy.fitting.tube_check import check_tubes
    from ctr_sim.core.tubes import TubeSetError

    tubes_file = Path(args.tubes).resolve()
    try:
        check = check_tubes(tubes_file)
    except TubeSetError as exc:
        return _fail(str(exc))
    for line in check.lines():
        print(f"fit: {line}", file=sys.stderr)
    out = Path(args.out or f"runs/fit/{tubes_file.stem}").resolve()
    train_dir = out / "train"
    if args.fresh and train_dir.exists():
        shutil.rmtree(train_dir)
    out.mkdir(parents=True, exist_ok=True)

    from ctr_policy.learning.config import parse_train_args

    try:
        config, recipe_note = _parse_quietly(parse_train_args, ["--tubes", str(tubes_file), "--out-dir", str(train_dir), "--resume", *train_argv])
    except SystemExit as exc:  # argparse printed the problem (it names the flag)
        return 2 if exc.code else 0
    print(f"fit: {recipe_note}", file=sys.stderr)
    print(f"fit: training {config.total_steps} steps into {train_dir} (Ctrl-C: checkpoint; run the same command again to resume)",
          file=sys.stderr, flush=True)

    from ctr_policy.deploy.file_checks import NonFiniteError
    from ctr_policy.learning.checkpoint_io import CheckpointError
    from ctr_policy.learning.train import Trainer

    try:
        trained = Trainer(config).run()
    except KeyboardInterrupt:
        print(f"fit: interrupted; checkpoint in {train_dir}. Resume: the same command again", file=sys.stderr)
        return 130
    except (CheckpointError, NonFiniteError) as exc:
        return _fail(f"{exc} (--fresh starts over)")

    policy_path = out / "policy.pt"
    shutil.copyfile(train_dir / "policy.pt", policy_path)
    print(f"fit: evaluating {policy_path.name} on {args.goals} held-out goals of seed {args.heldout_seed} per sampler", file=sys.stderr, flush=True)
    results = evaluate_all(policy_path, check.tubes, args.goals, args.heldout_seed, args.tolerance_mm * 1e-3)
    (out / "evaluation.json").write_text(json.dumps(results) + "\n")

    from ctr_policy.fitting.report import first_reaching, read_progress, write_report

    rows = read_progress(train_dir / "progress.csv")
    summary = {
        "command": "python -m ctr_policy.fit " + shlex.join(argv), "finished_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "tubes_file": str(tubes_file), "tubes": check.tubes.to_dict(), "tube_warnings": check.warnings,
        "recipe": recipe_note.split(" ")[1], "recipe_note": recipe_note, "default_controller": DEFAULT_CONTROLLER,
        "training": {"env_steps": trained["env_steps"], "updates": trained["updates"], "wall_s": trained["wall_s"], "threads": config.torch_threads(),
                     "eval_goals": config.eval_goals, "first_at": {f"{100 * lv:g}": first_reaching(rows, lv) for lv in (0.95, 0.99)}},
        "eval_seed": args.heldout_seed, "eval_goals": args.goals, "tolerance_mm": args.tolerance_mm,
        "heldout": {s: {c: {k: v for k, v in r.items() if k != "per_goal"} for c, r in per.items()} for s, per in results.items()},
        "policy": str(policy_path), "run_commands": run_commands(tubes_file, policy_path),
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2) + "\n")
    report = write_report(out, summary, rows, results)
    d = summary["heldout"]["joint"]
    print(f"fit: held-out joint goals at {args.tolerance_mm:g} mm: policy reached {100 * d['policy']['success_rate']:.1f} %, "
          f"{DEFAULT_CONTROLLER} held {100 * d[DEFAULT_CONTROLLER]['held_success_rate']:.1f} %, "
          f"jacobian held {100 * d['jacobian']['held_success_rate']:.1f} %", file=sys.stderr)
    print(f"fit: report {report}", file=sys.stderr)
    print("\n".join(summary["run_commands"]))
    return 0


def _parse_quietly(parse, argv):
    """``parse(argv)`` with its usage line naming ``fit`` (argparse's errors say what is wrong)."""
    saved = sys.argv[0]
    sys.argv[0] = "ctr_policy.fit (training options)"
    try:
        return parse(argv)
    finally:
        sys.argv[0] = saved


def evaluate_all(policy_path: Path, tubes, goals: int, seed: int, tolerance_m: float) -> dict:
    """``{sampler: {controller: evaluate_actions result with per_goal}}`` for both samplers and the three controllers."""
    from ctr_policy.control.controllers import make_controller
    from ctr_policy.deploy.policy_io import load_policy
    from ctr_policy.evaluation.rollout import evaluate_actions
    from ctr_sim.core.limits import StepLimits

    policy = load_policy(str(policy_path))
    env = policy.env or {}
    preset = env.get("step_preset", "release")
    results: dict = {}
    for sampler in SAMPLERS:
        results[sampler] = {}
        for name in CONTROLLERS:
            started = time.perf_counter()
            controller = make_controller(name, tubes, StepLimits.preset(preset), policy)
            results[sampler][name] = evaluate_actions(controller, tubes, goals=goals, seed=seed, tolerance_m=tolerance_m, step_preset=preset,
                                                      episode_steps=env.get("episode_steps"), goal_sampler=sampler, per_goal=True)
            r = results[sampler][name]
            print(f"fit:   {sampler:9s} {name:12s} reached {100 * r['success_rate']:5.1f} %  held {100 * r['held_success_rate']:5.1f} %  "
                  f"settled median {r['held_median_error_mm']:.3f} mm  ({time.perf_counter() - started:.0f} s)", file=sys.stderr, flush=True)
    return results
