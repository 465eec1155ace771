"""Tuning of the fine stage under tip noise on the tuning seeds 101 / 102 (not reported; docs/precision.md).

    source scripts/env.sh
    python docs/results/fine_noise/tune.py paper2 1000 101 joint 0.25 '{}' '{"min_motion":0.05}'
Arguments: tube set, goals, seed, goal sampler, tip noise per axis (mm), then one JSON object of FineSettings
overrides per variant, applied to the shipped hand-over of that tube count (combined_settings). The stop rule is
docs/robustness.md's noise-proof one (window 5, dwell 3); STOP_RULE=1,1 gives the paper's (docs/precision.md's tables
without noise); TOL_MM=0.5 scores at 0.5 mm instead of 1 mm; DELAY=1 delays
every command by one step. Prints reached / held at the tolerance and the held median.
"""
import json
import os
import sys
from dataclasses import replace

from ctr_policy.control.controllers import make_controller
from ctr_policy.control.fine_approach import combined_settings
from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.rollout import Disturbance, StopRule, evaluate_actions
from ctr_sim.limits import StepLimits
from ctr_sim.tubes import tubes_from_dict

tubes_name, goals, seed, sampler, noise_mm = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4], float(sys.argv[5])
policy = load_policy(f"ros2_ws/src/ctr_policy/policies/{tubes_name}.pt")
tubes = tubes_from_dict(policy.tubes)
limits = StepLimits.preset(policy.env.get("step_preset", "release"))
tolerance_mm = float(os.environ.get("TOL_MM", "1"))
delay_steps = int(os.environ.get("DELAY", "0"))
window, dwell = (int(x) for x in os.environ.get("STOP_RULE", "5,3").split(","))
for text in sys.argv[6:]:
    overrides = json.loads(text)
    controller = make_controller("policy+fine", tubes, limits, policy, fine_settings=replace(combined_settings(tubes.n_tubes), **overrides))
    r = evaluate_actions(controller, tubes, goals=goals, seed=seed, tolerance_m=tolerance_mm * 1e-3, episode_steps=policy.env.get("episode_steps"),
                         goal_sampler=sampler, disturbance=Disturbance(tip_noise_m=noise_mm * 1e-3, command_delay_steps=delay_steps, seed=seed), stop_rule=StopRule(window, dwell))
    print(f"{tubes_name} seed {seed} {sampler} noise {noise_mm:g} mm delay {delay_steps} stop {window}/{dwell} tol {tolerance_mm:g} mm {overrides}: reached {100 * r['success_rate']:.1f} %, "
          f"held {100 * r['held_success_rate']:.1f} %, held median {r['held_median_error_mm']:.3f} mm", flush=True)
