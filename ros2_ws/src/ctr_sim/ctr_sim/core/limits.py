"""The robot's per-step joint limits: the one home of the step sizes (ROS-free, no Gymnasium).

An action of magnitude 1 (Eq. 7) commands ``rotation_rad`` per tube rotation and ``extension_m``
per tube extension. The paper's text gives 5 degrees and 0.1 mm (preset ``"paper"``); the
authors' released environments use 5 degrees and 1 mm (preset ``"release"``, the default here,
in sim_node's parameters and in the shipped policies). The environment, the command validation
of sim_node, the controllers and the policy check of policy_node all read these.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ROTATION_STEP_RAD = math.radians(5.0)
STEP_PRESETS_M = {"release": 1.0e-3, "paper": 1.0e-4}
DEFAULT_EPISODE_STEPS = {"release": 150, "paper": 1100}


@dataclass(frozen=True)
class StepLimits:
    """Per-step joint increments that an action of magnitude 1 commands: rad and m (both > 0)."""

    rotation_rad: float = ROTATION_STEP_RAD
    extension_m: float = STEP_PRESETS_M["release"]

    @classmethod
    def preset(cls, name: str) -> "StepLimits":
        """``"release"`` (5 deg, 1 mm; default) or ``"paper"`` (5 deg, 0.1 mm)."""
        if name not in STEP_PRESETS_M:
            raise ValueError(f"step_preset: must be one of {sorted(STEP_PRESETS_M)}, got {name!r}")
        return cls(ROTATION_STEP_RAD, STEP_PRESETS_M[name])

    def scale(self, n_tubes: int) -> np.ndarray:
        """Per-action-index scale of Eq. 7's ordering: (rot, ext) repeated n times."""
        return np.tile(np.array([self.rotation_rad, self.extension_m]), n_tubes)

    def mismatch(self, other: "StepLimits", what: str, other_what: str, rel_tol: float = 1e-6) -> str | None:
        """Why ``self`` (``what``) and ``other`` (``other_what``) are not the same limits; None if they are."""
        problems = [
            f"{name} {mine:.6g} {unit} ({what}) != {theirs:.6g} {unit} ({other_what})"
            for name, mine, theirs, unit in (("rotation step", self.rotation_rad, other.rotation_rad, "rad"),
                                             ("extension step", self.extension_m, other.extension_m, "m"))
            if not math.isclose(mine, theirs, rel_tol=rel_tol)
        ]
        return "; ".join(problems) or None


DEFAULT_LIMITS = StepLimits()
