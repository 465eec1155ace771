"""The kinematic-model interface: one name per robot model, one object per (model, tube set).

A plant is what moves: the env's robots, sim_node's robot, the robot a controller is evaluated on.
Every model has the same interface, all SI (alpha in rad, beta in m, shape (..., n); tips in m):

* ``tip_positions(alpha, beta) -> (..., 3)``: batched tips, stateless (same joints, same tip);
* ``tip_frame(alpha, beta) -> (4, 4)``: one robot's tip pose (z along the backbone tangent);
* ``backbone_points(alpha, beta, points_per_section) -> (..., 1 + n * points_per_section, 3)``;
* ``tracker()``: an object whose ``tips(alpha, beta)`` steps a batch of robots that move by small
  increments (Eq. 7), keeping whatever state the model needs between steps (the Cosserat model's
  warm start, so a robot stays on its branch); ``forget()`` drops that state after a teleport.

Models (:data:`PLANTS`):

* ``dominant_stiffness``: the paper's model (Eqs. 10, 11), :mod:`ctr_sim.core.kinematics`;
* ``cosserat``: bending and torsion of every tube, :mod:`ctr_sim.core.cosserat` (needs tube mechanics).

A second model is one new module and one entry of :data:`PLANTS`.
"""

from __future__ import annotations

import numpy as np

from ctr_sim.core import kinematics
from ctr_sim.core.tubes import TubeSet

DOMINANT_STIFFNESS = "dominant_stiffness"
COSSERAT = "cosserat"
PLANTS = (DOMINANT_STIFFNESS, COSSERAT)


class DominantStiffnessModel:
    """The paper's dominant-stiffness kinematics (Eqs. 10, 11) behind the plant interface."""

    name = DOMINANT_STIFFNESS

    def __init__(self, tubes: TubeSet) -> None:
        self.tubes = tubes

    def tip_positions(self, alpha, beta) -> np.ndarray:
        return kinematics.tip_positions(self.tubes, alpha, beta)

    def tip_frame(self, alpha, beta) -> np.ndarray:
        return kinematics.tip_frame(self.tubes, alpha, beta)

    def backbone_points(self, alpha, beta, points_per_section: int = 10) -> np.ndarray:
        return kinematics.backbone_points(self.tubes, alpha, beta, points_per_section)

    def tracker(self) -> "_StatelessTracker":
        return _StatelessTracker(self)


class _StatelessTracker:
    """The tracker of a model without state between steps: every step is a plain tip evaluation."""

    snaps = 0

    def __init__(self, model) -> None:
        self.model = model

    def tips(self, alpha, beta) -> np.ndarray:
        return self.model.tip_positions(alpha, beta)

    def forget(self, rows=None) -> None:
        """Nothing to forget."""


class CosseratPlant:
    """:class:`ctr_sim.core.cosserat.CosseratModel` behind the plant interface."""

    name = COSSERAT

    def __init__(self, tubes: TubeSet, **options) -> None:
        from ctr_sim.core.cosserat import CosseratModel  # numba compiles on first use; import only when chosen

        self.tubes = tubes
        self.model = CosseratModel(tubes, **options)

    def tip_positions(self, alpha, beta) -> np.ndarray:
        return self.model.tip_positions(alpha, beta)

    def tip_frame(self, alpha, beta) -> np.ndarray:
        return self.model.tip_frame(alpha, beta)

    def backbone_points(self, alpha, beta, points_per_section: int = 10) -> np.ndarray:
        return self.model.backbone_points(alpha, beta, points_per_section)

    def tracker(self):
        from ctr_sim.core.cosserat import CosseratTracker

        return CosseratTracker(self.model)


def manufactured_tubes(tubes: TubeSet, fraction: float, seed: int, max_draws: int = 1000) -> TubeSet:
    """One robot as built (rung 3 of the sim-to-real ladder, docs/cosserat.md): each tube's
    diameters, E, G and pre-curvature times independent U[1 - fraction, 1 + fraction] draws from
    ``seed``. Draws whose diameters no longer nest are redrawn (the result is a valid tube set)."""
    from ctr_sim.core.tubes import TubeSetError, perturbed_mechanics

    if not (np.isfinite(fraction) and 0.0 <= fraction < 0.5):
        raise ValueError(f"fraction: must lie in [0, 0.5), got {fraction!r}")
    rng = np.random.default_rng([int(seed), 20_201_031])
    n = tubes.n_tubes
    for _ in range(max_draws):
        d, e, g, k = (1.0 + rng.uniform(-fraction, fraction, n) for _ in range(4))
        try:
            return perturbed_mechanics(tubes, d, e, g, k)
        except TubeSetError as exc:
            if "does not clear" not in str(exc):
                raise
    raise ValueError(f"fraction: {fraction!r} leaves no nesting diameters for these tubes in {max_draws} draws")


def with_preset_mechanics(tubes: TubeSet) -> TubeSet:
    """``tubes`` with the mechanics of the Table 1 preset of the same geometry where ``tubes`` has none
    (policies trained before tube files carried mechanics store the geometry alone); other tube sets
    are returned as they are (the Cosserat model then names the missing field)."""
    from ctr_sim.core.tubes import paper_tubes

    if tubes.has_mechanics or tubes.n_tubes not in (2, 3, 4):
        return tubes
    preset = paper_tubes(tubes.n_tubes)
    return preset if preset.kinematic_dict() == tubes.kinematic_dict() else tubes


def check_plant_name(name: str) -> str:
    """``name`` if it names a model of :data:`PLANTS`, else ``ValueError`` naming the field ``plant``."""
    if name not in PLANTS:
        raise ValueError(f"plant: must be one of {list(PLANTS)}, got {name!r}")
    return name


def make_plant(tubes: TubeSet, name: str = DOMINANT_STIFFNESS):
    """The model ``name`` of ``tubes`` (``ValueError`` for an unknown name; ``TubeSetError`` naming
    the tube and field when the Cosserat model lacks mechanics)."""
    check_plant_name(name)
    return DominantStiffnessModel(tubes) if name == DOMINANT_STIFFNESS else CosseratPlant(tubes)


def node_robot(tubes_spec: str, model: str):
    """A node's robot from its ``tubes`` and ``model`` parameters: ``(tubes, plant)``, ``plant`` None for
    dominant stiffness (the nodes call :mod:`ctr_sim.core.kinematics` directly), else the Cosserat model
    of the tubes with the preset's mechanics where they have none. ``ValueError`` naming the parameter."""
    try:
        tubes = kinematics.resolve_tubes(tubes_spec)
    except kinematics.TubeSetError as exc:
        raise ValueError(f"tubes: {exc}") from exc
    if model != COSSERAT:  # dominant stiffness (an unknown name is the parameter table's to refuse)
        return tubes, None
    try:
        tubes = with_preset_mechanics(tubes)
        return tubes, make_plant(tubes, COSSERAT)
    except kinematics.TubeSetError as exc:
        raise ValueError(f"model: {exc}") from exc
