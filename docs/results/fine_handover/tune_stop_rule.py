"""policy+fine hand-over variants under the paper's stop rule (w1d1) and the filtered one (window 5, dwell 3), on a tuning seed.

    python docs/results/fine_handover/tune_stop_rule.py TUBES GOALS SEED SAMPLER VARIANT_JSON...
(run from the repository root after `source scripts/env.sh`; output: tuning_stop_rule.log)
"""
import json, sys
from dataclasses import replace
from ctr_policy.control.controllers import make_controller
from ctr_policy.control.fine_approach import FineSettings
from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.rollout import evaluate_actions, StopRule
from ctr_sim.limits import StepLimits
from ctr_sim.tubes import tubes_from_dict
tubes_name, goals, seed, SAMPLER = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
policy = load_policy(f"ros2_ws/src/ctr_policy/policies/{tubes_name}.pt")
tubes = tubes_from_dict(policy.tubes)
limits = StepLimits.preset(policy.env.get("step_preset", "release"))
for v in sys.argv[5:]:
    v = json.loads(v)
    name = v.pop("controller", "policy+fine")
    ctrl = make_controller(name, tubes, limits, policy, fine_settings=replace(FineSettings(), **v))
    for rule in (StopRule(1, 1), StopRule(5, 3)):
        r = evaluate_actions(ctrl, tubes, goals=goals, seed=seed, tolerance_m=1e-3, stop_rule=rule, goal_sampler=SAMPLER)
        print(name, v, f"w{rule.window}d{rule.dwell_steps}", {k: round(r[k], 4) for k in ("success_rate", "held_success_rate", "held_median_error_mm")}, "held@0.1", r["held_success_rate_at_mm"]["0.1"], flush=True)
