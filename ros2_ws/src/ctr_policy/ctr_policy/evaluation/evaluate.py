"""``python -m ctr_policy.evaluate``: evaluate a controller on held-out goals; one JSON object last.

The rollouts, the two readings of success and the disturbances are :mod:`ctr_policy.evaluation.rollout`'s.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from ctr_policy.control.controllers import CONTROLLERS, DEFAULT_CONTROLLER, NEEDS_POLICY, make_controller
from ctr_policy.evaluation.goal_sampling import GOAL_SAMPLERS
from ctr_policy.evaluation.rollout import Disturbance, StopRule, evaluate_actions
from ctr_sim.core.plants import PLANTS, manufactured_tubes, with_preset_mechanics


def main(argv=None) -> int:
    from ctr_sim.core.limits import StepLimits
    from ctr_sim.core.tubes import TubeSetError, resolve_tubes, tubes_from_dict

    parser = argparse.ArgumentParser(description="Evaluate a controller (a saved policy by default) on held-out goals; prints one JSON object last.")
    parser.add_argument("--policy", default="", help="policy file (.pt) written by python -m ctr_policy.train (needed for --controller policy and policy+fine)")
    parser.add_argument("--tubes", default="", help="tube set (preset or YAML); default: the one stored in the policy (needed without a policy)")
    parser.add_argument("--goals", type=int, default=1000, help="number of held-out goals")
    parser.add_argument("--seed", type=int, default=20_201_000, help="seed of the held-out set")
    parser.add_argument("--tolerance-mm", type=float, default=1.0, help="success tolerance in mm")
    parser.add_argument("--episode-steps", type=int, default=0, help="steps per goal (0: as trained; 150 without a policy)")
    parser.add_argument("--controller", choices=CONTROLLERS, default=DEFAULT_CONTROLLER,
                        help=f"what drives the robot (see ctr_policy.control.controllers; default {DEFAULT_CONTROLLER}, the best measured)")
    parser.add_argument("--step-preset", default="", help="step limits without a policy: release (1 mm) or paper (0.1 mm); default: the policy's, else release")
    parser.add_argument("--goal-sampler", choices=GOAL_SAMPLERS, default="joint",
                        help="joint: tips of joint-uniform joints (as in training); workspace: uniform over the reachable volume")
    parser.add_argument("--tip-noise-mm", type=float, default=0.0, help="Gaussian noise (mm, per axis) on the tip the controller sees")
    parser.add_argument("--command-delay-steps", type=int, default=0, help="steps between computing a command and its reaching the robot")
    parser.add_argument("--drop-rate", type=float, default=0.0, help="probability that a command is lost")
    parser.add_argument("--plant", choices=PLANTS, default="dominant_stiffness",
                        help="the robot's kinematic model (the controller keeps its own: the policy's training plant, the Jacobian's nominal model)")
    parser.add_argument("--manufacturing-error", type=float, default=0.0,
                        help="fraction f: each tube's diameters, E, G and curvature times its own U[1-f, 1+f] draw (a robot as built; the cosserat plant)")
    parser.add_argument("--plant-seed", type=int, default=0, help="seed of the --manufacturing-error draw (one robot per seed)")
    parser.add_argument("--joint-noise-deg", type=float, default=0.0, help="Gaussian encoder noise (deg) on the rotations the controller sees")
    parser.add_argument("--deadband", type=float, default=0.0, help="actuator dead band as a fraction of the step limit (smaller commands move nothing)")
    parser.add_argument("--stop-window", type=int, default=1, help="stop rule: mean of this many measured tips (1: the last one)")
    parser.add_argument("--dwell-steps", type=int, default=1, help="stop rule: consecutive steps the filtered tip must be within tolerance")
    parser.add_argument("--hold-and-average", type=int, default=0, metavar="WINDOW",
                        help="0: off; N: the controller behind ctr_policy.control.measurement_averaging (hold still and average up "
                             "to N readings near the goal: a noisy tracker's filter)")
    parser.add_argument("--hold-mm", type=float, default=0.5, help="with --hold-and-average: hold still while the averaged error is within this")
    parser.add_argument("--average-z", type=float, default=2.0, help="with --hold-and-average: standard errors the averaged error must exceed to move early")
    args = parser.parse_args(argv)
    policy = None
    try:
        if args.policy:
            from ctr_policy.deploy.policy_io import load_policy  # torch: only when a policy is used

            policy = load_policy(args.policy)
            stored = tubes_from_dict(policy.tubes, source=f"policy {args.policy!r} field 'tubes'")
            tubes = resolve_tubes(args.tubes) if args.tubes else stored
        elif args.controller in NEEDS_POLICY:
            print(f"error: --policy: --controller {args.controller} needs a policy file", file=sys.stderr)
            return 2
        elif args.tubes:
            tubes = stored = resolve_tubes(args.tubes)
        else:
            print("error: --tubes: needed when no --policy is given", file=sys.stderr)
            return 2
        disturbance = Disturbance(args.tip_noise_mm * 1e-3, args.command_delay_steps, args.drop_rate, seed=args.seed,
                                  joint_noise_rad=float(np.radians(args.joint_noise_deg)), deadband=args.deadband)
        if args.plant == "cosserat":
            tubes = with_preset_mechanics(tubes)
        if args.manufacturing_error:
            if args.plant != "cosserat":
                raise ValueError("--manufacturing-error: perturbs diameters and moduli, which only the cosserat plant uses (add --plant cosserat)")
            tubes = manufactured_tubes(tubes, args.manufacturing_error, args.plant_seed)
        stop_rule = StopRule(args.stop_window, args.dwell_steps)
        step_preset = args.step_preset or (policy.env.get("step_preset", "release") if policy else "release")
        limits = StepLimits.preset(step_preset)
    except (TubeSetError, ValueError) as exc:  # PolicyFileError is a ValueError
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if tubes.kinematic_dict() != stored.kinematic_dict():
        print(f"warning: evaluating on tubes {tubes.to_dict()} although the policy was trained on {stored.to_dict()}", file=sys.stderr)
    if policy is not None and tubes.n_tubes != policy.n_tubes:
        print(f"error: --tubes has {tubes.n_tubes} tubes but the policy controls {policy.n_tubes}", file=sys.stderr)
        return 2
    if args.goals < 1 or not args.tolerance_mm > 0:
        print("error: --goals must be >= 1 and --tolerance-mm > 0", file=sys.stderr)
        return 2
    controller = make_controller(args.controller, stored, limits, policy)
    if args.hold_and_average:
        from ctr_policy.control.measurement_averaging import AveragingSettings, HoldAndAverage

        try:
            settings = AveragingSettings(window=args.hold_and_average, z=args.average_z, hold_m=args.hold_mm * 1e-3)
        except ValueError as exc:
            print(f"error: --hold-and-average: {exc}", file=sys.stderr)
            return 2
        controller = HoldAndAverage(controller, stored.n_tubes, settings)
    result = evaluate_actions(
        controller,
        tubes,
        goals=args.goals,
        seed=args.seed,
        tolerance_m=args.tolerance_mm * 1e-3,
        step_preset=step_preset,
        episode_steps=args.episode_steps or (policy.env.get("episode_steps") if policy else None),
        goal_sampler=args.goal_sampler,
        disturbance=disturbance,
        stop_rule=stop_rule,
        plant=args.plant,
    )
    if args.manufacturing_error:
        result["manufacturing_error"] = float(args.manufacturing_error)
        result["plant_seed"] = int(args.plant_seed)
    if policy is not None:
        result["policy"] = str(args.policy)
    result["controller"] = args.controller
    if args.hold_and_average:
        result["hold_and_average"] = {"window": args.hold_and_average, "hold_mm": args.hold_mm, "z": args.average_z}
    print(json.dumps(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
