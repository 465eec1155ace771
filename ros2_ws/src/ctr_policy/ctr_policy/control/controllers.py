"""The controllers one can pick by name (``--controller``, policy_node's ``controller``), ROS-free.

* ``policy``: the learned DDPG + HER policy (needs a policy file).
* ``jacobian``: damped least squares on the nominal kinematics (:mod:`ctr_policy.control.jacobian_controller`).
* ``jacobian-cosserat``: the same on the Cosserat model with nominal parameters (:mod:`ctr_sim.core.cosserat`;
  the tubes need mechanics): the strongest model-based baseline a user could build.
* ``fine``: the model-free local-Jacobian controller on its own, from a cold start
  (:mod:`ctr_policy.control.fine_approach`).
* ``policy+fine``: the policy far from the goal, the model-free fine stage near it.

Every controller has ``act(obs, goal) -> actions in [-1, 1]`` on batches and ``reset(num_envs)``.
"""

from __future__ import annotations

from ctr_policy.control.fine_approach import FineApproach, FineSettings, PolicyWithFineApproach
from ctr_policy.control.jacobian_controller import JacobianController, JacobianSettings
from ctr_sim.core.limits import StepLimits

CONTROLLERS = ("policy", "jacobian", "fine", "policy+fine", "jacobian-cosserat")
NEEDS_POLICY = ("policy", "policy+fine")
# The default of policy_node, evaluate, track_shapes, the launch files and the demo: the best controller by
# measurement (issue #32). On hidden goal seeds the policy alone settles at a median 0.27-0.40 mm and holds
# 95.2-97.3 % of goals within 0.5 mm, policy+fine settles at 0.000 mm and holds 98.9-100 %; over the ROS graph at
# a 0.5 mm waypoint tolerance on hidden paths it reached 97-100 % of waypoints against 81-100 % (docs/precision.md).
DEFAULT_CONTROLLER = "policy+fine"


def as_controller(act):
    """A controller object (``act(obs, goal)`` and optional ``reset(num_envs)``) from a callable or controller."""
    return act if hasattr(act, "act") else _CallableController(act)


class _CallableController:
    def __init__(self, act):
        self._act = act

    def act(self, obs, goal):
        return self._act(obs, goal)


def make_controller(name: str, tubes, limits: StepLimits, policy=None, jacobian_settings: JacobianSettings | None = None,
                    fine_settings: FineSettings | None = None):
    """The controller ``name`` for the (nominal) tube set ``tubes`` and step limits ``limits``."""
    if name not in CONTROLLERS:
        raise ValueError(f"controller: must be one of {list(CONTROLLERS)}, got {name!r}")
    if name in NEEDS_POLICY and policy is None:
        raise ValueError(f"controller: {name!r} needs a policy file (--policy)")
    if name == "policy":
        return as_controller(policy.act)
    if name == "jacobian":
        return JacobianController(tubes, limits, jacobian_settings)
    if name == "jacobian-cosserat":
        return JacobianController(tubes, limits, jacobian_settings, model="cosserat")
    n_tubes = tubes.n_tubes
    if name == "fine":
        return FineApproach(n_tubes, limits, fine_settings)
    return PolicyWithFineApproach(policy.act, n_tubes, limits, fine_settings)
