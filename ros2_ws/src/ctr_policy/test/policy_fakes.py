"""Stand-in policies for tests: the interface of ctr_policy.policy_io.Policy without training."""

from __future__ import annotations

import math

import numpy as np

from ctr_sim.kinematics import tip_positions


class JacobianPolicy:
    """Steps along the least-squares solution of the numerical Jacobian (a model-based controller
    with the policy's interface): reaches reachable goals to well under 1 mm."""

    source = "'jacobian (test stand-in)'"

    def __init__(self, tubes, gain: float = 1.0):
        self._tubes = tubes
        self.tubes = tubes.to_dict()
        self.n_tubes = tubes.n_tubes
        self.env = {"step_preset": "release", "rotation_step_rad": math.radians(5.0), "extension_step_m": 1e-3}
        self._scale = np.tile([math.radians(5.0), 1e-3], self.n_tubes)
        self.gain = gain

    def act(self, obs, goal):
        n = self.n_tubes
        obs = np.asarray(obs, dtype=float)
        out = []
        for o, g in zip(obs, np.asarray(goal, dtype=float)):
            trig = o[: 3 * n].reshape(n, 3)
            alpha, beta = np.arctan2(trig[:, 1], trig[:, 0]), trig[:, 2]
            tip = tip_positions(self._tubes, alpha, beta)
            jac = np.zeros((3, 2 * n))
            for k in range(2 * n):
                d = np.zeros(2 * n)
                d[k] = 1e-6
                jac[:, k] = (tip_positions(self._tubes, alpha + d[0::2], beta + d[1::2]) - tip) / 1e-6
            step = np.linalg.lstsq(jac * self._scale, self.gain * (g - tip), rcond=1e-6)[0]
            out.append(np.clip(step, -1.0, 1.0))
        return np.asarray(out, dtype=np.float32)
