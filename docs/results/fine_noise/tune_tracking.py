"""Path tracking with fine-stage hand-over variants on a tuning plane (not the paper's z; docs/precision.md).

    source scripts/env.sh
    python docs/results/fine_noise/tune_tracking.py paper2 0.1 95 '{}' '{"probe_on_entry":false}' \
        '{"switch_radius_m":0.001,"exit_radius_m":0.002,"probe_on_entry":false}'
Arguments: tube set, waypoint tolerance (mm), z-plane (mm), then one JSON object of FineSettings overrides per variant,
applied to the shipped hand-over of that tube count. The paper's three shapes (100 waypoints, <= 10 commands per
waypoint, as track_shapes) with the shipped policy and policy+fine; prints waypoints within the tolerance, mean and max.
Output: tune_tracking.log.
"""
import dataclasses
import json
import sys

import numpy as np

from ctr_policy.control.fine_approach import PolicyWithFineApproach, combined_settings
from ctr_policy.control.trajectories import SHAPES, shape_waypoints
from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.track_shapes import track_offline
from ctr_sim.limits import StepLimits
from ctr_sim.tubes import tubes_from_dict

tubes_name, tolerance_mm, z_mm = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
policy = load_policy(f"ros2_ws/src/ctr_policy/policies/{tubes_name}.pt")
tubes = tubes_from_dict(policy.tubes)
limits = StepLimits.preset(policy.env.get("step_preset", "release"))
for text in sys.argv[4:]:
    settings = dataclasses.replace(combined_settings(tubes.n_tubes), **json.loads(text))
    row = []
    for shape in SHAPES:
        controller = PolicyWithFineApproach(policy.act, tubes.n_tubes, limits, settings)
        waypoints = shape_waypoints(shape, tubes, z_m=z_mm * 1e-3)
        follower, _ = track_offline(policy, tubes, waypoints, tolerance_mm * 1e-3, 10, 300, controller=controller)
        errors_mm = np.asarray(follower.errors_m) * 1e3
        row.append(f"{shape} {int(np.sum(errors_mm <= tolerance_mm))}/{len(errors_mm)} mean {errors_mm.mean():.2f} max {errors_mm.max():.2f}")
    print(f"{tubes_name} z {z_mm:g} mm tolerance {tolerance_mm:g} mm {text}: " + " | ".join(row), flush=True)
