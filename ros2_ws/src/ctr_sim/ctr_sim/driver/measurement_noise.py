"""The simulated sensors of sim_node: a tip tracker and rotation encoders with Gaussian noise (issue #31).

A hardware driver publishes what its sensors measure; so does sim_node with ``tip_noise_m`` or
``joint_noise_rad`` above 0: every publication of ``joint_states``, ``tip_pose`` and ``robot_state``
(and the joints and tip of its service answers) carries a fresh draw, while the robot moves from its
true joints and ``true_tip_pose`` carries the true tip, the simulator's ground truth a score uses and a
hardware driver would not have. The noise is that of rung 4 of the sim-to-real ladder
(``ctr_policy.evaluation.ladder``, 0.8 mm tracker noise and 1 degree encoder noise), as
``ctr_policy.evaluation.rollout.Disturbance`` applies it in an evaluation: independent per axis and per
tube, on the rotations only (extensions are measured by linear encoders an order finer).
"""

from __future__ import annotations

import numpy as np

from ctr_sim.core.kinematics import wrap_angle_rad

NOISE_STREAM = 20_201_031  # second word of the noise generator's seed (apart from the task sampler's stream)


class MeasurementNoise:
    """Measured joints and tip from true ones: ``tip + N(0, tip_noise_m)`` per axis, ``wrap(alpha + N(0, joint_noise_rad))``.

    Args:
        tip_noise_m: standard deviation of the tracker per axis (m), >= 0.
        joint_noise_rad: standard deviation of each rotation encoder (rad), >= 0.
        seed: seed of the draws (the same seed gives the same sequence of readings).
    """

    def __init__(self, tip_noise_m: float = 0.0, joint_noise_rad: float = 0.0, seed: int = 0):
        for name, value in (("tip_noise_m", tip_noise_m), ("joint_noise_rad", joint_noise_rad)):
            if not (np.isfinite(value) and value >= 0.0):
                raise ValueError(f"{name}: must be a finite standard deviation >= 0, got {value!r}")
        self.tip_noise_m = float(tip_noise_m)
        self.joint_noise_rad = float(joint_noise_rad)
        self._rng = np.random.default_rng([int(seed), NOISE_STREAM])

    @property
    def active(self) -> bool:
        """Whether any reading differs from the truth (with no noise the truth is published unchanged)."""
        return self.tip_noise_m > 0.0 or self.joint_noise_rad > 0.0

    def measure(self, rotation_rad: np.ndarray, extension_m: np.ndarray, tip_m: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One reading of the sensors: (rotations in (-pi, pi] rad, extensions m, tip m); new arrays."""
        rotation = np.asarray(rotation_rad, dtype=float)
        tip = np.asarray(tip_m, dtype=float)
        if self.joint_noise_rad > 0.0:
            rotation = wrap_angle_rad(rotation + self._rng.normal(0.0, self.joint_noise_rad, rotation.shape))
        if self.tip_noise_m > 0.0:
            tip = tip + self._rng.normal(0.0, self.tip_noise_m, tip.shape)
        return rotation.copy(), np.array(extension_m, dtype=float), tip.copy()
