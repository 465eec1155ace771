"""Tuning of the fine stage's hand-over radius on the tuning seeds 101 / 102 (not reported).

    source scripts/env.sh
    python docs/results/fine_handover/tune.py paper3 300 101 workspace '{"controller":"policy"}' '{}' \
        '{"switch_radius_m":0.001,"exit_radius_m":0.002}'
Arguments: tube set, goals, seed, goal sampler, then one JSON object of FineSettings overrides per
variant ("controller" picks another controller). Output: tuning_seeds_101_102.log.
"""
import json, sys
from dataclasses import replace
from ctr_policy.control.controllers import make_controller
from ctr_policy.control.fine_approach import FineSettings
from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.rollout import evaluate_actions
from ctr_sim.limits import StepLimits

tubes_name, goals, seed, sampler = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
variants = [json.loads(v) for v in sys.argv[5:]]
policy = load_policy(f"ros2_ws/src/ctr_policy/policies/{tubes_name}.pt")
from ctr_sim.tubes import tubes_from_dict
tubes = tubes_from_dict(policy.tubes)
limits = StepLimits.preset(policy.env.get("step_preset", "release"))
for v in variants:
    name = v.pop("controller", "policy+fine")
    settings = replace(FineSettings(), **v)
    ctrl = make_controller(name, tubes, limits, policy, fine_settings=settings)
    r = evaluate_actions(ctrl, tubes, goals=goals, seed=seed, tolerance_m=1e-3, episode_steps=policy.env.get("episode_steps"), goal_sampler=sampler)
    print(name, v, {k: round(r[k], 4) for k in ("success_rate", "mean_error_mm", "held_success_rate", "held_median_error_mm")},
          {k: round(x, 3) for k, x in r["held_success_rate_at_mm"].items()}, flush=True)
