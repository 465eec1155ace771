"""The tube check of ``python -m ctr_policy.fit``: a user's tube file, read and judged before training.

Errors (the file does not load, or :func:`ctr_sim.core.tubes.validate_tubes` refuses it) end the command
with the message naming the field; warnings say where learning is known to be harder and go on.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# The range the random tube sets (ctr_policy.fitting.random_tubes) and the paper's Table 1 cover.
CURVATURE_RANGE_PER_M = (2.0, 20.0)
MIN_LENGTH_GAP_M = 0.005


@dataclass
class TubeCheck:
    """What the check found: the tube set, its warnings, and a few facts for the report."""

    tubes: object  # ctr_sim.core.tubes.TubeSet
    warnings: list[str] = field(default_factory=list)
    workspace_extent_mm: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def lines(self) -> list[str]:
        """A human-readable summary, one line each."""
        out = [f"{self.tubes.n_tubes} tubes (innermost first):"]
        for i, t in enumerate(self.tubes.tubes):
            out.append(f"  tube {i + 1} {t.name or '':10s} length {t.length_m * 1e3:6.1f} mm, curvature {t.curvature_per_m:5.2f} 1/m, "
                       f"straight {t.straight_length_m * 1e3:5.1f} mm")
        x, y, z = self.workspace_extent_mm
        out.append(f"reachable tips span {x:.0f} x {y:.0f} x {z:.0f} mm (x, y, z; 2000 joint-uniform samples)")
        out += [f"warning: {w}" for w in self.warnings]
        return out


def check_tubes(path: str | Path) -> TubeCheck:
    """Load and check the tube file ``path``; raises :class:`ctr_sim.core.tubes.TubeSetError` naming the field."""
    from ctr_sim.core.kinematics import sample_joints, tip_positions
    from ctr_sim.core.tubes import TubeSetError, load_tubes_yaml

    path = Path(path)
    if not path.is_file():
        raise TubeSetError(f"tube file {str(path)!r}: no such file (python -m ctr_policy.fit --template > my_tubes.yaml writes a commented one)")
    tubes = load_tubes_yaml(path)
    check = TubeCheck(tubes)
    n = tubes.n_tubes
    if n not in (2, 3, 4):
        check.warnings.append(f"{n} tubes: the training recipes were measured on 2, 3 and 4 tubes; the nearest count's is used")
    low, high = CURVATURE_RANGE_PER_M
    for i, t in enumerate(tubes.tubes):
        if not low <= t.curvature_per_m <= high:
            check.warnings.append(f"tubes[{i}].curvature_per_m: {t.curvature_per_m:g} 1/m is outside the {low:g}-{high:g} 1/m tried here")
        if i > 0 and tubes.tubes[i - 1].length_m - t.length_m < MIN_LENGTH_GAP_M:
            check.warnings.append(f"tubes[{i}].length_m: {t.length_m * 1e3:.1f} mm is less than {MIN_LENGTH_GAP_M * 1e3:g} mm shorter than "
                                  f"tube {i} ({tubes.tubes[i - 1].length_m * 1e3:.1f} mm): a narrow extension window")
    alpha, beta = sample_joints(tubes, np.random.default_rng(0), 2000)
    tips = tip_positions(tubes, alpha, beta)
    extent = (tips.max(axis=0) - tips.min(axis=0)) * 1e3
    check.workspace_extent_mm = tuple(float(v) for v in extent)
    if float(np.max(extent)) < 1.0:
        raise TubeSetError(f"tube file {str(path)!r}: the reachable tips span less than 1 mm; nothing to learn")
    return check
