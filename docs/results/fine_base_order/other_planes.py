"""An out-of-sample check of the fine stage's base-order rule and stall hand-over (commit c59ae51).

The stall hand-over radius (2 mm) was chosen while looking at the paper's 3-tube shapes, which have
no held-out counterpart. This runs the same three shapes on planes the change was not looked at on
(5, 10 and 15 mm below the paper's; 10 mm below is the tuning plane of docs/results/table3_fine/),
with the shipped policies, at 1 mm and 0.1 mm waypoint tolerance, 10 commands per waypoint, the fine stage before
(``respect_base_order=False, stall_switch_radius_m=0``: the rule of every earlier figure) and after
(the defaults). Prints waypoints within 1 mm per shape and the mean error (mm).

    python docs/results/fine_base_order/other_planes.py > docs/results/fine_base_order/other_planes.log
(from the repository root after `source scripts/env.sh`)
"""
import dataclasses

from ctr_policy.control.fine_approach import PolicyWithFineApproach, combined_settings
from ctr_policy.control.trajectories import SHAPES, paper_plane_z_m, shape_waypoints, tracking_stats_mm
from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.track_shapes import path_metrics_mm, track_offline
from ctr_sim.limits import StepLimits
from ctr_sim.tubes import tubes_from_dict

OFFSETS_M = (-0.005, -0.010, -0.015)
RULES = {"before": {"respect_base_order": False, "stall_switch_radius_m": 0.0}, "after": {}}
totals = {(rule, tol): [0, 0] for rule in RULES for tol in (1.0, 0.1)}
for name in ("paper2", "paper3", "paper4"):
    policy = load_policy(f"ros2_ws/src/ctr_policy/policies/{name}.pt")
    tubes = tubes_from_dict(policy.tubes)
    limits = StepLimits.preset(policy.env.get("step_preset", "release"))
    for offset_m in OFFSETS_M:
        z_m = paper_plane_z_m(tubes.n_tubes) + offset_m
        for tol_mm in (1.0, 0.1):
            for rule, changes in RULES.items():
                within, means = [], []
                for shape in SHAPES:
                    settings = dataclasses.replace(combined_settings(tubes.n_tubes), **changes)
                    controller = PolicyWithFineApproach(policy.act, tubes.n_tubes, limits, settings)
                    waypoints = shape_waypoints(shape, tubes, z_m=z_m)
                    follower, tips = track_offline(policy, tubes, waypoints, tol_mm * 1e-3, 10, 300, controller=controller)
                    within.append(path_metrics_mm(follower, tips, waypoints, tol_mm * 1e-3, 0)["within_1mm"])
                    means.append(tracking_stats_mm(follower.errors_m)["mean_mm"])
                totals[rule, tol_mm][0] += sum(within)
                totals[rule, tol_mm][1] += sum(w == 100 for w in within)
                print(f"{name} z {z_m * 1e3:.0f} mm tolerance {tol_mm:g} mm {rule:6s}: within 1 mm {within}, "
                      f"mean {[round(m, 3) for m in means]}", flush=True)
for (rule, tol_mm), (waypoints, shapes) in totals.items():
    print(f"total {rule:6s} @ {tol_mm:g} mm: {waypoints} of {3 * 3 * 3 * 100} waypoints within 1 mm, {shapes} of 27 shapes with every waypoint")
