"""The draws of the reaching task (ROS-free): random feasible joints and reachable goals.

One seeded RNG serves both, in the order the requests come: the trainer's reset_robot(randomize)
and sample_goal calls then see the same sequence wherever the sampler runs (in sim_node or in
task_node), so a training run through either gives the same episodes.
"""

from __future__ import annotations

import numpy as np

from ctr_sim.core import kinematics
from ctr_sim.core.tubes import TubeSet


class TaskSampler:
    """Goals and start joints for ``tubes``: joints uniform over the feasible joint space (Eqs. 4-5,
    :func:`ctr_sim.core.kinematics.sample_joints`), a goal the tip those joints reach on ``plant``
    (a :mod:`ctr_sim.core.plants` model; None: dominant stiffness, Eqs. 1-3)."""

    def __init__(self, tubes: TubeSet, seed: int = 0, plant=None):
        self.tubes = tubes
        self.plant = plant
        self.reseed(seed)

    def reseed(self, seed: int) -> None:
        """Start the draws again from ``seed``."""
        self._rng = np.random.default_rng(seed)

    def random_joints(self) -> tuple[np.ndarray, np.ndarray]:
        """``(rotation_rad, extension_m)``, each (n,), uniform over the feasible joint space."""
        return kinematics.sample_joints(self.tubes, self._rng)

    def goal(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(rotation_rad, extension_m, tip_m)``: random joints and the tip (m, frame ctr_base) they reach."""
        rotation, extension = self.random_joints()
        tips = (kinematics.tip_positions(self.tubes, rotation[None], extension[None]) if self.plant is None
                else self.plant.tip_positions(rotation[None], extension[None]))
        return rotation, extension, tips[0]
