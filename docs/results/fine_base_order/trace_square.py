"""The trace behind docs/precision.md, "Where the bases meet": the shipped 3-tube policy+fine on the paper's square at 1 mm,
the steps of waypoints 58-68 (who drives, the measured error, the action), with the fine stage before the tenth session's
change (``respect_base_order=False, stall_switch_radius_m=0``) or after it (``--after``).

    python docs/results/fine_base_order/trace_square.py [--after] > docs/results/fine_base_order/trace_square[_after].log
(from the repository root after `source scripts/env.sh`)
"""
import dataclasses
import sys

import numpy as np

from ctr_policy.control.fine_approach import PolicyWithFineApproach, combined_settings
from ctr_policy.control.jacobian_controller import joints_from_observation
from ctr_policy.control.trajectories import shape_waypoints
from ctr_policy.deploy.policy_io import load_policy
from ctr_policy.evaluation.track_shapes import track_offline
from ctr_sim.limits import StepLimits
from ctr_sim.tubes import tubes_from_dict


class Traced:
    """The controller, recording what it saw and did at each command."""

    def __init__(self, controller):
        self.controller, self.steps = controller, []

    def reset(self, num_envs):
        self.controller.reset(num_envs)

    def act(self, obs, goal):
        action = self.controller.act(obs, goal)
        self.steps.append((np.array(goal[0]), np.array(obs[0]), action[0].copy(), bool(self.controller.fine_mode[0])))
        return action


policy = load_policy("ros2_ws/src/ctr_policy/policies/paper3.pt")
tubes = tubes_from_dict(policy.tubes)
changes = {} if "--after" in sys.argv else {"respect_base_order": False, "stall_switch_radius_m": 0.0}
traced = Traced(PolicyWithFineApproach(policy.act, 3, StepLimits.preset("release"), dataclasses.replace(combined_settings(3), **changes)))
waypoints = shape_waypoints("square", tubes, z_m=None, n_points=100)
follower, _ = track_offline(policy, tubes, waypoints, 1e-3, 10, 300, controller=traced)
print("waypoint driver error_mm action (rot1 ext1 rot2 ext2 rot3 ext3) beta_mm (tube 1 inner .. 3 outer)")
for goal, obs, action, fine in traced.steps:
    index = int(np.argmin(np.linalg.norm(waypoints - goal, axis=1)))  # the waypoint being followed (the goal is float32)
    if 58 <= index <= 68:
        _, beta, tip = joints_from_observation(obs[None], 3)
        error_mm = np.linalg.norm(goal - tip[0]) * 1e3
        print(f"{index:3d} {'fine  ' if fine else 'policy'} {error_mm:6.3f} {np.round(action, 2)} {np.round(beta[0] * 1e3, 2)}")
print("waypoints within 1 mm:", int(np.sum(np.asarray(follower.errors_m) <= 1e-3)), "of", len(waypoints))
