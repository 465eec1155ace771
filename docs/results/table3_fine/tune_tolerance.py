"""Choose the waypoint tolerance of ``policy+fine`` tracking on a tuning plane, not on the paper's.

The paper's three shapes are fixed, so there is no held-out seed: the tolerance (the only knob
tuned) is chosen on the same shapes in the plane 10 mm below the paper's, by the lowest mean over
the three shapes of the mean tracking error; the reported run then uses the paper's plane
(run.sh). Shipped policies, default hand-over (``fine_approach.combined_settings``), 10 commands
per waypoint as every other Table 3 run here.

    python docs/results/table3_fine/tune_tolerance.py > docs/results/table3_fine/tuning.log
(from the repository root after `source scripts/env.sh`)
"""
import numpy as np

from ctr_policy.control.controllers import make_controller
from ctr_policy.control.trajectories import SHAPES, paper_plane_z_m, shape_waypoints, tracking_stats_mm
from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.track_shapes import path_metrics_mm, track_offline
from ctr_sim.limits import StepLimits
from ctr_sim.tubes import tubes_from_dict

CANDIDATES_MM = (0.1, 0.15, 0.2, 0.25, 0.5)
TUNING_OFFSET_M = -0.010

for name in ("paper2", "paper3", "paper4"):
    policy = load_policy(f"ros2_ws/src/ctr_policy/policies/{name}.pt")
    tubes = tubes_from_dict(policy.tubes)
    limits = StepLimits.preset(policy.env.get("step_preset", "release"))
    z_m = paper_plane_z_m(tubes.n_tubes) + TUNING_OFFSET_M
    scores = {}
    for tol_mm in CANDIDATES_MM:
        controller = make_controller("policy+fine", tubes, limits, policy)
        means, maxima, reached = [], [], []
        for shape in SHAPES:
            waypoints = shape_waypoints(shape, tubes, z_m=z_m)
            follower, tips = track_offline(policy, tubes, waypoints, tol_mm * 1e-3, 10, 300, controller=controller)
            stats = tracking_stats_mm(follower.errors_m)
            means.append(stats["mean_mm"])
            maxima.append(stats["max_mm"])
            reached.append(path_metrics_mm(follower, tips, waypoints, tol_mm * 1e-3, 0)["within_1mm"])
        scores[tol_mm] = float(np.mean(means))
        print(f"{name} z {z_m * 1e3:.0f} mm tolerance {tol_mm:g} mm: mean per shape {[round(m, 3) for m in means]} "
              f"max {[round(m, 2) for m in maxima]} within 1 mm {reached} -> score {scores[tol_mm]:.3f}", flush=True)
    best = min(scores, key=lambda t: (scores[t], -t))
    print(f"{name}: chosen tolerance {best:g} mm", flush=True)
